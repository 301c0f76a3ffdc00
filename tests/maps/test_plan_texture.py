"""The floor texture: a function of the plan's texture seed, rich in trackable corners."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from uav_envs.maps import FloorPlan, generate_floor_plan, load_floor_plan, packaged_floor_plans
from uav_envs.maps.texture import floor_extent, floor_texture


@pytest.mark.parametrize("name", packaged_floor_plans())
def test_texture_is_deterministic_per_plan(name: str) -> None:
    a = floor_texture(load_floor_plan(name), pixels_per_metre=10.0)
    b = floor_texture(load_floor_plan(name), pixels_per_metre=10.0)
    assert a.dtype == np.uint8
    np.testing.assert_array_equal(a, b)
    x0, x1, y0, y1 = floor_extent(load_floor_plan(name))
    assert a.shape == (round((x1 - x0) * 10), round((y1 - y0) * 10))


def test_texture_seed_changes_the_image() -> None:
    doc = load_floor_plan("corner").to_dict()
    images = []
    for seed in (11, 12):
        doc["floor_texture"] = {"seed": seed, "cell": 0.2}
        images.append(floor_texture(FloorPlan.from_dict(doc), pixels_per_metre=20.0))
    assert images[0].shape == images[1].shape
    assert np.mean(images[0] != images[1]) > 0.5
    # Packaged plans have their own seeds.
    seeds = [int(load_floor_plan(n).floor_texture["seed"]) for n in packaged_floor_plans()]
    assert len(set(seeds)) == len(seeds)


def test_generated_plan_texture_follows_the_seed() -> None:
    same = [floor_texture(generate_floor_plan(5), pixels_per_metre=10.0) for _ in range(2)]
    np.testing.assert_array_equal(same[0], same[1])
    other = floor_texture(generate_floor_plan(6), pixels_per_metre=10.0)
    assert same[0].shape != other.shape or np.mean(same[0] != other) > 0.5


def test_texture_has_corner_features_everywhere() -> None:
    # A 320 x 240 camera 1 m above the floor with a 60 deg field of view sees about 1.2 m x
    # 0.9 m; at 40 px/m that is a 46 x 35 px patch of the texture. Shi-Tomasi corners
    # (section 6.1) are found in every such patch.
    img = floor_texture(load_floor_plan("lab_room"), pixels_per_metre=40.0)
    for r in range(0, img.shape[0] - 35, 70):
        for c in range(0, img.shape[1] - 46, 70):
            patch = np.ascontiguousarray(img[r : r + 35, c : c + 46])
            corners = cv2.goodFeaturesToTrack(patch, maxCorners=50, qualityLevel=0.05, minDistance=3)
            assert corners is not None and len(corners) >= 5, (r, c)
