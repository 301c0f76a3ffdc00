"""The thesis navigation stack as classical baselines (pure numpy/scipy/OpenCV/filterpy)."""
