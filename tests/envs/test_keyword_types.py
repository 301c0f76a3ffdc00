"""Keywords of the wrong type get the suite's own error, naming the keyword, not numpy's or
Python's conversion error."""

from __future__ import annotations

import gymnasium
import pytest

import uav_envs  # noqa: F401
from uav_envs.envs.config import EnvConfigError
from uav_envs.maps import MapError, load_floor_plan
from uav_envs.tasks.base import TaskError
from uav_envs.vehicles.base import RandomizationBounds


@pytest.mark.parametrize("size", ["big", (1.0, 2.0, 3.0), ("a", "b")])
def test_navigate_plan_size_of_the_wrong_kind(size: object) -> None:
    with pytest.raises(EnvConfigError, match=r"plan_size must be two sides in \[3, 60.0\] m, got"):
        gymnasium.make("uav_envs/QuadNavigate-v0", plan_size=size)


def test_a_weight_past_the_float_range_is_named() -> None:
    message = "position_weight must be finite and >= 0, got an integer of about 401 digits"
    with pytest.raises(TaskError, match=message):
        gymnasium.make("uav_envs/QuadHover-v0", position_weight=10**400)
    with pytest.raises(TaskError, match="about 5001 digits"):  # past Python's int-to-text limit
        gymnasium.make("uav_envs/QuadHover-v0", position_weight=10**5000)


@pytest.mark.parametrize(
    ("bounds", "message"),
    [
        ({"gains": (1.0,)}, r"gains must be a pair of numbers \(low, high\), got \(1.0,\)"),
        ({"mass": "x"}, r"mass must be a pair of numbers \(low, high\), got 'x'"),
        ({"inertia": (True, 1.0)}, "inertia must be a pair of numbers"),
        ({"mass": (0.9, 10**400)}, "mass must be finite"),
        ({"mass": (1.1, 0.9)}, r"mass must satisfy 0 < low <= high"),
    ],
)
def test_randomization_bounds_name_the_field(bounds: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        RandomizationBounds(**bounds)  # type: ignore[arg-type]


@pytest.mark.parametrize(("plan", "what"), [(3, "int 3"), ({"name": "x"}, "dict {'name': 'x'}")])
def test_a_floor_plan_of_the_wrong_type(plan: object, what: str) -> None:
    with pytest.raises(MapError, match=f"a packaged plan's name or a path to a YAML file, got {what}"):
        load_floor_plan(plan)  # type: ignore[arg-type]
    with pytest.raises(MapError, match="got " + what.split()[0]):
        gymnasium.make("uav_envs/QuadHover-v0", floor_plan=plan)


@pytest.mark.parametrize("steps", ["x", 2.5, True, 0])
def test_vector_max_episode_steps_must_be_an_integer(steps: object) -> None:
    with pytest.raises(ValueError, match=r"max_episode_steps must be an integer >= 1 or None"):
        gymnasium.make_vec(
            "uav_envs/QuadHover-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            max_episode_steps=steps,
        )


def test_reset_options_must_be_a_dict() -> None:
    env = gymnasium.make("uav_envs/QuadHover-v0")
    with pytest.raises(TypeError, match="reset: options must be a dict or None, got str 'x'"):
        env.reset(options="x")  # type: ignore[arg-type]
    env.reset(seed=0, options={})  # a dict, even with nothing in it, is taken
    env.close()


def test_a_wall_follow_target_speed_beyond_flight_is_refused() -> None:
    with pytest.raises(TaskError, match="target_speed must be at most 10 m/s"):
        gymnasium.make("uav_envs/QuadWallFollow-v0", target_speed=1e6)
