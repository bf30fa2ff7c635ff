"""Command-line tools of EBTS (thin verbs over plain functions)."""
