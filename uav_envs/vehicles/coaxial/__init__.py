"""The coaxial helicopter of chapter 4."""
