"""Airframe models: the coaxial helicopter (chapter 4) and the quadrotor (chapter 5)."""
