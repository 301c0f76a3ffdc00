"""The World: its own PyBullet client, static bodies from the plan, vehicles, contacts, lifetime."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest

from uav_envs.maps import FloorPlan, load_floor_plan
from uav_envs.vehicles.quadrotor import Quadrotor
from uav_envs.world import World, WorldError

#: A closed 8 m x 6 m room (inner faces x = 0, x = 8, y = 0, y = 6) with a 1 m high plinth
#: and a 0.4 m round post of 1.5 m, for contact tests.
CONTACT_PLAN = {
    "name": "contact_room",
    "description": "contact test room",
    "bounds": {"x": [0.0, 8.0], "y": [0.0, 6.0], "height": [0.0, 3.0]},
    "ceiling": 3.0,
    "walls": [
        {
            "points": [[-0.1, -0.1], [8.1, -0.1], [8.1, 6.1], [-0.1, 6.1], [-0.1, -0.1]],
            "thickness": 0.2,
            "height": 3.0,
        }
    ],
    "pillars": [
        {"name": "plinth", "shape": "box", "center": [3.0, 3.0], "size": [1.0, 1.0], "height": 1.0},
        {"name": "post", "shape": "cylinder", "center": [6.0, 3.0], "radius": 0.2, "height": 1.5},
    ],
    "starts": {"hover": {"position": [1.0, 1.0], "height": 1.0, "yaw_deg": 0}},
}


def _rss_kib() -> int:
    """Resident set size of this process [KiB] (Linux ``/proc``; ``resource`` elsewhere)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    import resource

    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


@pytest.fixture
def room():
    w = World(FloorPlan.from_dict(CONTACT_PLAN))
    yield w
    w.close()


def test_one_direct_client_per_world_with_one_body_per_solid() -> None:
    a = World("corner")
    b = World("lab_room")
    try:
        assert a.client._client != b.client._client
        for w in (a, b):
            assert w.client.getConnectionInfo()["connectionMethod"] == pybullet.DIRECT
            # The static geometry is the plan's: one fixed body per solid, each mapped back.
            assert w.client.getNumBodies() == len(w.plan.solids)
            assert sorted(s.name for s in w.static_bodies.values()) == sorted(s.name for s in w.plan.solids)
            for body in w.static_bodies:
                assert w.client.getDynamicsInfo(body, -1)[0] == 0.0  # mass 0: fixed
    finally:
        a.close()
        b.close()


def test_reset_many_times_keeps_bodies_and_memory() -> None:
    world = World("lab_room")
    try:
        static = world.client.getNumBodies()
        airframe = Quadrotor()
        start = world.plan.start()
        position = (start.position[0], start.position[1], -start.height)
        counts = []
        rss = []
        for i in range(100):
            world.reset()
            assert world.vehicles == () and world.t == 0.0
            assert world.client.getNumBodies() == static
            world.add_vehicle(airframe, position)
            world.add_simple_body(position=(position[0] + 1.0, position[1], -0.5))
            for _ in range(3):
                world.step()
            counts.append(world.client.getNumBodies())
            if i == 9:
                rss.append(_rss_kib())
        rss.append(_rss_kib())
        assert counts == [static + 2] * 100
        # After a warm-up, 90 more resets may not grow the process by more than 8 MiB (a leak
        # of one body, shape or scene per reset would be several MiB here).
        assert rss[1] - rss[0] < 8 * 1024, rss
    finally:
        world.close()


def test_reset_restores_moving_boxes_and_time(room) -> None:
    room.add_moving_box("door", size=(0.9, 0.05, 2.0), position=(4.0, 0.1, -1.0))
    room.set_moving_pose("door", (4.0, 2.0, -1.0))
    body = room.add_simple_body()
    room.step()
    room.reset()
    assert room.t == 0.0 and room.step_count == 0 and room.vehicles == ()
    with pytest.raises(pybullet.error):
        room.client.getBasePositionAndOrientation(body)
    # The door is back at y = 0.1: a ray from y = 1 towards -y meets its face at y = 0.125.
    assert room.cast([[4.0, 1.0, -1.0]], [[0.0, -1.0, 0.0]])[0] == pytest.approx(0.875, abs=1e-5)


