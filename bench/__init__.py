"""Benchmarks of the simulator (run with ``uav-bench`` or ``python -m bench``)."""
