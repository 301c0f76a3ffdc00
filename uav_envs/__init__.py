"""uav-envs: Gymnasium environments for indoor UAV navigation."""

__version__ = "0.1.0"
