"""The grid planner against a second shortest-path implementation, and the Navigate agents in flight."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import gymnasium
import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

import uav_envs  # noqa: F401
from baselines.agents import AgentError, make_agent
from baselines.agents.navigate import NavigateConfig, clearance_grid, plan_route
from baselines.planning.grid import ClearanceGrid, PlanningError, astar, prune
from tests.baselines.door_plans import two_rooms
from uav_envs.maps.generator import generate_floor_plan


def _room_with_gap(n: int = 40, gap: tuple[int, int] = (30, 36)) -> ClearanceGrid:
    """A 4 m square room (0.1 m cells) split by a wall along x = 2 m with a gap in it."""
    from scipy import ndimage

    occ = np.zeros((n, n), dtype=bool)
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    occ[n // 2, :] = True
    occ[n // 2, gap[0] : gap[1]] = False
    return ClearanceGrid(ndimage.distance_transform_edt(~occ) * 0.1, (0.0, 0.0), 0.1)


def _path_length(p: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def _dijkstra_length(grid: ClearanceGrid, s: tuple[int, int], g: tuple[int, int], clearance: float) -> float:
    """Shortest 8-connected path length over the free cells (no corner cutting), by scipy."""
    free = grid.distance >= clearance
    nx, ny = free.shape
    rows, cols, w = [], [], []
    for i in range(nx):
        for j in range(ny):
            if not free[i, j]:
                continue
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = i + di, j + dj
                    if (di, dj) == (0, 0) or not (0 <= a < nx and 0 <= b < ny) or not free[a, b]:
                        continue
                    if di and dj and not (free[i + di, j] and free[i, j + dj]):
                        continue
                    rows.append(i * ny + j)
                    cols.append(a * ny + b)
                    w.append(math.hypot(di, dj) * grid.resolution)
    graph = coo_matrix((w, (rows, cols)), shape=(nx * ny, nx * ny)).tocsr()
    return float(dijkstra(graph, indices=s[0] * ny + s[1])[g[0] * ny + g[1]])


def test_astar_is_as_short_as_dijkstra_through_the_gap() -> None:
    grid = _room_with_gap()
    start, goal = grid.centre((8, 8)), grid.centre((32, 8))
    path = astar(grid, start, goal, clearance=0.2, wall_weight=0.0)
    ref = _dijkstra_length(grid, (8, 8), (32, 8), 0.2)
    assert _path_length(path) == pytest.approx(ref, rel=1e-9)
    assert ref > 2.4 + 1.0  # the detour through the gap (y = 3.0-3.6 m) is real
    on_wall = path[np.abs(path[:, 0] - 2.05) < 0.06]
    assert len(on_wall) and np.all((on_wall[:, 1] > 3.0) & (on_wall[:, 1] < 3.6))  # it crosses in the gap


def test_prune_keeps_clearance_and_straightens() -> None:
    grid = _room_with_gap()
    start, goal = grid.centre((8, 8)), grid.centre((32, 8))
    path = astar(grid, start, goal, clearance=0.2)
    short = prune(grid, path, 0.2)
    assert 3 <= len(short) < len(path)
    assert np.all(short[0] == start) and np.all(short[-1] == goal)
    for a, b in itertools.pairwise(short):
        assert grid.clearance_along(a, b) >= 0.2
    assert _path_length(short) <= _path_length(path) + 1e-9
    # An open room: one straight leg.
    open_room = _room_with_gap(gap=(1, 39))
    leg = prune(open_room, astar(open_room, (0.5, 0.5), (3.5, 3.5), 0.2), 0.2)
    assert len(leg) == 2


def test_planner_refuses_blocked_and_bad_input() -> None:
    grid = _room_with_gap(gap=(20, 20))  # no gap
    with pytest.raises(PlanningError, match="no path"):
        astar(grid, grid.centre((8, 8)), grid.centre((32, 8)), 0.2)
    with pytest.raises(PlanningError, match="start cell"):
        astar(grid, (0.05, 0.05), (1.0, 1.0), 0.2)
    with pytest.raises(PlanningError, match="shape"):
        prune(grid, np.zeros((1, 2)), 0.2)
    with pytest.raises(AgentError, match="speed"):
        NavigateConfig(speed=0.0)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_routes_on_generated_plans_are_free(seed: int) -> None:
    """Every leg of a route keeps the radius from every solid, by the plan's own test (is_free)."""
    plan = generate_floor_plan(seed)
    start, goal = plan.start("start").ned, np.array([*plan.goals["goal"][:2], -plan.goals["goal"][2]])
    route = plan_route(plan, start, goal, 0.43, NavigateConfig())
    assert np.allclose(route[0, :2], start[:2]) and np.allclose(route[-1, :2], goal[:2])
    for a, b in itertools.pairwise(route):
        for u in np.linspace(0.0, 1.0, 40):
            p = a + u * (b - a)
            assert plan.is_free([p[0], p[1], -p[2]], clearance=0.43), (seed, p)
    (x0, x1), (y0, y1), _ = plan.bounds
    assert clearance_grid(plan, 1.0, 0.55).distance.shape == (round((x1 - x0) / 0.1), round((y1 - y0) / 0.1))


