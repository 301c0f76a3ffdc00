"""What the environments simulate: crashes, sensors against geometry, sample-and-hold, goals, rendering."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from uav_envs.envs.render import VEHICLE_RGB
from uav_envs.sensors.barometer import pressure_to_height


def _make(env_id: str, **kwargs: object) -> gymnasium.Env:
    return gymnasium.make(env_id, **kwargs)


def test_flying_into_the_wall_terminates_as_a_crash() -> None:
    env = _make("uav_envs/QuadHover-v0", noise=False)
    try:
        env.reset(seed=0)
        # Full left aileron: the Naza board rolls left (-0.615 rad) and the vehicle accelerates
        # west, into the wall at y = 0, 2 m away.
        steps = 0
        for steps in range(1, 201):  # noqa: B007  (the count is checked below)
            _, _, terminated, truncated, info = env.step(np.array([-1.0, 0.0, 0.0, 0.0], np.float32))
            if terminated:
                break
        assert terminated and not truncated
        assert info["collision"] is True
        assert info["crash_reason"].startswith("collision walls[0]")
        assert info["reward_crash"] == -50.0
        assert info["state"]["position"][1] < 0.5
        # From rest, 2 m at up to 6.9 m/s^2 (g tan 0.615) take about a second (50 steps).
        assert steps < 150
    finally:
        env.close()


def test_leaving_the_bounds_terminates() -> None:
    env = _make("uav_envs/QuadHover-v0", noise=False)
    try:
        env.reset(seed=0)
        # Full throttle climbs at 13.35 / 2.32 = 5.75 m/s (5.4) until the 3 m ceiling of the bounds.
        for _ in range(200):
            _, _, terminated, truncated, info = env.step(np.array([0.0, 0.0, 1.0, 0.0], np.float32))
            if terminated:
                break
        assert terminated and not truncated
        assert info["out_of_bounds"] is True and info["collision"] is False
        assert -info["state"]["position"][2] > 3.0
    finally:
        env.close()


def test_quadrotor_holds_its_height_with_centred_sticks() -> None:
    env = _make("uav_envs/QuadHover-v0", noise=False)
    try:
        _, info0 = env.reset(seed=4)
        h0 = -info0["state"]["position"][2]
        w0 = info0["state"]["velocity"][2]
        for _ in range(100):
            _, _, terminated, _, info = env.step(np.zeros(4, np.float32))
            assert not terminated
        # The climb-rate loop of (5.4) holds w = 0: the height settles within the initial
        # vertical velocity's reach (|w0| <= 0.2 m/s over the 0.43 s time constant).
        assert abs(-info["state"]["position"][2] - h0) <= abs(w0) * 0.5 + 0.02
        assert abs(info["state"]["velocity"][2]) < 0.02
    finally:
        env.close()


def test_laser_beam_to_the_west_wall_matches_geometry() -> None:
    env = _make("uav_envs/QuadHover-v0", noise=False)
    try:
        obs, info = env.reset(seed=2)
        laser = env.unwrapped.suite.sensors["laser"]
        x, y, _ = info["state"]["position"]
        yaw = info["state"]["euler"][2]
        # Level top mount: a beam at scanner angle a points along heading yaw + a (NED); the
        # west wall is the plane y = 0 and the south wall x = 0.
        for a_deg in (-90.0, -60.0, -120.0):
            i = int(np.argmin(np.abs(laser.angles - math.radians(a_deg))))
            psi = yaw + laser.angles[i]
            dn, de = math.cos(psi), math.sin(psi)
            candidates = [y / -de if de < 0 else math.inf, x / -dn if dn < 0 else math.inf]
            expected = min(candidates)
            assert float(obs["laser"][i]) == pytest.approx(expected, abs=1.5e-3)
    finally:
        env.close()


def test_barometer_reads_the_height_by_eq_6_22() -> None:
    env = _make("uav_envs/CoaxialHover-v0", noise=False)
    try:
        obs, info = env.reset(seed=1)
        h = -info["state"]["position"][2]
        # 1 Pa quantisation is about 8 cm of height.
        assert float(pressure_to_height(obs["baro"][0])) == pytest.approx(h, abs=0.05)
    finally:
        env.close()


def test_sensors_sample_at_their_own_rates_and_hold() -> None:
    # Coaxial: URG-04LX at 10 Hz, ArduIMU at 50 Hz, barometer at 50 Hz; 50 Hz control; sampled
    # at the control steps (the sampling on the physics grid: tests/sensors/test_timing.py).
    env = _make("uav_envs/CoaxialHover-v0", sensor_model="thesis")
    try:
        obs, info = env.reset(seed=0)
        prev_laser = obs["laser"]
        for k in range(1, 21):
            obs, _, _, _, info = env.step(env.unwrapped.airframe.trim()[0].astype(np.float32))
            t = info["t"]
            assert t == pytest.approx(0.02 * k)
            assert info["sample_time"]["imu"] == pytest.approx(t)
            assert info["sample_time"]["baro"] == pytest.approx(t)
            expected_laser_time = 0.1 * math.floor(t / 0.1 + 1e-9)
            assert info["sample_time"]["laser"] == pytest.approx(expected_laser_time)
            if k % 5:
                assert np.array_equal(obs["laser"], prev_laser)
            else:
                assert not np.array_equal(obs["laser"], prev_laser)
            prev_laser = obs["laser"]
    finally:
        env.close()


def test_goal_is_the_hover_point_in_the_heading_frame() -> None:
    env = _make("uav_envs/QuadHover-v0")
    try:
        obs, info = env.reset(seed=5)
        p = info["state"]["position"]
        yaw = info["state"]["euler"][2]
        rel = np.array([2.0, 2.0, -1.0]) - p
        expected = [
            math.cos(yaw) * rel[0] + math.sin(yaw) * rel[1],
            -math.sin(yaw) * rel[0] + math.cos(yaw) * rel[1],
            rel[2],
        ]
        np.testing.assert_allclose(obs["goal"], expected, atol=1e-6)
    finally:
        env.close()


def test_hover_success_near_the_point() -> None:
    env = _make("uav_envs/QuadHover-v0", noise=False)
    try:
        _, info = env.reset(seed=0)
        e = info["state"]["position"] - np.array([2.0, 2.0, -1.0])
        assert info["is_success"] == (math.hypot(e[0], e[1]) <= 0.5 and abs(e[2]) <= 0.25)
    finally:
        env.close()


def test_a_crash_within_the_success_radius_is_no_success() -> None:
    from uav_envs.maps import FloorPlan, load_floor_plan

    # A post 0.6 m from the hover point: the vehicle (radius 0.43 m) touches it while well
    # inside the 0.5 m success cylinder.
    doc = load_floor_plan("corner").to_dict()
    doc["pillars"] = [
        {"name": "post", "shape": "cylinder", "center": [2.6, 2.0], "radius": 0.1, "height": 3.0}
    ]
    plan = FloorPlan.from_dict(doc, source="post near the hover point")
    env = _make("uav_envs/QuadHover-v0", floor_plan=plan, noise=False)
    vec = gymnasium.make_vec(
        "uav_envs/QuadHover-v0",
        num_envs=3,
        vectorization_mode="vector_entry_point",
        floor_plan=plan,
        noise=False,
    )
    try:
        env.reset(seed=0)
        _, _, terminated, _, info = env.step(np.array([0.0, -0.1, 0.0, 0.0], np.float32))
        base = env.unwrapped
        assert terminated and info["crash_reason"] == "collision post"
        assert base.task.success(base._state)  # type: ignore[attr-defined]  # the task's own test passes
        assert info["is_success"] is False
        # The vector environment's ends say the same (vehicle 0 has the single one's seed).
        vec.reset(seed=0)
        _, _, terms, _, vinfo = vec.step(np.tile(np.array([0.0, -0.1, 0.0, 0.0], np.float32), (3, 1)))
        assert terms[0] and not vinfo["is_success"][0]
    finally:
        env.close()
        vec.close()


def test_wall_follow_rewards_progress_along_the_wall() -> None:
    env = _make("uav_envs/QuadWallFollow-v0", noise=False)
    try:
        _, info = env.reset(seed=0)
        x0 = float(info["state"]["position"][0])
        # hall_pillars' wall_loop starts at (2, 1.4) and runs due north to (28.6, 1.4): a start
        # north of x = 2 lies on that first leg, where the arc length is x - 2.
        assert 2.0 < x0 < 2.5
        # Nose down (negative elevator pitches forward on the Naza board): fly north along the wall.
        progress = 0.0
        for _ in range(100):
            _, _, terminated, _, info = env.step(np.array([0.0, -0.2, 0.0, 0.0], np.float32))
            progress += info["reward_progress"]
            assert not terminated
        # Progress (weight 1) is the arc length gained along the first leg: the north displacement
        # from the actual start.
        x = float(info["state"]["position"][0])
        assert info["state"]["velocity"][0] > 0.3
        assert x < 28.6 and abs(info["state"]["position"][1] - 1.4) < 1.0
        assert progress == pytest.approx(x - x0, rel=1e-9, abs=1e-9)
        assert progress > 0.5
    finally:
        env.close()


def test_waypoint_goal_advances_when_reached() -> None:
    env = _make("uav_envs/QuadWaypoints-v0", noise=False)
    try:
        env.reset(seed=0)
        task = env.unwrapped.task
        assert task.index == 1
        # Put the vehicle on the second waypoint: the next step counts it as reached.
        world = env.unwrapped.world
        x, y, h = task._points[1]
        world.set_pose(env.unwrapped.body, [x, y, -h])
        _, _, _, _, info = env.step(np.zeros(4, np.float32))
        assert info["reward_waypoint"] == 10.0
        assert task.index == 2
    finally:
        env.close()


def test_render_draws_the_vehicle_on_the_plan() -> None:
    env = _make("uav_envs/QuadHover-v0", render_mode="rgb_array")
    try:
        _, info = env.reset(seed=0)
        frame = env.render()
        renderer = env.unwrapped._renderer
        assert frame.shape == renderer.shape and frame.dtype == np.uint8
        col, row = renderer.to_pixels(info["state"]["position"][:2])[0]
        r = max(3, round(0.3 * renderer.scale))
        # The vehicle ring passes r pixels from its centre.
        ring = frame[row - r - 1 : row + r + 2, col - r - 1 : col + r + 2].reshape(-1, 3)
        assert np.any(np.all(ring == VEHICLE_RGB, axis=1))
        # The frame differs from the static background (laser hits, vehicle, goal).
        assert np.count_nonzero(np.any(frame != renderer.background, axis=2)) > 50
        # The walls are dark in the background: the pixel of the west wall's inside at x = 3 m.
        c, rr = renderer.to_pixels([[3.0, -0.1]])[0]
        assert renderer.background[rr, c].max() < 100
    finally:
        env.close()


def test_record_video_writes_a_file(tmp_path: Path) -> None:
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(_make("uav_envs/QuadHover-v0", render_mode="rgb_array"), str(tmp_path / "videos"))
    try:
        env.reset(seed=0)
        for _ in range(10):
            env.step(np.zeros(4, np.float32))
    finally:
        env.close()
    (video,) = (tmp_path / "videos").glob("*.mp4")
    assert video.stat().st_size > 1000


def test_only_the_time_limit_truncates() -> None:
    env = gymnasium.make("uav_envs/QuadHover-v0", max_episode_steps=5)
    try:
        env.reset(seed=0)
        flags = [env.step(np.zeros(4, np.float32))[2:4] for _ in range(5)]
        assert flags == [(False, False)] * 4 + [(False, True)]
    finally:
        env.close()


def test_tipping_over_terminates_without_a_collision() -> None:
    env = gymnasium.make("uav_envs/QuadHover-v0", noise=False)
    try:
        env.reset(seed=0)
        u = env.unwrapped
        # Roll the vehicle to 80 deg in place: beyond the 60 deg limit.
        u.world.set_pose(u.body, u.world.state(u.body).position, (math.radians(80.0), 0.0, 0.0))
        _, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        assert terminated and not truncated
        assert info["crash_reason"] == "tipped over" and info["collision"] is False
        assert info["reward_crash"] == -50.0
    finally:
        env.close()


def test_render_collection_gets_one_frame_per_step() -> None:
    from gymnasium.wrappers import RenderCollection

    env = RenderCollection(_make("uav_envs/QuadWallFollow-v0", render_mode="rgb_array"))
    try:
        env.reset(seed=0)
        for _ in range(40):
            env.step(np.array([0.0, -0.5, 0.0, 0.0], np.float32))
        frames = env.render()
        assert len(frames) == 41
        assert len({f.shape for f in frames}) == 1
        assert all(f.dtype == np.uint8 for f in frames)
        # Nose down for 0.8 s: the vehicle has moved north on the map, so the frames differ.
        assert not np.array_equal(frames[0], frames[-1])
    finally:
        env.close()


def test_renderer_map_orientation() -> None:
    from uav_envs.envs.render import TopDownRenderer
    from uav_envs.maps import load_floor_plan

    renderer = TopDownRenderer(load_floor_plan("hall_pillars"), size=300)
    (c0, r0), (c_north, r_north), (c_east, r_east) = renderer.to_pixels(
        [[10.0, 10.0], [11.0, 10.0], [10.0, 11.0]]
    )
    # North is up (smaller row), east is to the right (larger column), same scale both ways.
    assert r_north < r0 and c_north == c0
    assert c_east > c0 and r_east == r0
    assert r0 - r_north == c_east - c0 == round(renderer.scale)
    h, w, _ = renderer.shape
    assert max(h, w) == 300 and h > w  # the hall is 30 m north by 20 m east


def test_a_pd_law_on_the_goal_entry_holds_the_hover_point() -> None:
    """The goal entry, the heading frame and the stick signs fit together: a textbook PD law
    (desired acceleration = goal - 1.5 velocity, tilt = acceleration / g through the board's
    0.615 rad stick gain (5.1), climb rate through 13.35 / 2.32 m/s per stick (5.4)) flown on
    them settles inside the thesis's 0.5 m circle, in light wind."""
    env = _make("uav_envs/QuadHover-v0", wind=0.3)
    try:
        obs, info = env.reset(seed=0)
        successes = []
        total = 0.0
        for _ in range(500):
            g = obs["goal"].astype(np.float64)
            v = info["state"]["velocity"]
            yaw = info["state"]["euler"][2]
            v_fwd = math.cos(yaw) * v[0] + math.sin(yaw) * v[1]
            v_right = -math.sin(yaw) * v[0] + math.cos(yaw) * v[1]
            a_fwd, a_right = g[0] - 1.5 * v_fwd, g[1] - 1.5 * v_right
            action = np.clip(
                [a_right / 9.781 / 0.6151, -a_fwd / 9.781 / 0.6151, -g[2] / (13.35 / 2.32), 0.0], -1.0, 1.0
            ).astype(np.float32)
            obs, reward, terminated, _, info = env.step(action)
            total += float(reward)
            successes.append(info["is_success"])
            assert not terminated
        error = info["state"]["position"] - np.array([2.0, 2.0, -1.0])
        assert math.hypot(error[0], error[1]) < 0.2
        assert all(successes[-100:])
        assert total > 0.0
    finally:
        env.close()


