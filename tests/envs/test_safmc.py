"""``uav_envs/QuadSAFMC-v0``: the payload's fall, its release, the mission's phases and rewards.

The shared properties (both environment checkers, seeding, pickling, the spec sheet, vector
environments) are checked for every registered id by ``test_env_properties.py`` and
``tests/vector``; here are the mission's own.
"""

from __future__ import annotations

import dataclasses
import math

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401
from uav_envs.envs.safmc import PAYLOAD_SIZE, PayloadReleaseAction, SAFMCEnv, spawn_payload
from uav_envs.frames import GRAVITY
from uav_envs.maps import load_floor_plan
from uav_envs.maps.model import Pose
from uav_envs.state import VehicleState
from uav_envs.tasks.base import StepContext, TaskError
from uav_envs.tasks.safmc import SAFMCTask, SAFMCWeights, crosses_window, plan_windows
from uav_envs.world import World

ENV_ID = "uav_envs/QuadSAFMC-v0"


def _state(position, velocity=(0.0, 0.0, 0.0)) -> VehicleState:
    z = np.zeros(3)
    return VehicleState(np.asarray(position, float), np.asarray(velocity, float), z, z, np.eye(3))


def _ctx(state: VehicleState, crashed: bool = False) -> StepContext:
    return StepContext(state, np.zeros(4), np.zeros(4), 0.02, crashed, False)


@pytest.mark.parametrize("bottom", [0.5, 1.2])
def test_payload_released_at_rest_lands_after_free_fall_time_directly_below(bottom: float) -> None:
    # Free fall from rest: the ball's bottom, `bottom` metres up, meets the floor after
    # sqrt(2 h / g) s (no drag on the payload), and nothing pushes it sideways.
    dt = 1.0 / 250.0
    with World("safmc2013", timestep=dt, floor_texture=False) as world:
        start = np.array([2.0, 2.0, -(bottom + 0.5 * PAYLOAD_SIZE)])
        body = spawn_payload(world, start, np.zeros(3))
        t_hit = None
        for _ in range(1000):
            world.step()
            if world.touched(body, static_only=True):
                t_hit = world.t
                break
        assert t_hit is not None
        # PyBullet reports the contact on the sub-step after the touch: within two sub-steps.
        assert t_hit == pytest.approx(math.sqrt(2.0 * bottom / GRAVITY), abs=2.0 * dt)
        for _ in range(250):
            world.step()
        s = world.state(body)
        assert np.hypot(*(s.position[:2] - start[:2])) < 1e-6
        assert -s.position[2] == pytest.approx(0.5 * PAYLOAD_SIZE, abs=1e-4)  # resting on the floor
        assert np.linalg.norm(s.velocity) < 1e-6


def test_payload_released_in_flight_keeps_the_vehicle_velocity() -> None:
    # Projectile: released at 0.4 m/s north from 1.0 m, it lands about 0.4 sqrt(2 h / g) further
    # north (before the contact friction stops it).
    with World("safmc2013", timestep=1.0 / 250.0, floor_texture=False) as world:
        bottom = 1.0
        start = np.array([2.0, 2.0, -(bottom + 0.5 * PAYLOAD_SIZE)])
        body = spawn_payload(world, start, np.array([0.4, 0.0, 0.0]))
        while not world.touched(body, static_only=True):
            world.step()
        s = world.state(body)
        assert s.position[0] - start[0] == pytest.approx(0.4 * math.sqrt(2.0 * bottom / GRAVITY), abs=0.01)
        assert s.position[1] == pytest.approx(start[1], abs=1e-6)


def _hover_env(x: float, y: float, **kwargs) -> gymnasium.Env:
    """The mission env with the take-off start moved to a hover 1.5 m up at (x, y)."""
    plan = load_floor_plan("safmc2013")
    plan = dataclasses.replace(plan, starts={**plan.starts, "takeoff": Pose((x, y), 1.5, 0.0)})
    return gymnasium.make(ENV_ID, floor_plan=plan, **kwargs)