def test_two_worlds_are_independent() -> None:
    a = World(FloorPlan.from_dict(CONTACT_PLAN))
    b = World(FloorPlan.from_dict(CONTACT_PLAN))
    try:
        n_b = b.client.getNumBodies()
        body_a = a.add_simple_body(position=(1.0, 1.0, -2.0))
        body_b = b.add_simple_body(position=(1.0, 1.0, -2.0))
        assert b.client.getNumBodies() == n_b + 1
        for _ in range(120):  # half a second of free fall in a only
            a.step()
        za = a.state(body_a).position[2]
        zb = b.state(body_b).position[2]
        assert zb == pytest.approx(-2.0, abs=1e-9)
        # Free fall from rest: z = z0 + g t^2 / 2 (NED, down positive), t = 120 / 240 s.
        assert za == pytest.approx(-2.0 + 0.5 * 9.781 * 0.5**2, abs=0.02)
        # A moving box in a is not seen in b.
        a.add_moving_box("crate", (0.5, 0.5, 0.5), (2.0, 1.0, -2.0))
        assert a.cast([[1.0, 1.0, -2.0]], [[1.0, 0.0, 0.0]])[0] == pytest.approx(0.75, abs=1e-5)
        assert b.cast([[1.0, 1.0, -2.0]], [[1.0, 0.0, 0.0]])[0] == pytest.approx(7.0, abs=1e-5)
        a.close()
        # b keeps working after a is closed.
        b.step()
        assert b.state(body_b).position[2] > -2.0
    finally:
        a.close()
        b.close()


def test_close_twice_is_safe_and_closed_world_refuses_work() -> None:
    w = World("corner")
    w.close()
    w.close()
    assert w.closed
    with pytest.raises(WorldError, match="closed"):
        w.step()
    with pytest.raises(WorldError, match="closed"):
        w.cast([[1.0, 1.0, -1.0]], [[1.0, 0.0, 0.0]])
    with pytest.raises(WorldError, match="closed"):
        w.reset()
    with World("corner") as w2:
        pass
    assert w2.closed
    w2.close()


def test_contacts_name_the_plinth_a_box_is_dropped_on(room) -> None:
    body = room.add_simple_body(mass=0.5, half_extents=(0.1, 0.1, 0.05), position=(3.0, 3.0, -1.6))
    assert room.touched(body) == set()
    for _ in range(720):  # 3 s
        room.step()
    contacts = room.contacts(body)
    assert contacts and {c.other for c in contacts} == {"plinth"}
    assert {c.kind for c in contacts} == {"pillar"}
    for c in contacts:
        # On the plinth's top face (1 m up), the normal pointing up (NED -z) towards the box.
        assert c.position[2] == pytest.approx(-1.0, abs=2e-3)
        np.testing.assert_allclose(c.normal, [0.0, 0.0, -1.0], atol=1e-3)
    # The box rests there: 1 m plus its half height.
    assert room.state(body).position[2] == pytest.approx(-1.05, abs=3e-3)
    # It carries its weight: the normal forces sum to m g.
    assert sum(c.normal_force for c in contacts) == pytest.approx(0.5 * 9.781, rel=0.05)
    assert room.touches_static(body)
    assert room.touched(body, static_only=True) == {"plinth"}


@pytest.mark.parametrize(
    ("position", "expected"),
    [((5.0, 3.0, -1.0), "post"), ((7.0, 3.0, -2.0), "walls[0] segment 1 piece 0")],
    ids=["round post", "north wall"],
)
def test_contacts_name_the_solid_hit_from_the_side(room, position, expected) -> None:
    """A box thrown north at 4 m/s into the post at x = 6 or the wall face at x = 8."""
    body = room.add_simple_body(mass=0.3, half_extents=(0.1, 0.1, 0.1), position=position)
    room.set_velocity(body, [4.0, 0.0, 0.0])
    seen: set[str] = set()
    for _ in range(240):
        room.step()
        for c in room.contacts(body):
            if c.kind == "floor":
                continue
            seen.add(c.other)
            # The solid 1 cm behind the contact point, found by the plan itself, is the one named.
            solid = room.plan.obstacle_at(c.position - 0.01 * c.normal)
            assert solid is not None and solid.name == c.other, (c, solid)
            # The contact normal points back south, towards the box.
            assert c.normal[0] < -0.9
        if seen:
            break
    assert seen == {expected}
    if expected.startswith("walls"):
        wall = next(s for s in room.plan.solids if s.name == expected)
        assert wall.kind == "wall" and wall.center[0] == pytest.approx(8.1)


