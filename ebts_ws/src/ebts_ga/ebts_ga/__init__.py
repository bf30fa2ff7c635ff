"""EBTS: the Evolutionary Behavior Table System (the core, the coordinator node and the tools)."""

__version__ = '0.1.0'