def test_release_on_request_drops_straight_down_and_reports_the_drop_error() -> None:
    env = _hover_env(9.8, -2.1, payload_release="action")
    base = env.unwrapped
    assert isinstance(base, SAFMCEnv)
    _, info = env.reset(seed=3)
    assert not info["payload_released"] and info["drop_error_m"] == math.inf
    assert info["phase"] == "take_off"
    # The carried payload is reported right below the vehicle.
    below = info["payload_position"] - info["state"]["position"]
    assert below[:2] == pytest.approx([0.0, 0.0]) and below[2] > 0.0
    for _ in range(5):  # zero sticks: the quadrotor holds its height
        _, _, terminated, _, info = env.step(np.zeros(4, np.float32))
        assert not info["payload_released"] and not terminated
    at_release = info["state"]["position"].copy()
    assert base.release_payload() is True
    assert base.release_payload() is False  # only one payload
    drop = 0.0
    for _ in range(100):
        _, _, terminated, _, info = env.step(np.zeros(4, np.float32))
        assert not terminated
        assert info["payload_released"] and info["phase"] == "land"
        drop += info["reward_drop"]
        if info["payload_landed"]:
            break
    assert info["payload_landed"]
    p = info["payload_position"]
    target = np.array(base.plan.goals["drop_target"][:2])
    assert info["drop_error_m"] == pytest.approx(float(np.hypot(*(p[:2] - target))), abs=1e-9)
    # Straight down from where it was let go (the hover drifts by millimetres).
    assert np.hypot(*(p[:2] - at_release[:2])) < 0.03
    assert -p[2] == pytest.approx(0.02 + 0.5 * PAYLOAD_SIZE, abs=3e-3)  # on the 2 cm mat
    # The drop term: drop_bonus (1 - e / success_radius), on the one step it came to rest.
    e = info["drop_error_m"]
    assert drop == pytest.approx(SAFMCWeights().drop_bonus * (1.0 - e / 0.5))
    env.close()


def test_same_seed_same_release_and_fall() -> None:
    # The payload's fall is part of the trajectory that a seed fixes.
    runs = []
    for _ in range(2):
        env = _hover_env(9.9, -2.0, payload_release="action")
        env.reset(seed=11)
        rng = np.random.default_rng(0)
        trace = []
        for k in range(40):
            if k == 5:
                env.unwrapped.release_payload()  # type: ignore[attr-defined]
            _, r, _, _, info = env.step((0.2 * rng.uniform(-1, 1, 4)).astype(np.float32))
            trace.append((r, *info["state"]["position"], *info["payload_position"]))
        runs.append(np.array(trace))
        env.close()
    assert np.array_equal(runs[0], runs[1])


def test_automatic_release_waits_for_the_last_waypoint() -> None:
    # Hovering right above the target does not release before the mission path is flown.
    env = _hover_env(10.0, -2.0)
    env.reset(seed=0)
    for _ in range(25):
        _, _, _, _, info = env.step(np.zeros(4, np.float32))
    assert not info["payload_released"]
    env.close()


def test_action_mode_never_releases_where_the_automatic_mode_does() -> None:
    # Hovering 1.5 m over the target with the one-point mission path already flown (the start
    # is within 0.1 m of it): the automatic mode releases from the true state on the first
    # step; the "action" mode, on the same flight, only when asked.
    plan = load_floor_plan("safmc2013")
    plan = dataclasses.replace(
        plan,
        starts={**plan.starts, "takeoff": Pose((10.0, -2.0), 1.5, 0.0)},
        waypoints={**plan.waypoints, "mission": ((10.0, -2.0, 1.5),)},
    )
    released = {}
    for mode in ("auto_over_target", "action"):
        env = gymnasium.make(ENV_ID, floor_plan=plan, payload_release=mode)
        env.reset(seed=2)
        flags = []
        for _ in range(20):
            _, _, _, _, info = env.step(np.zeros(4, np.float32))
            flags.append(info["payload_released"])
        released[mode] = flags
        if mode == "action":
            assert env.unwrapped.release_payload() is True  # type: ignore[attr-defined]
            _, _, _, _, info = env.step(np.zeros(4, np.float32))
            assert info["payload_released"]
        env.close()
    assert all(released["auto_over_target"]) and not any(released["action"])


