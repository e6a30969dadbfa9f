"""The PyBullet simulation backend."""
