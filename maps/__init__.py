"""Packaged floor plans (YAML), installed as ``uav_envs.plans``; see ``uav_envs.maps`` for the format."""
