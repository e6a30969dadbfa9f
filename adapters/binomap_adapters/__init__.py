"""Robot adapters (dual Panda, dual xArm6), the PyBullet backend and the conformance suite."""