def test_gui_without_display_is_a_clear_error(monkeypatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    with pytest.raises(WorldError, match="display"):
        World("corner", gui=True)


def test_bad_arguments_are_named() -> None:
    with pytest.raises(ValueError, match="timestep"):
        World("corner", timestep=0.0)
    with pytest.raises(ValueError, match="timestep"):
        World("corner", timestep=math.nan)
    with pytest.raises(ValueError, match="box_shape"):
        World("corner", box_shape="sphere")  # type: ignore[arg-type]
    with World("corner") as w:
        with pytest.raises(WorldError, match="not a vehicle"):
            w.remove_body(12345)
        with pytest.raises(WorldError, match="no moving box"):
            w.set_moving_pose("nothing", (0.0, 0.0, 0.0))


def test_step_applies_the_airframe_and_advances_time() -> None:
    with World("corner", timestep=1 / 500) as w:
        start = w.plan.start()
        body = w.add_vehicle(Quadrotor(), (start.position[0], start.position[1], -start.height))
        for _ in range(50):
            w.step()
        assert w.t == pytest.approx(0.1)
        assert w.step_count == 50
        s = w.state(body)
        assert np.all(np.isfinite(s.position)) and np.all(np.isfinite(s.velocity))


def test_set_velocity_and_pose_give_the_ned_state(room) -> None:
    euler = (0.2, -0.1, 2.0)
    body = room.add_vehicle(Quadrotor(), (1.0, 1.0, -2.0), euler)
    room.set_velocity(body, [0.5, -0.3, 0.2], [0.4, -0.2, 0.3])
    s = room.state(body)
    np.testing.assert_allclose(s.velocity, [0.5, -0.3, 0.2], atol=1e-12)
    np.testing.assert_allclose(s.body_rates, [0.4, -0.2, 0.3], atol=1e-9)
    np.testing.assert_allclose(s.euler, euler, atol=1e-9)
    room.set_pose(body, (2.0, 3.0, -1.0), (0.0, 0.3, -1.0))
    s = room.state(body)
    np.testing.assert_allclose(s.position, (2.0, 3.0, -1.0), atol=1e-12)
    np.testing.assert_allclose(s.euler, (0.0, 0.3, -1.0), atol=1e-9)
    np.testing.assert_allclose(s.velocity, 0.0, atol=1e-12)  # PyBullet stops the teleported body


def test_advance_gathers_contacts_and_reads_free_fall_as_zero_specific_force(room) -> None:
    """An accelerometer in free fall reads 0; at rest on the plinth, R^T (-g e_3) = (0, 0, -g)."""
    body = room.add_simple_body(mass=0.3, half_extents=(0.1, 0.1, 0.1), position=(3.0, 3.0, -2.5))
    first = room.observe(body)
    np.testing.assert_allclose(first.specific_force, [0.0, 0.0, -9.781], atol=1e-12)
    falling = room.advance(body, substeps=12, step_hz=20.0)  # 0.05 s at 240 Hz, no contact yet
    assert falling.contacts == []
    np.testing.assert_allclose(falling.specific_force, 0.0, atol=1e-6)
    assert falling.state.velocity[2] == pytest.approx(9.781 * 0.05, rel=1e-6)
    touched: set[str] = set()
    for _ in range(40):  # two more seconds: it lands on the plinth 1.5 m below and settles
        result = room.advance(body, substeps=12)
        touched |= {c.other for c in result.contacts}
    assert touched == {"plinth"}
    np.testing.assert_allclose(result.specific_force, [0.0, 0.0, -9.781], atol=1e-3)
    with pytest.raises(WorldError, match="not a vehicle"):
        room.advance(body + 100, substeps=1)


def test_packaged_plans_build() -> None:
    from uav_envs.maps import packaged_floor_plans

    for name in packaged_floor_plans():
        plan = load_floor_plan(name)
        with World(plan) as w:
            assert w.client.getNumBodies() == len(plan.solids)
