"""EBTS simulation: PyBullet tasks and the nodes that run them."""
