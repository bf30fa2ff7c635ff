"""EBTS: the Evolutionary Behavior Table System (GA core, coordinator, agent and tools)."""

__version__ = '0.1.0'