def _route_is_free(plan, route: np.ndarray, radius: float) -> bool:
    return all(
        plan.is_free([p[0], p[1], -p[2]], clearance=radius)
        for a, b in itertools.pairwise(route)
        for p in (a + u * (b - a) for u in np.linspace(0.0, 1.0, 40))
    )


def test_an_end_inside_the_planning_margin_is_joined_by_a_short_free_leg() -> None:
    """Generated ends have their own clearance plus a cell, which can be below a vehicle's radius
    plus the margin (QuadNavigate-v0 seed 102: 0.50 m against 0.55 m): the route still reaches
    such an end, by a leg from the inflated free space that keeps the radius (the plan's own
    ``is_free``); an end where the vehicle does not fit is refused by name."""
    plan, radius, config = generate_floor_plan(1), 0.43, NavigateConfig()
    hard = radius + config.margin
    start = plan.start("start").ned
    grid = clearance_grid(plan, -start[2], hard)
    goal_xy = plan.goals["goal"][:2]
    # Unchanged where both ends have the clearance: A* and the pruning as they are.
    goal = np.array([*goal_xy, start[2]])
    expected = prune(grid, astar(grid, start[:2], goal[:2], hard, config.preferred, config.wall_weight),
                     radius + config.sight_margin)  # fmt: skip
    assert np.array_equal(plan_route(plan, start, goal, radius, config)[:, :2], expected)
    # Goals between the radius and the planning clearance, at increasing distances from the start.
    d = grid.distance
    inside = np.argwhere((d >= radius + 0.02) & (d < hard - 0.01))
    far = np.linalg.norm([grid.centre(tuple(c)) - start[:2] for c in inside], axis=1)
    for k in np.argsort(far)[:: max(1, len(inside) // 6)][:6]:
        goal = np.array([*grid.centre(tuple(inside[k])), start[2]])
        route = plan_route(plan, start, goal, radius, config)
        assert np.array_equal(route[-1, :2], goal[:2]) and np.array_equal(route[0, :2], start[:2])
        assert (
            np.linalg.norm(route[-1, :2] - route[-2, :2]) <= hard + 1e-9
            or grid.clearance_along(route[-2, :2], route[-1, :2]) >= radius + config.sight_margin
        )
        assert _route_is_free(plan, route, radius), goal
    # A goal where the vehicle does not fit.
    tight = np.argwhere((d > 0.1) & (d < radius - 0.05))[0]
    with pytest.raises(PlanningError, match=r"goal .* clearance and no cell"):
        plan_route(plan, start, np.array([*grid.centre(tuple(tight)), start[2]]), radius, config)


def test_a_door_narrower_than_the_margin_allows_is_planned_with_less_margin() -> None:
    """The quadrotor asks 0.55 m (0.43 m radius + 0.12 m) from every wall, so a 1.0 m door has no
    route with the margin; the route through it keeps the radius (``is_free``) and passes the
    door's middle, and a door the vehicle does not fit (0.8 m) is refused."""
    radius, config, start, goal = (
        0.43,
        NavigateConfig(),
        np.array([2.0, 2.0, -1.0]),
        np.array([6.0, 2.0, -1.0]),
    )
    plan = two_rooms(1.0)
    grid = clearance_grid(plan, 1.0, radius + config.margin)
    with pytest.raises(PlanningError, match="no path"):
        astar(grid, start[:2], goal[:2], radius + config.margin)
    route = plan_route(plan, start, goal, radius, config)
    assert _route_is_free(plan, route, radius)
    through = [a + u * (b - a) for a, b in itertools.pairwise(route) for u in np.linspace(0, 1, 200)]
    at_door = min(through, key=lambda p: abs(p[0] - 4.0))
    assert abs(at_door[0] - 4.0) < 0.05 and abs(at_door[1] - 2.0) <= 0.07
    # A wide door: the margin as before (A* on the full margin, pruned).
    wide = two_rooms(1.4)
    grid = clearance_grid(wide, 1.0, radius + config.margin)
    expected = prune(grid, astar(grid, start[:2], goal[:2], radius + config.margin, config.preferred,
                                 config.wall_weight), radius + config.sight_margin)  # fmt: skip
    assert np.array_equal(plan_route(wide, start, goal, radius, config)[:, :2], expected)
    refused = "also with the margin halved, with 0.04 m to spare, and with solids within"
    with pytest.raises(PlanningError, match=refused):
        plan_route(two_rooms(0.8), start, goal, radius, config)
    # A 0.92 m door leaves the quadrotor's 0.86 m 0.03 m either side, under min_spare: no route,
    # not a graze (the grid, whose distances run between cell centres, has 0.5 m there).
    with pytest.raises(
        PlanningError, match=r"passes 0.03 m beside the vehicle .* a passage about 0.92 m wide"
    ):
        plan_route(two_rooms(0.92), start, goal, radius, config)
    door = two_rooms(0.92)
    assert _route_is_free(door, plan_route(door, start, goal, radius, replace(config, min_spare=0.0)), radius)
    assert _route_is_free(two_rooms(0.95), plan_route(two_rooms(0.95), start, goal, radius, config), radius)


def test_quadnavigate_seed_102_is_planned() -> None:
    """The episode whose goal cell has 0.50 m clearance (0.55 m asked) gets a free route to it."""
    env = gymnasium.make("uav_envs/QuadNavigate-v0")
    env.reset(seed=102)
    task_env = env.unwrapped
    plan = task_env.plan
    start = plan.start("start").ned
    gx, gy, gz = plan.goals["goal"]
    goal = np.array([gx, gy, -gz])
    grid = clearance_grid(plan, gz, 0.55)
    assert grid.distance[grid.cell(goal[:2])] < 0.55  # the case this covers
    route = plan_route(plan, start, goal, 0.43, NavigateConfig())
    assert np.array_equal(route[-1, :2], goal[:2]) and _route_is_free(plan, route, 0.43)
    env.close()


def test_agents_are_registered_for_navigate() -> None:
    from baselines.agents import AGENTS, default_agent

    for env_id in ("uav_envs/QuadNavigate-v0", "uav_envs/CoaxialNavigate-v0"):
        name = default_agent(env_id)
        assert AGENTS[name].task == "navigate" and AGENTS[name].measures == "oracle"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("env_id", "agent"),
    [
        ("uav_envs/QuadNavigate-v0", "quadrotor-navigate-oracle"),
        ("uav_envs/CoaxialNavigate-v0", "coaxial-navigate-oracle"),
    ],
)
def test_navigate_agent_reaches_the_goal(env_id: str, agent: str) -> None:
    """Seed 2 (an 8 m route through a door) is reached without a collision in about 16-18 s."""
    from baselines.evaluate import run_episode

    env = gymnasium.make(env_id, max_episode_steps=1500)
    pilot = make_agent(agent, env)
    log = run_episode(env, pilot, seed=2)
    env.close()
    assert log.success and not log.collision
    goal = log.goal
    assert goal is not None and np.linalg.norm(np.array(log.position[-1]) - goal) <= 0.5
    assert log.t[-1] < 25.0
