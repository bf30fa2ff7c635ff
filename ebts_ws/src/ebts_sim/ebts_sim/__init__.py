"""EBTS simulation: the PyBullet physics of the tasks, the worker node, evolve and render."""