def test_renderer_draws_laser_hits_the_trail_and_the_heading() -> None:
    from uav_envs.envs.render import LASER_RGB, PATH_RGB, VEHICLE_RGB, TopDownRenderer
    from uav_envs.maps import load_floor_plan

    renderer = TopDownRenderer(load_floor_plan("lab_room"))
    hits = np.array([[2.0, 2.0], [3.5, 1.0], [5.0, 4.0]])
    trail = [(1.0, 1.0), (1.0, 5.0)]  # a line due east
    position = np.array([4.0, 3.0, -1.0])
    r = max(3, round(0.3 * renderer.scale))
    for yaw, (dc, dr) in ((0.0, (0, -1)), (math.pi / 2, (1, 0))):  # north is up, east is right
        frame = renderer.draw(position, yaw, trail=trail, laser_points=hits)
        for col, row in renderer.to_pixels(hits):
            assert tuple(frame[row, col]) == LASER_RGB
        # The trail (anti-aliased): every pixel column between its ends has a pixel near the row
        # of x = 1 m that is closer to the path colour than the background there is.
        (c0, row0), (c1, _) = renderer.to_pixels(trail)
        band = frame[row0 - 1 : row0 + 2, c0 + 2 : c1 - 2].astype(float)
        back = renderer.background[row0 - 1 : row0 + 2, c0 + 2 : c1 - 2].astype(float)
        to_path = np.linalg.norm(band - np.array(PATH_RGB), axis=2).min(axis=0)
        assert np.all(to_path < np.linalg.norm(back - np.array(PATH_RGB), axis=2).min(axis=0) / 2)
        # The heading line leaves the ring on the side the vehicle faces, and not on the other.
        col, row = renderer.to_pixels(position[:2])[0]
        ahead = frame[row + round(1.6 * r) * dr, col + round(1.6 * r) * dc]
        behind = frame[row - round(1.6 * r) * dr, col - round(1.6 * r) * dc]
        assert tuple(ahead) == VEHICLE_RGB
        assert tuple(behind) != VEHICLE_RGB
