"""Sensors by name and equipment by airframe: what the environments are built from."""

from __future__ import annotations

import dataclasses

import gymnasium
import numpy as np
import pytest

import uav_envs  # noqa: F401  (registers the ids)
from baselines.agents.base import SENSOR_OBS_KEYS
from uav_envs.envs import HoverEnv, NavigateEnv
from uav_envs.envs.config import COMMON_DEFAULTS, CommonKeywords
from uav_envs.sensors.base import Mount, Sensor
from uav_envs.sensors.registry import SENSORS, SensorOptions
from uav_envs.tasks.hover import HoverWeights
from uav_envs.vehicles.registry import AIRFRAMES


def test_sensor_only_agents_read_exactly_the_sensor_entries() -> None:
    env = gymnasium.make("uav_envs/QuadHover-v0", camera="down", height_laser=True)
    try:
        obs, _ = env.reset(seed=0)
        assert set(obs) - {"goal"} == SENSOR_OBS_KEYS == set(SENSORS)
        # The observation lists the sensors in the registry's order.
        assert [k for k in env.unwrapped.suite.sensors] == list(SENSORS)
    finally:
        env.close()


@pytest.mark.parametrize("airframe", sorted(AIRFRAMES))
def test_default_sensors_are_the_airframes_equipment(airframe: str) -> None:
    equipment = AIRFRAMES[airframe]
    env = gymnasium.make("uav_envs/QuadHover-v0", airframe=airframe, camera="forward")
    try:
        u = env.unwrapped
        assert u.equipment is equipment
        assert u.suite.sensors["laser"].spec.name == equipment.laser
        assert u.suite.sensors["imu"].spec.name == equipment.imu
        assert u.suite.sensors["camera"].spec.name == equipment.camera
        assert u.suite.sensors["baro"].spec.name == equipment.barometer
        assert u.physics_hz == equipment.physics_hz
        assert isinstance(u.airframe, type(equipment.factory()))
    finally:
        env.close()


class _Altimeter(Sensor):
    """A made-up sensor: the height at 20 Hz."""

    def __init__(self) -> None:
        super().__init__(20.0, Mount.identity(), 0.0)
        self._space = gymnasium.spaces.Box(0.0, 10.0, (1,), np.float32)

    @property
    def observation_space(self) -> gymnasium.spaces.Box:
        return self._space

    def sample(self, ctx):  # type: ignore[no-untyped-def]
        return np.array([ctx.state.height], dtype=np.float32)


def test_a_registered_sensor_reaches_the_observation(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[SensorOptions] = []

    def factory(options: SensorOptions) -> Sensor:
        seen.append(options)
        return _Altimeter()

    monkeypatch.setitem(SENSORS, "altimeter", factory)
    env = gymnasium.make("uav_envs/CoaxialHover-v0")
    try:
        obs, info = env.reset(seed=0)
        assert "altimeter" in env.observation_space.spaces
        height = -info["state"]["position"][2]
        assert obs["altimeter"][0] == pytest.approx(height, abs=1e-6)
        assert seen[0].equipment is AIRFRAMES["coaxial"] and seen[0].keywords["airframe"] == "coaxial"
    finally:
        env.close()


def test_keywords_are_the_common_ones_the_weights_and_the_tasks() -> None:
    defaults = HoverEnv.keyword_defaults()
    assert set(CommonKeywords.__annotations__) == set(COMMON_DEFAULTS)
    assert list(defaults)[: len(COMMON_DEFAULTS)] == list(COMMON_DEFAULTS)
    assert defaults["floor_plan"] == "corner" and NavigateEnv.keyword_defaults()["floor_plan"] is None
    assert {f.name: defaults[f.name] for f in dataclasses.fields(HoverWeights)} == vars(HoverWeights())
    assert defaults["success_radius"] == 0.5
    assert NavigateEnv.keyword_defaults()["plan_size"] == (16.0, 12.0)
