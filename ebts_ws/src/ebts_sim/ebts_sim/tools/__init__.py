"""The ebts_sim command-line tools: deploy, evolve, render and replay."""
