"""Campaigns: plans of many runs, their runner, results and report."""
