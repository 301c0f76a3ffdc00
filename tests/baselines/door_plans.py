"""A floor plan for the narrow-door tests of the Navigate planner (``test_navigate*.py``)."""

from __future__ import annotations

from uav_envs.maps import FloorPlan


def two_rooms(door: float, centre: float = 2.0) -> FloorPlan:
    """Two 4 m x 4 m rooms side by side (inner faces x = 0..8, y = 0..4), joined by a door of
    ``door`` m centred at ``y = centre`` in the 0.2 m wall between them (faces x = 3.9 and 4.1),
    2 m high; the start in the middle of the first room, the goal in the middle of the second."""
    return FloorPlan.from_dict(
        {
            "name": "two_rooms",
            "description": "two rooms and one door",
            "bounds": {"x": [0.2, 7.8], "y": [0.2, 3.8], "height": [0.0, 2.8]},
            "walls": [
                {
                    "points": [[-0.1, -0.1], [8.1, -0.1], [8.1, 4.1], [-0.1, 4.1], [-0.1, -0.1]],
                    "thickness": 0.2,
                    "height": 3.0,
                },
                {
                    "points": [[4.0, 0.0], [4.0, 4.0]],
                    "thickness": 0.2,
                    "height": 3.0,
                    "openings": [
                        {
                            "segment": 0,
                            "offset": centre - door / 2,
                            "width": door,
                            "bottom": 0.0,
                            "top": 2.0,
                            "kind": "door",
                        }
                    ],
                },
            ],
            "starts": {"start": {"position": [2.0, 2.0], "height": 1.0, "yaw_deg": 0}},
            "goals": {"goal": {"position": [6.0, 2.0], "height": 1.0}},
        }
    )
