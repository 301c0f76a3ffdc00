"""Floor plans shared by the map tests."""

from __future__ import annotations

from typing import Any

#: A 4 m x 3 m room (inner faces x = 0 .. 4, y = 0 .. 3; walls 0.2 m thick, centre lines 0.1 m
#: outside) with a 0.4 m square pillar at (2, 1.5) (faces x = 1.8 .. 2.2, y = 1.3 .. 1.7), a
#: round pillar (not a line feature) and a table top at 0.70-0.75 m (below the 1 m scan plane).
ROOM: dict[str, Any] = {
    "name": "small_room",
    "bounds": {"x": [0.2, 3.8], "y": [0.2, 2.8], "height": [0.0, 2.5]},
    "walls": [{"points": [[-0.1, -0.1], [4.1, -0.1], [4.1, 3.1], [-0.1, 3.1], [-0.1, -0.1]], "height": 3.0}],
    "pillars": [
        {"shape": "box", "center": [2.0, 1.5], "size": [0.4, 0.4], "height": 3.0},
        {"shape": "cylinder", "center": [1.0, 1.0], "radius": 0.2, "height": 3.0},
    ],
    "obstacles": [
        {"name": "table", "shape": "box", "center": [3.0, 2.2], "size": [0.4, 0.6], "z": [0.7, 0.75]}
    ],
    "starts": {"a": {"position": [0.6, 0.6], "height": 1.0}},
}
