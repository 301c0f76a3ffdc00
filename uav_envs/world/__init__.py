"""The simulated world: one PyBullet client, static map geometry, ray casting, contacts."""