def test_wrapper_adds_a_release_entry_and_passes_the_env_checker() -> None:
    import warnings

    from gymnasium.utils.env_checker import check_env

    env = PayloadReleaseAction(_hover_env(9.8, -2.1, payload_release="action"))
    assert env.action_space.shape == (5,)
    with warnings.catch_warnings():
        # The checker's note that it is given a wrapped environment: here that is the point.
        warnings.filterwarnings("ignore", message=".*different from the unwrapped version")
        check_env(env, skip_render_check=True)
    env.reset(seed=1)
    _, _, _, _, info = env.step(np.array([0, 0, 0, 0, 0.4], np.float32))
    assert not info["payload_released"]
    _, _, _, _, info = env.step(np.array([0, 0, 0, 0, 0.6], np.float32))
    assert info["payload_released"]
    with pytest.raises(ValueError, match=r"shape \(5,\)"):
        env.step(np.zeros(4, np.float32))
    env.close()
    with pytest.raises(TypeError, match="SAFMCEnv"):
        PayloadReleaseAction(gymnasium.make("uav_envs/QuadHover-v0"))


def test_release_wrapper_checks_the_whole_action_before_releasing() -> None:
    from uav_envs.vehicles.base import StickInputError

    env = PayloadReleaseAction(_hover_env(9.8, -2.1, payload_release="action"))
    env.reset(seed=1)
    base = env.unwrapped
    assert isinstance(base, SAFMCEnv)
    bad = {
        "a NaN stick": [np.nan, 0, 0, 0, 1],
        "a stick past float32": [0, 1e300, 0, 0, 1],
        "a NaN release entry": [0, 0, 0, 0, np.nan],
        "shape (1, 5)": [[0, 0, 0, 0, 1]],
        "text": "00001",
    }
    for what, action in bad.items():
        with pytest.raises(StickInputError):
            env.step(action)  # type: ignore[arg-type]
        # Refused before anything happened: the payload is still carried.
        assert not base.safmc.released and base.payload == -1, what
    _, _, _, _, info = env.step(np.array([0, 0, 0, 0, 1], np.float32))
    assert info["payload_released"] and base.payload != -1
    env.close()
    for threshold in (math.nan, 1.0, 5.0, -1.5):
        with pytest.raises(ValueError, match="threshold"):
            PayloadReleaseAction(_hover_env(9.8, -2.1, payload_release="action"), threshold=threshold)
    with pytest.raises(TypeError, match="threshold"):
        PayloadReleaseAction(_hover_env(9.8, -2.1, payload_release="action"), threshold="0.5")  # type: ignore[arg-type]
    # With the automatic release the task decides: a release entry is refused at construction.
    with pytest.raises(ValueError, match="payload_release='action'"):
        PayloadReleaseAction(_hover_env(9.8, -2.1))


def test_start_is_on_the_floor_at_the_takeoff_point_and_the_height_laser_is_on() -> None:
    env = gymnasium.make(ENV_ID)
    obs, info = env.reset(seed=5)
    p = info["state"]["position"]
    assert np.hypot(p[0], p[1]) <= 0.1 * math.sqrt(2) + 1e-9
    assert -p[2] == pytest.approx(0.18)
    assert "height_laser" in obs
    assert info["phase"] == "take_off"
    env.close()


# ------------------------------------------------------------------ the task without physics
def _task(**kwargs) -> tuple[SAFMCTask, np.ndarray]:
    plan = load_floor_plan("safmc2013")
    task = SAFMCTask(**kwargs)
    task.reset(plan, np.random.default_rng(0))
    w = np.asarray(plan.waypoints["mission"], float)
    return task, np.column_stack([w[:, 0], w[:, 1], -w[:, 2]])


def test_window_crossing_inside_the_frame_only() -> None:
    plan = load_floor_plan("safmc2013")
    (window,) = plan_windows(plan)
    a, b, bottom, top = window
    # The partition's centre line x = 5, the window y = 2.25 .. 3.75, sill 0.9, lintel 2.1.
    assert np.allclose(a, [5.0, 2.25]) and np.allclose(b, [5.0, 3.75]) and (bottom, top) == (0.9, 2.1)
    assert crosses_window(np.array([4.9, 3.0, -1.5]), np.array([5.1, 3.0, -1.5]), window)
    assert crosses_window(np.array([5.1, 3.0, -1.5]), np.array([4.9, 3.0, -1.5]), window)
    assert not crosses_window(np.array([4.9, 3.0, -0.5]), np.array([5.1, 3.0, -0.5]), window)  # below
    assert not crosses_window(np.array([4.9, 2.0, -1.5]), np.array([5.1, 2.0, -1.5]), window)  # beside
    assert not crosses_window(np.array([4.0, 3.0, -1.5]), np.array([4.9, 3.0, -1.5]), window)  # short


