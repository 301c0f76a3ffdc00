"""Sensors: scanning laser, IMU/AHRS, camera and barometer, with thesis hardware presets."""