def test_phases_and_terms_along_the_mission() -> None:
    task, points = _task()
    w = task.weights
    assert task.phase == "take_off"
    seen = []
    total = {k: 0.0 for k in task.terms}
    # Jump along the path in 0.1 m hops (exact states, no physics).
    here = np.array([0.0, 0.0, -0.18])
    for target in points:
        while np.linalg.norm(target - here) > 1e-9:
            step = target - here
            here = here + step * min(1.0, 0.1 / float(np.linalg.norm(step)))
            terms = task.rewards(_ctx(_state(here)))
            for k, v in terms.items():
                total[k] += v
            if task.phase not in seen:
                seen.append(task.phase)
    assert seen == ["take_off", "to_window", "to_target", "release"]
    assert total["waypoint"] == pytest.approx(w.waypoint_bonus * len(points))
    assert total["window"] == pytest.approx(w.window_bonus)
    assert task.window_passed
    # Slow and over the target: the automatic release fires; fast or off-centre it does not.
    assert not task.wants_release(_state(points[-1], (0.2, 0.0, 0.0)))
    assert not task.wants_release(_state(points[-1] + [0.2, 0.0, 0.0]))
    assert task.wants_release(_state(points[-1] + [0.1, 0.0, 0.0], (0.05, 0.0, 0.0)))
    task.mark_released(points[-1])
    assert task.phase == "land" and not task.wants_release(_state(points[-1]))
    # The aim is now the landing goal, land_height up.
    assert np.allclose(task.goal_point(), [11.0, -3.2, -0.3])
    resting = [np.array([10.1, -2.0, -0.07]), np.zeros(3)]
    task.payload_state = lambda: (resting[0], resting[1])
    task.rewards(_ctx(_state([11.0, -3.2, -1.0])))  # too soon after the release to count
    assert not task.payload_landed
    for _ in range(5):
        terms = task.rewards(_ctx(_state([11.0, -3.2, -1.0])))
        if task.payload_landed:
            break
    assert task.drop_error == pytest.approx(0.1)
    assert terms["drop"] == pytest.approx(w.drop_bonus * (1.0 - 0.1 / 0.5))
    assert not task.done(_state([11.0, -3.2, -1.0]))
    terms = task.rewards(_ctx(_state([11.0, -3.2, -0.18], (0.0, 0.0, 0.05))))
    assert terms["land"] == w.land_bonus and task.phase == "landed"
    assert task.done(_state([11.0, -3.2, -0.18])) and task.success(_state([11.0, -3.2, -0.18]))


def test_a_wide_drop_or_a_crash_is_no_success() -> None:
    task, points = _task()
    task.index = len(points)
    task.mark_released(points[-1])
    task.payload_state = lambda: (np.array([10.6, -2.0, -0.07]), np.zeros(3))
    for _ in range(10):
        task.rewards(_ctx(_state([11.0, -3.2, -0.18])))
    assert task.landed and task.payload_landed
    assert task.drop_error == pytest.approx(0.6) and not task.success(_state([11.0, -3.2, -0.18]))
    task, points = _task()
    task.index = len(points)
    task.mark_released(points[-1])
    task.payload_state = lambda: (np.array([10.0, -2.0, -0.07]), np.zeros(3))
    for _ in range(10):
        task.rewards(_ctx(_state([10.0, -2.0, -0.18]), crashed=True))  # landed on the mat
    assert task.landed and not task.success(_state([10.0, -2.0, -0.18]))


def test_bad_configuration_is_refused() -> None:
    with pytest.raises(TaskError, match="payload_release"):
        SAFMCTask(payload_release="never")
    with pytest.raises(TaskError, match="release_radius"):
        SAFMCTask(release_radius=0.0)
    with pytest.raises(TaskError, match="has no start 'takeoff'"):
        gymnasium.make(ENV_ID, floor_plan="lab_room")
    plan = load_floor_plan("corner")
    plan = dataclasses.replace(
        plan,
        starts={**plan.starts, "takeoff": Pose((2.0, 2.0), 0.18, 0.0)},
        goals={**plan.goals, "drop_target": (2.0, 2.0, 1.0)},
        waypoints={**plan.waypoints, "mission": ((2.0, 2.0, 1.0), (2.5, 2.0, 1.0))},
    )
    with pytest.raises(TaskError, match="has no window"):
        gymnasium.make(ENV_ID, floor_plan=plan)
