"""Vector-environment throughput: one environment against N vehicles in one process.

Figures (``QuadHover-v0``, default sensors, 50 Hz control, random small sticks, resets after an
episode's end included), each the median over ``repeats`` timed runs of about
:data:`VEHICLE_STEPS` vehicle steps; the configurations take turns within each repeat, so that a
change of the machine's load falls on all of them alike:

* ``vector_single_steps_per_s``: one environment made with ``gymnasium.make``;
* ``vector_n{1,4,16,64}_steps_per_s``: :class:`uav_envs.vector.UavVectorEnv` of N vehicles
  (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``), vehicle steps per
  second, and ``vector_n*_speedup``, its ratio to the single environment;
* ``vector_n16_loop_*``: the same 16 vehicles stepped one after the other, each by its own
  ``step``, without the shared physics and sensor work of :mod:`uav_envs.vector.lockstep` (what
  that sharing gains);
* ``vector_2x16_steps_per_s`` / ``_speedup``: two processes of 16 vehicles at once, their vehicle
  steps added;
* ``*_cpu_*``: the same divided by the process's CPU time (the cost, without the waiting for a
  core on a shared machine);
* ``vector_scan_single_ms``: one 1081-beam UTM-30LX scan cast by the Embree caster in one call
  (CPU time, as the figures below),
  ``vector_scan_batched16_per_scan_ms``: 16 such scans from 16 origins in one call, per scan
  (the results are checked to equal the single casts to the bit), and
  ``vector_scan_raytestbatch_ms``: PyBullet's ``rayTestBatch`` of one scan;
* ``vector_engine_*`` [us, CPU]: PyBullet's own cost of a physics sub-step (:func:`engine_costs`);
* ``vector_floor_*`` [us, CPU] and ``vector_ceiling_speedup``: the cost of a vehicle step that
  no batching in Python removes (the sub-steps' ``stepSimulation`` and per-body reads and
  writes, the laser's casts) and the largest ratio to one environment it leaves
  (:func:`vehicle_floor`, :func:`ceiling`; ``python -m bench.vector_bench --ceiling`` measures
  only these, in a few seconds);
* ``vector_shared_world_*``: whether one world shared by the vehicles of a plan would keep
  each vehicle's numbers to the bit (:func:`shared_world_bits`).

After the figures the command prints one line per target of :data:`TARGETS` that the run
measured (the ratio, the target and whether it is met) and the floor's ceiling
(:func:`summary`).

``python -m bench.vector_bench --profile`` also prints where a vector step of 16 vehicles spends
its time (cProfile, the entries with the most own time); ``--phases`` prints instead the CPU time
per vehicle step of each phase of the step, without a profiler (:func:`phases`: cProfile's
per-call charge inflates the phases made of many small calls). ``python -m bench.vector_bench
--against TREE`` compares this tree with another one (a worktree of an earlier commit) instead:
the single environment and 1, 4, 16 and 64 vehicles (``--sizes``), each in pairs of processes
pinned to one core and taking turns block by block (:func:`against`), the CPU time per vehicle
step and its ratio, the median over ``--pairs`` pairs.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import multiprocessing as mp
import pstats
import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np

import uav_envs  # noqa: F401  (registers the ids)

ENV_ID = "uav_envs/QuadHover-v0"
#: Vehicle steps in each timed run (a run of N vehicles takes ``VEHICLE_STEPS / N`` vector steps).
VEHICLE_STEPS = 384
#: The vehicle counts measured.
SIZES = (1, 4, 16, 64)
#: Stick amplitude of the random actions (small: most episodes last).
AMPLITUDE = 0.2
#: The targets the figures are read against (:func:`summary`): ``(figure, what, at least)``.
TARGETS = (
    ("vector_n16_speedup", "16 vehicles in one process, times one environment", 6.0),
    ("vector_2x16_speedup", "2 processes of 16 vehicles, times one environment", 10.0),
    ("vector_scan_embree_speedup", "a 1081-beam Embree scan, times rayTestBatch", 10.0),
)


class _Runner:
    """One configuration: a single environment (``n=0``) or a vector of ``n`` vehicles."""

    def __init__(self, n: int, seed: int = 0, together: bool = True, env_id: str = ENV_ID) -> None:
        self.n = n
        self.rng = np.random.default_rng(seed)
        if n == 0:
            self.env: Any = gymnasium.make(env_id)
        else:
            self.env = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
            # The reference without shared work: each vehicle's own step, one after the other.
            self.env.unwrapped._together = self.env.unwrapped._together and together
        self.env.reset(seed=seed)
        self.run(max(8, 2 * max(n, 1)))  # first-use costs

    def run(self, vehicle_steps: int) -> tuple[int, float, float]:
        """Run about ``vehicle_steps`` vehicle steps; ``(steps done, wall [s], CPU [s])``."""
        n = max(self.n, 1)
        steps = max(1, vehicle_steps // n)
        shape = (4,) if self.n == 0 else (n, 4)
        actions = (AMPLITUDE * self.rng.uniform(-1.0, 1.0, size=(steps, *shape))).astype(np.float32)
        t0, c0 = time.perf_counter(), time.process_time()
        if self.n == 0:
            for a in actions:
                _, _, terminated, truncated, _ = self.env.step(a)
                if terminated or truncated:
                    self.env.reset()
        else:
            for a in actions:
                self.env.step(a)
        return steps * n, time.perf_counter() - t0, time.process_time() - c0

    def close(self) -> None:
        self.env.close()


def _worker(n: int, seconds: float, start: Any, out: Any, env_id: str = ENV_ID) -> None:
    runner = _Runner(n, seed=n, env_id=env_id)
    start.wait()
    steps, wall, cpu = 0, 0.0, 0.0
    while wall < seconds:
        s, w, c = runner.run(4 * n)
        steps, wall, cpu = steps + s, wall + w, cpu + c
    runner.close()
    out.put((steps, wall, cpu))


def two_process_rate(n: int = 16, seconds: float = 6.0, env_id: str = ENV_ID) -> tuple[float, float]:
    """Vehicle steps per second of two processes of ``n`` vehicles running at once.

    Returns:
        ``(wall steps/s, CPU steps/s)``: the two processes' steps over the longer wall time,
        and their steps over their CPU time (each process's rate per CPU second, added).
    """
    ctx = mp.get_context("spawn")
    start, out = ctx.Barrier(3), ctx.Queue()
    procs = [ctx.Process(target=_worker, args=(n, seconds, start, out, env_id)) for _ in range(2)]
    for p in procs:
        p.start()
    start.wait()
    results = [out.get() for _ in procs]
    for p in procs:
        p.join()
    wall = sum(s for s, _, _ in results) / max(w for _, w, _ in results)
    cpu = sum(s / c for s, _, c in results)
    return wall, cpu


def throughput(repeats: int = 3, sizes: tuple[int, ...] = SIZES, env_id: str = ENV_ID) -> dict[str, float]:
    """Median vehicle steps per second of the single environment and of each vector size, and of
    16 vehicles stepped one after the other (``n16_loop``: no shared physics or sensor work), of
    ``env_id``."""
    runners = {
        0: _Runner(0, env_id=env_id),
        **{n: _Runner(n, env_id=env_id) for n in sizes},
        -16: _Runner(16, together=False, env_id=env_id),
    }
    wall: dict[int, list[float]] = {n: [] for n in runners}
    cpu: dict[int, list[float]] = {n: [] for n in runners}
    try:
        for _ in range(repeats):
            for n, runner in runners.items():
                steps, w, c = runner.run(VEHICLE_STEPS)
                wall[n].append(steps / w)
                cpu[n].append(steps / max(c, 1e-9))
    finally:
        for runner in runners.values():
            runner.close()
    out: dict[str, float] = {}
    single, single_cpu = statistics.median(wall[0]), statistics.median(cpu[0])
    out["vector_single_steps_per_s"] = single
    out["vector_single_cpu_steps_per_s"] = single_cpu
    for n in sizes:
        out[f"vector_n{n}_steps_per_s"] = statistics.median(wall[n])
        out[f"vector_n{n}_speedup"] = statistics.median(wall[n]) / single
        out[f"vector_n{n}_cpu_steps_per_s"] = statistics.median(cpu[n])
        out[f"vector_n{n}_cpu_speedup"] = statistics.median(cpu[n]) / single_cpu
    out["vector_n16_loop_steps_per_s"] = statistics.median(wall[-16])
    out["vector_n16_loop_speedup"] = statistics.median(wall[-16]) / single
    out["vector_n16_loop_cpu_speedup"] = statistics.median(cpu[-16]) / single_cpu
    return out


def scan_costs(repeats: int = 7, n: int = 16) -> dict[str, float]:
    """The Embree caster's cost of one scan alone and of ``n`` scans in one call, per scan.

    Raises:
        AssertionError: If the batched call's ranges differ from the single casts' in any bit.
    """
    from uav_envs.maps import load_floor_plan
    from uav_envs.sensors.laser import Laser
    from uav_envs.state import VehicleState
    from uav_envs.world import World

    world = World(load_floor_plan("corner"), box_shape="mesh")
    try:
        laser = Laser("UTM-30LX")
        rng = np.random.default_rng(0)
        rays = []
        for _ in range(n):
            state = VehicleState.from_euler(
                position=(rng.uniform(1.0, 3.0), rng.uniform(1.0, 3.0), -1.0),
                euler=(0.05 * rng.standard_normal(), 0.05 * rng.standard_normal(), rng.uniform(-3.0, 3.0)),
            )
            origin, dirs = laser.rays(state)
            rays.append((np.broadcast_to(origin, dirs.shape), dirs))
        embree, bullet = world.caster("embree"), world.caster("pybullet")
        r = laser.spec.max_range
        origins = np.concatenate([o for o, _ in rays])
        dirs = np.concatenate([d for _, d in rays])
        single = [embree.cast(o[0], d, r) for o, d in rays]
        batched = embree.cast(origins, dirs, r)
        assert np.concatenate(single).tobytes() == batched.tobytes(), "batched scans differ from single scans"

        def timed(f: Callable[[], object], loops: int) -> float:
            times = []
            for _ in range(repeats):
                t0 = time.process_time()
                for _ in range(loops):
                    f()
                times.append((time.process_time() - t0) / loops)
            return statistics.median(times)

        o0, d0 = rays[0]
        one = timed(lambda: embree.cast(o0[0], d0, r), 50)
        many = timed(lambda: embree.cast(origins, dirs, r), 5) / n
        ray_test = timed(lambda: bullet.cast(o0[0], d0, r), 3)
        return {
            "vector_scan_single_ms": 1e3 * one,
            f"vector_scan_batched{n}_per_scan_ms": 1e3 * many,
            "vector_scan_raytestbatch_ms": 1e3 * ray_test,
            "vector_scan_embree_speedup": ray_test / one,
        }
    finally:
        world.close()


#: Where a vector step's time goes: ``component -> ((path suffix, function), ...)`` whose
#: cumulative times are added (none of them calls another of the same component). Entries marked
#: by a leading ``-`` are subtracted (their time belongs to another component); a leading ``=``
#: takes the function's own time only. PyBullet's functions called directly (as the batched
#: sub-steps call them) are listed by cProfile as built-ins (path ``~``); called through a
#: client's ``functools.partial`` (the single path) they are not listed apart and are the own
#: time of the functions that make them. The IMU's entry assumes what QuadHover has: IMUs that
#: are all sampled together (``sample_imus`` then calls no ``Imu.sample``).
COMPONENTS: dict[str, tuple[tuple[str, str], ...]] = {
    "PyBullet: stepSimulation, state reads, force application (and the sub-step loop)": (
        ("=uav_envs/world/world.py", "step"),
        ("=uav_envs/world/body.py", "push_wrench"),
        ("=uav_envs/vector/physics.py", "advance_together"),
        ("=uav_envs/vector/physics.py", "read_raw"),
        ("~", "<built-in method pybullet.stepSimulation>"),
        ("~", "<built-in method pybullet.applyExternalForce>"),
        ("~", "<built-in method pybullet.applyExternalTorque>"),
        ("~", "<built-in method pybullet.getBasePositionAndOrientation>"),
        ("~", "<built-in method pybullet.getBaseVelocity>"),
    ),
    "airframe model and its frame conversions (quadrotors: compiled across the vehicles)": (
        ("uav_envs/vehicles/quadrotor/model.py", "substep"),
        ("uav_envs/vehicles/coaxial/model.py", "substep"),
        ("uav_envs/frames.py", "bullet_to_ned_kinematics"),
        ("uav_envs/frames.py", "frd_to_bullet_world"),
        ("uav_envs/vector/physics.py", "push"),
    ),
    "contact checks": (
        ("uav_envs/world/world.py", "touches_static"),
        ("uav_envs/world/world.py", "contacts"),
        # The batched sub-steps' own check (World.contacts calls it through the partial).
        ("~", "<built-in method pybullet.getContactPoints>"),
    ),
    "IMU (true values, noise, attitude; batched across vehicles)": (
        ("uav_envs/sensors/imu.py", "sample"),
        ("uav_envs/sensors/imu.py", "sample_imus"),
    ),
    "barometer": (
        ("uav_envs/sensors/barometer.py", "sample"),
        ("uav_envs/sensors/barometer.py", "_sample_group"),
    ),
    "laser: swept ray build": (
        ("uav_envs/sensors/laser.py", "_swept_beams"),
        ("uav_envs/sensors/laser.py", "_unit_rows"),
    ),
    "laser: Embree cast": (("uav_envs/world/raycast.py", "cast"),),
    "laser: range noise, dropouts, quantisation": (
        ("uav_envs/sensors/laser.py", "measure"),
        ("uav_envs/sensors/laser.py", "_measure_many"),
    ),
    "laser: pose track of the sweep": (
        ("uav_envs/world/world.py", "pose_track"),
        ("uav_envs/vector/schedule.py", "build"),
    ),
    "state conversion for the sensors and the step's end": (
        ("uav_envs/state.py", "read_state"),
        ("uav_envs/vector/physics.py", "_states_of"),
    ),
    "sensor scheduling (due, queues, delivery)": (
        ("uav_envs/envs/suite.py", "substep"),
        ("uav_envs/envs/suite.py", "deliver"),
        ("uav_envs/vector/schedule.py", "schedule_step"),
        ("uav_envs/vector/lockstep.py", "_take_deferred"),
        ("-uav_envs/state.py", "read_state"),
        ("-uav_envs/vector/physics.py", "state"),
        ("-uav_envs/vector/lockstep.py", "_recorded_state"),
        ("-uav_envs/sensors/imu.py", "sample_imus"),
        ("-uav_envs/sensors/imu.py", "sample"),
        ("-uav_envs/sensors/barometer.py", "sample"),
        ("-uav_envs/sensors/barometer.py", "_sample_group"),
        ("-uav_envs/sensors/laser.py", "_swept_beams"),
        ("-uav_envs/sensors/laser.py", "_unit_rows"),
        ("-uav_envs/world/raycast.py", "cast"),
        ("-uav_envs/sensors/laser.py", "measure"),
        ("-uav_envs/sensors/laser.py", "_measure_many"),
        ("-uav_envs/world/world.py", "pose_track"),
    ),
    "stick check and clipping": (
        ("uav_envs/vector/lockstep.py", "_check_sticks"),
        ("uav_envs/vector/lockstep.py", "_begin_steps"),
        ("-uav_envs/envs/base.py", "_draw_wind"),
    ),
    "task terms, crash and bounds checks": (
        ("uav_envs/tasks/hover.py", "rewards"),
        ("uav_envs/tasks/base.py", "done"),
        ("uav_envs/tasks/crash.py", "crash_reason"),
        ("uav_envs/maps/model.py", "in_bounds"),
        ("uav_envs/envs/base.py", "_tilted"),
        ("uav_envs/envs/base.py", "_draw_wind"),
    ),
    "observation and info (per vehicle and batched)": (
        ("uav_envs/envs/base.py", "_observation"),
        ("uav_envs/envs/base.py", "_info"),
        ("uav_envs/vector/env.py", "_last_obs"),
        ("uav_envs/vector/env.py", "_observation"),
        ("uav_envs/vector/info.py", "batch"),
        ("uav_envs/vector/info.py", "batch_columns"),
        ("uav_envs/vector/ends.py", "end_steps"),
        ("uav_envs/vector/ends.py", "columns"),
        ("-uav_envs/vector/ends.py", "_task_end"),
    ),
}


def component_shares(stats: pstats.Stats) -> tuple[float, dict[str, float]]:
    """The total time [s] of a profile and each :data:`COMPONENTS` entry's share of it.

    ``"rest"`` is what no component claims (the environments' and the vector's own loops,
    resets, wind, time keeping).
    """
    raw: dict[tuple[str, int, str], tuple[Any, ...]] = stats.stats  # type: ignore[attr-defined]
    cum: dict[tuple[str, str], float] = {}
    own: dict[tuple[str, str], float] = {}
    total = 0.0
    for (path, _line, name), (_cc, _nc, tt, ct, _callers) in raw.items():
        key = (path.replace("\\", "/"), name)
        cum[key] = cum.get(key, 0.0) + ct
        own[key] = own.get(key, 0.0) + tt
        if path.endswith("uav_envs/vector/env.py") and name == "step":
            total = max(total, ct)

    def time_of(suffix: str, name: str) -> float:
        times = own if suffix.startswith("=") else cum
        suffix = suffix.lstrip("-=")
        return sum(t for (path, fn), t in times.items() if fn == name and path.endswith(suffix))

    shares: dict[str, float] = {}
    for component, entries in COMPONENTS.items():
        t = 0.0
        for suffix, name in entries:
            t += -time_of(suffix, name) if suffix.startswith("-") else time_of(suffix, name)
        shares[component] = t / total if total > 0 else 0.0
    shares["rest (environment and vector loops, resets, wind, time keeping)"] = 1.0 - sum(shares.values())
    return total, shares


def profile(n: int = 16, steps: int = 40, top: int = 18, env_id: str = ENV_ID) -> str:
    """cProfile of ``steps`` vector steps of ``n`` vehicles of ``env_id``: the share of each
    component of the step (:data:`COMPONENTS`), then the entries with the most own time."""
    runner = _Runner(n, env_id=env_id)
    try:
        prof = cProfile.Profile()
        prof.enable()
        runner.run(steps * n)
        prof.disable()
    finally:
        runner.close()
    buf = io.StringIO()
    stats = pstats.Stats(prof, stream=buf)
    total, shares = component_shares(stats)
    buf.write(
        f"{steps} steps of {n} vehicles: {1e3 * total / (steps * n):.3f} ms per vehicle step (profiled)\n"
    )
    for component, share in shares.items():
        buf.write(f"  {100 * share:5.1f} %  {component}\n")
    stats.sort_stats("tottime").print_stats(top)
    return buf.getvalue()


#: The phases of :func:`phases`: ``(label, depth, module, attribute)``; the attribute is a
#: function of the module (``"Class.method"`` a method), or ``"_BATCHED[Kind]"`` an entry of
#: :mod:`uav_envs.vector.lockstep`'s table of batched samplers. Each is timed where it is
#: called from (its module's name for it), its callees included; the depth only indents.
PHASES: tuple[tuple[str, int, str, str], ...] = (
    ("physics and sensors", 0, "uav_envs.vector.lockstep", "_physics_and_sensors"),
    ("sub-steps (PyBullet, wrench, contacts, end state)", 1, "uav_envs.vector.lockstep", "advance_together"),
    ("scheduling (due samples, sweeps)", 1, "uav_envs.vector.lockstep", "schedule_step"),
    ("sweep pose tracks (all vehicles)", 1, "uav_envs.vector.schedule", "TrackRequests.build"),
    ("state conversion (in the sub-steps and the scheduling)", 1, "uav_envs.vector.physics", "_states_of"),
    ("deferred samples", 1, "uav_envs.vector.lockstep", "_take_deferred"),
    ("IMUs", 2, "uav_envs.vector.lockstep", "_BATCHED[Imu]"),
    ("lasers", 2, "uav_envs.vector.lockstep", "_BATCHED[Laser]"),
    ("swept ray build", 3, "uav_envs.sensors.laser", "Laser._swept_beams"),
    ("direction normalisation (all scans)", 3, "uav_envs.sensors.laser", "_unit_rows"),
    ("Embree cast", 3, "uav_envs.world.raycast", "EmbreeCaster.cast"),
    ("measurement (draws, noise, quantisation)", 3, "uav_envs.sensors.laser", "_measure_many"),
    ("barometers", 2, "uav_envs.vector.lockstep", "_BATCHED[Barometer]"),
    ("delivery", 1, "uav_envs.envs.suite", "SensorSuite.deliver"),
    ("steps' ends", 0, "uav_envs.vector.lockstep", "end_steps"),
    ("task terms, crash and bounds", 1, "uav_envs.vector.ends", "_task_end"),
    ("vector info and observation", 0, "uav_envs.vector.env", "UavVectorEnv._all_stepped"),
)


def phases(n: int = 16, vehicle_steps: int = 3200, env_id: str = ENV_ID) -> dict[str, float]:
    """Where a vector step of ``n`` vehicles spends its CPU time, without a profiler.

    cProfile charges every Python call, so that the many small calls of the scheduling and the
    tasks weigh several times more in its shares than in the time they take. Here each phase of
    :data:`PHASES` is wrapped in a CPU-time accumulator for the run (one wrapper call per phase
    call: a few per vehicle step) and the rest of the step is what none of the top phases takes.

    Returns:
        ``{label: us of CPU per vehicle step}``, ``"step"`` the whole, ``"rest"`` the remainder.
    """
    import importlib

    from uav_envs.sensors.barometer import Barometer
    from uav_envs.sensors.imu import Imu
    from uav_envs.sensors.laser import Laser

    kinds = {"Imu": Imu, "Laser": Laser, "Barometer": Barometer}
    spent = dict.fromkeys([label for label, *_ in PHASES], 0.0)
    undo: list[Callable[[], None]] = []

    def timed(label: str, f: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t0 = time.process_time()
            try:
                return f(*args, **kwargs)
            finally:
                spent[label] += time.process_time() - t0

        return wrapper

    for label, _, module_name, attr in PHASES:
        module = importlib.import_module(module_name)
        if attr.startswith("_BATCHED["):
            table, kind = module._BATCHED, kinds[attr[len("_BATCHED[") : -1]]
            old = table[kind]
            table[kind] = timed(label, old)
            undo.append(lambda table=table, kind=kind, old=old: table.__setitem__(kind, old))
            continue
        holder: Any = module
        name = attr
        if "." in attr:
            cls, name = attr.split(".")
            holder = getattr(module, cls)
        old = holder.__dict__[name] if isinstance(holder, type) else getattr(holder, name)
        setattr(holder, name, timed(label, old))
        undo.append(lambda holder=holder, name=name, old=old: setattr(holder, name, old))
    runner = _Runner(n, env_id=env_id)
    try:
        runner.run(16 * n)
        for label in spent:
            spent[label] = 0.0
        steps, _, cpu = runner.run(vehicle_steps)
    finally:
        runner.close()
        for restore in reversed(undo):
            restore()
    out = {"step": 1e6 * cpu / steps}
    out.update({label: 1e6 * t / steps for label, t in spent.items()})
    top = sum(out[label] for label, depth, *_ in PHASES if depth == 0)
    out["rest (vector and environment loops, stick check, goal, autoreset)"] = out["step"] - top
    return out


def engine_costs(repeats: int = 5, n: int = 16, loops: int = 200) -> dict[str, float]:
    """What PyBullet itself costs a vehicle's physics sub-step, the floor under any batching.

    The vehicles are timed as the benchmark flies them: in the air, clear of the floor and the
    walls (QuadHover-v0's vehicle touches nothing under the benchmark's sticks), held at the
    start with gravity off and at rest, so that no timed sub-step has a contact. A vehicle on
    the floor costs several times more (the contact's solver iterations):
    ``vector_engine_step_contact_us`` gives that case apart, for vehicles that land.

    Returns:
        ``vector_engine_step_1_us``: ``stepSimulation`` of QuadHover's world with its one
        vehicle in flight; ``vector_engine_step_shared{n}_per_vehicle_us``: the same world with
        ``n`` vehicles (the others spawned at the same point, not colliding with each other),
        per vehicle: what one world shared by the vehicles of a plan would cost;
        ``vector_engine_reads_us``: the reads and writes a sub-step makes per vehicle in flight
        (pose, velocity, force, torque, contact points); ``vector_engine_step_contact_us``:
        ``stepSimulation`` with the one vehicle resting on the floor [us of CPU];
        ``vector_engine_flight_contacts`` and ``vector_engine_resting_contacts``: the contact
        points after the flight's and the rest's timing (0 and at least 1 when the timed cases
        are what they say).
    """
    env = gymnasium.make(ENV_ID).unwrapped
    try:
        env.reset(seed=0)
        world, client, body = env.world, env.world.client, env.body
        assert env._state is not None
        start, attitude = client.getBasePositionAndOrientation(body)
        gravity = client.getPhysicsEngineParameters()["gravityAccelerationZ"]

        def timed(f: Callable[[], object], before: Callable[[], object] = lambda: None) -> float:
            times = []
            for _ in range(repeats):
                before()
                t0 = time.process_time()
                for _ in range(loops):
                    f()
                times.append((time.process_time() - t0) / loops)
            return statistics.median(times)

        def reads() -> None:
            pos, _ = client.getBasePositionAndOrientation(body)
            client.getBaseVelocity(body)
            client.applyExternalForce(body, -1, (0.0, 0.0, 0.0), pos, client.WORLD_FRAME)
            client.applyExternalTorque(body, -1, (0.0, 0.0, 0.0), client.WORLD_FRAME)
            client.getContactPoints(bodyA=body)

        def hold(bodies: tuple[int, ...]) -> Callable[[], None]:
            def put() -> None:
                for b in bodies:
                    client.resetBasePositionAndOrientation(b, start, attitude)
                    client.resetBaseVelocity(b, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

            return put

        client.setGravity(0.0, 0.0, 0.0)
        one = timed(client.stepSimulation, hold((body,)))
        io_cost = timed(reads, hold((body,)))
        client.stepSimulation()
        touching = len(client.getContactPoints(bodyA=body))
        client.setGravity(0.0, 0.0, gravity)
        for _ in range(500):  # down onto the floor, where it comes to rest
            client.stepSimulation()
        resting = len(client.getContactPoints(bodyA=body))
        contact = timed(client.stepSimulation)
        from uav_envs.world.scene import VEHICLE_GROUP

        # The others at the same start, in the vehicle group with a mask without it: they touch
        # the map but not each other.
        others = [world.add_vehicle(env.airframe, env._state.position) for _ in range(n - 1)]
        bodies = (body, *others)
        for b in bodies:
            client.setCollisionFilterGroupMask(b, -1, VEHICLE_GROUP, ~VEHICLE_GROUP & 0xFFFF)
        client.setGravity(0.0, 0.0, 0.0)
        shared = timed(client.stepSimulation, hold(bodies)) / n
        return {
            "vector_engine_step_1_us": 1e6 * one,
            f"vector_engine_step_shared{n}_per_vehicle_us": 1e6 * shared,
            "vector_engine_reads_us": 1e6 * io_cost,
            "vector_engine_step_contact_us": 1e6 * contact,
            "vector_engine_flight_contacts": float(touching),
            "vector_engine_resting_contacts": float(resting),
        }
    finally:
        env.close()


def shared_world_bits(extra: int = 6, steps: int = 150) -> dict[str, float]:
    """Whether one PyBullet world shared by several vehicles (in the vehicle collision group,
    filtered so that they never touch) gives a vehicle the trajectory it has alone, to the bit.

    QuadHover-v0's vehicle is flown by the same sticks alone and with ``extra`` other vehicles
    in its world that sit on the floor (in contact with the static map) while it sinks to the
    floor and is pushed along it, then compared by position, velocity and attitude every step.

    Returns:
        ``vector_shared_world_bit_equal`` (1 or 0) and ``vector_shared_world_contact_steps``
        (steps in which the flown vehicle touched the floor: the case where a solver shared by
        several bodies could change the numbers).
    """
    from uav_envs.world.scene import VEHICLE_GROUP

    def flight(others: int) -> tuple[bytes, int]:
        env = gymnasium.make(ENV_ID).unwrapped
        try:
            env.reset(seed=0)
            world = env.world
            assert env._state is not None
            bodies = [env.body]
            for k in range(others):
                airframe = type(env.airframe)()
                airframe.reset()
                airframe.sticks = np.array([0.0, 0.0, -1.0, 0.0])
                start = env._state.position + np.array([0.4 * (k + 1), 0.0, 0.0])
                start[2] = -0.3
                bodies.append(world.add_vehicle(airframe, start))
            for body in bodies:
                world.client.setCollisionFilterGroupMask(body, -1, VEHICLE_GROUP, ~VEHICLE_GROUP & 0xFFFF)
            rows, touched = [], 0
            for k in range(steps):
                sticks = (0.0, 0.0, -1.0, 0.0) if k < steps // 3 else (0.5, 0.3, -1.0, 0.2)
                _, wind = env._begin_step(np.array(sticks, dtype=np.float32))
                result = world.advance(env.body, env.substeps, wind, env.control_hz)
                touched += bool(result.contacts)
                s = result.state
                rows.append(np.concatenate([s.position, s.velocity, s.euler]))
            return np.concatenate(rows).tobytes(), touched
        finally:
            env.close()

    alone, touched = flight(0)
    shared, _ = flight(extra)
    return {
        "vector_shared_world_bit_equal": float(alone == shared),
        "vector_shared_world_contact_steps": touched,
    }


def vehicle_floor(engine: dict[str, float], scan_ms: float) -> dict[str, float]:
    """The cost of a vehicle step that no batching in Python removes, from measured parts.

    Per vehicle and control step of QuadHover-v0: ``substeps`` times (``stepSimulation`` of its
    world plus the reads and writes PyBullet needs per body and sub-step: pose, velocity, force,
    torque, contact points), and the Embree cast of the laser's scans (scans per step = laser
    rate / control rate). Each vehicle keeps its own world; ``_shared`` puts the engine step at
    its per-vehicle cost in one world of 16 (``engine_costs``).

    Args:
        engine: :func:`engine_costs`'s figures [us].
        scan_ms: One scan's Embree cast [ms] (:func:`scan_costs`).

    Returns:
        ``vector_floor_us`` and ``vector_floor_shared_world_us`` [us per vehicle step], with
        their parts ``vector_floor_engine_us`` and ``vector_floor_cast_us``.
    """
    env = gymnasium.make(ENV_ID).unwrapped
    try:
        substeps = env.substeps
        scans = env.suite.sensors["laser"].rate_hz / env.control_hz
    finally:
        env.close()
    shared = next(v for k, v in engine.items() if k.startswith("vector_engine_step_shared"))
    reads = engine["vector_engine_reads_us"]
    cast = 1e3 * scan_ms * scans
    return {
        "vector_floor_engine_us": substeps * (engine["vector_engine_step_1_us"] + reads),
        "vector_floor_cast_us": cast,
        "vector_floor_us": substeps * (engine["vector_engine_step_1_us"] + reads) + cast,
        "vector_floor_shared_world_us": substeps * (shared + reads) + cast,
    }


def ceiling(repeats: int = 3) -> dict[str, float]:
    """The largest speed-up over one environment that amortising Python can give.

    One environment's CPU time per step (``gymnasium.make``, the benchmark's sticks, resets
    included) against :func:`vehicle_floor`, all measured in this call: ``vector_ceiling_speedup``
    (separate worlds) and ``vector_ceiling_shared_world_speedup`` (one world per plan).
    """
    single = _Runner(0)
    try:
        rates = []
        for _ in range(repeats):
            steps, _, cpu = single.run(VEHICLE_STEPS)
            rates.append(steps / max(cpu, 1e-9))
    finally:
        single.close()
    out = {"vector_single_cpu_steps_per_s": statistics.median(rates)}
    out.update(_ceiling_of(out["vector_single_cpu_steps_per_s"], engine_costs(repeats), scan_costs(repeats)))
    out.update(shared_world_bits())
    return out


def _ceiling_of(
    single_cpu_rate: float, engine: dict[str, float], scans: dict[str, float]
) -> dict[str, float]:
    out = dict(engine)
    out["vector_scan_single_ms"] = scans["vector_scan_single_ms"]
    floor = vehicle_floor(engine, scans["vector_scan_single_ms"])
    out.update(floor)
    step_us = 1e6 / single_cpu_rate
    out["vector_single_cpu_step_us"] = step_us
    out["vector_ceiling_speedup"] = step_us / floor["vector_floor_us"]
    out["vector_ceiling_shared_world_speedup"] = step_us / floor["vector_floor_shared_world_us"]
    return out


def summary(figures: dict[str, float]) -> list[str]:
    """One line per target of :data:`TARGETS` found in ``figures`` (its ratio, the target and
    whether it is met), and one for the floor's ceiling where ``figures`` has it (with the floor
    and the single step's cost, as :func:`ceiling` gives them): the most that
    16 vehicles could gain on one environment with every Python cost of a step at zero."""
    lines = []
    for key, what, target in TARGETS:
        if key in figures:
            value = figures[key]
            verdict = "met" if value >= target else "not met"
            lines.append(f"{what}: {value:.2f} (target at least {target:g}: {verdict})")
    if "vector_ceiling_speedup" in figures:
        lines.append(
            f"ceiling of the engine-and-cast floor: {figures['vector_ceiling_speedup']:.2f} times one "
            f"environment ({figures['vector_floor_us']:.0f} us a vehicle step against "
            f"{figures['vector_single_cpu_step_us']:.0f} us)"
        )
    return lines


def benchmarks(repeats: int = 3, env_id: str = ENV_ID) -> dict[str, float]:
    """Every figure of the module docstring (steps per second, ratios, milliseconds).

    Args:
        repeats: Timed runs each median is taken over.
        env_id: The id of the throughput figures (the scans, the engine's costs and the
            ceiling are QuadHover-v0's).
    """
    out = throughput(repeats, env_id=env_id)
    wall, cpu = two_process_rate(16, env_id=env_id)
    out["vector_2x16_steps_per_s"] = wall
    out["vector_2x16_speedup"] = wall / out["vector_single_steps_per_s"]
    out["vector_2x16_cpu_steps_per_s"] = cpu
    out["vector_2x16_cpu_speedup"] = cpu / out["vector_single_cpu_steps_per_s"]
    scans = scan_costs(max(3, repeats))
    engine = engine_costs(max(3, repeats))
    out.update(scans)
    out.update(_ceiling_of(out["vector_single_cpu_steps_per_s"], engine, scans))
    out.update(shared_world_bits())
    return out


#: The stepping loop of :func:`against`'s child processes, run with ``python -c`` so that it
#: needs only the package's public API of the tree it is run on (any commit with the vector
#: environments): ``n`` vehicles (0: one ``gymnasium.make`` environment) stepped with random
#: sticks of :data:`AMPLITUDE`, one block of about :data:`BLOCK_STEPS` vehicle steps per ``go``
#: line on stdin, its CPU time per vehicle step [us] printed.
_TURN_CHILD = """
import sys, time
import gymnasium, numpy as np
import uav_envs
n, amplitude, block_steps = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
env_id = sys.argv[4]
if n == 0:
    env = gymnasium.make(env_id)
else:
    env = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
env.reset(seed=0)
rng = np.random.default_rng(0)
per = max(n, 1)
steps = max(4, block_steps // per)
def block():
    shape = (4,) if n == 0 else (n, 4)
    actions = (amplitude * rng.uniform(-1.0, 1.0, size=(steps, *shape))).astype(np.float32)
    c = time.process_time()
    for a in actions:
        out = env.step(a)
        if n == 0 and (out[2] or out[3]):
            env.reset()
    return (time.process_time() - c) / (steps * per) * 1e6
block()
block()
print("ready", flush=True)
for line in sys.stdin:
    if line.strip() != "go":
        break
    print(f"{block():.3f}", flush=True)
env.close()
"""

#: Vehicle steps of one block of :func:`against`.
BLOCK_STEPS = 160


def against(
    other: str,
    sizes: tuple[int, ...] = (0, *SIZES),
    blocks: int = 30,
    pin: bool = True,
    pairs: int = 3,
    env_id: str = ENV_ID,
) -> dict[str, float]:
    """This tree against another tree of the package, two processes taking turns block by block.

    For each size (0: one ``gymnasium.make`` environment; else ``n`` vehicles of the vector
    environment) a process on this tree and one on ``other`` (its ``PYTHONPATH``) step the same
    configuration in alternating blocks of about :data:`BLOCK_STEPS` vehicle steps (the order
    swapped every block), so that the machine's load falls on both alike; each figure is the
    median over ``blocks`` blocks of the CPU time per vehicle step, and the ratio the median
    over ``pairs`` such pairs of processes.

    Args:
        other: Root of the other tree (a ``git worktree`` of an earlier commit, say).
        sizes: The configurations.
        blocks: Blocks per process and configuration.
        pin: Run both processes on one core (the lowest this process may use; Linux), so that
            both see the same neighbours' load.
        pairs: Pairs of processes per configuration, one after the other.
        env_id: The environment id stepped.

    Returns:
        ``vector_against_{single,n1,...}_{this,other}_cpu_us`` (medians over the pairs) and
        ``..._ratio`` (this over other: the median over the pairs, with ``..._ratio_min`` and
        ``..._ratio_max`` for more than one pair).
    """
    import os
    import subprocess
    import sys
    from pathlib import Path

    here = str(Path(__file__).resolve().parents[1])
    cpu = min(os.sched_getaffinity(0)) if pin and hasattr(os, "sched_setaffinity") else None
    roots = (("this", here), ("other", str(Path(other).resolve())))

    def one_pair(n: int) -> dict[str, float]:
        """The median CPU time per vehicle step of each tree over ``blocks`` blocks of one pair."""
        procs = {}
        for name, root in roots:
            env = {**os.environ, "PYTHONPATH": root}
            procs[name] = subprocess.Popen(
                [sys.executable, "-c", _TURN_CHILD, str(n), str(AMPLITUDE), str(BLOCK_STEPS), env_id],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
                env=env,
                cwd=root,
            )
            if cpu is not None:
                # Both on one core: a process woken on a core of its own would see that core's
                # neighbours, and the two trees' figures the load of different cores.
                os.sched_setaffinity(procs[name].pid, {cpu})
        try:
            for proc in procs.values():
                assert proc.stdout is not None
                if proc.stdout.readline().strip() != "ready":
                    raise RuntimeError(f"against: the child process for {n} vehicles did not start")
            times: dict[str, list[float]] = {name: [] for name in procs}
            order = ["this", "other"]
            for b in range(blocks):
                for name in order if b % 2 == 0 else order[::-1]:
                    proc = procs[name]
                    assert proc.stdin is not None and proc.stdout is not None
                    proc.stdin.write("go\n")
                    proc.stdin.flush()
                    times[name].append(float(proc.stdout.readline()))
        finally:
            for proc in procs.values():
                if proc.stdin is not None:
                    proc.stdin.close()
                proc.wait()
        return {name: statistics.median(t) for name, t in times.items()}

    out: dict[str, float] = {}
    for n in sizes:
        # Each pair of processes has a layout of its own (addresses, hash seeds), which moves
        # a process's time by a few per cent for the whole run: several pairs, the median ratio.
        results = [one_pair(n) for _ in range(pairs)]
        ratios = sorted(r["this"] / r["other"] for r in results)
        label = "single" if n == 0 else f"n{n}"
        out[f"vector_against_{label}_this_cpu_us"] = statistics.median(r["this"] for r in results)
        out[f"vector_against_{label}_other_cpu_us"] = statistics.median(r["other"] for r in results)
        out[f"vector_against_{label}_ratio"] = statistics.median(ratios)
        if pairs > 1:
            out[f"vector_against_{label}_ratio_min"] = ratios[0]
            out[f"vector_against_{label}_ratio_max"] = ratios[-1]
    return out


def _main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.vector_bench", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per median (default 3)")
    parser.add_argument(
        "--env",
        default=ENV_ID,
        help=f"environment id of the throughput, --against, --profile and --phases runs (default {ENV_ID})",
    )
    parser.add_argument("--profile", action="store_true", help="also print a profile of 16 vehicles' steps")
    parser.add_argument(
        "--phases",
        action="store_true",
        help="only the CPU time per vehicle step of each phase of 16 vehicles' steps (no profiler)",
    )
    parser.add_argument(
        "--ceiling", action="store_true", help="only the per-vehicle floor and the speed-up ceiling (quick)"
    )
    parser.add_argument(
        "--against",
        metavar="TREE",
        help="only this tree's CPU time per vehicle step against another tree's (its root), "
        "two processes taking turns block by block (single env and 1, 4, 16, 64 vehicles)",
    )
    parser.add_argument(
        "--blocks", type=int, default=30, help="blocks per process for --against (default 30)"
    )
    parser.add_argument(
        "--pairs", type=int, default=3, help="--against: process pairs per configuration (default 3)"
    )
    parser.add_argument(
        "--no-pin",
        action="store_true",
        help="--against: leave the two processes to the scheduler instead of one core",
    )
    parser.add_argument(
        "--sizes",
        default=",".join(str(n) for n in (0, *SIZES)),
        help="vehicle counts for --against, comma-separated, 0 for the single environment "
        "(default 0,1,4,16,64)",
    )
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, got {args.repeats}")
    if args.blocks < 1:
        parser.error(f"--blocks must be at least 1, got {args.blocks}")
    if args.pairs < 1:
        parser.error(f"--pairs must be at least 1, got {args.pairs}")
    try:
        sizes = tuple(int(n) for n in args.sizes.split(","))
    except ValueError:
        parser.error(f"--sizes must be comma-separated integers, got {args.sizes!r}")
    if not sizes or min(sizes) < 0:
        parser.error(f"--sizes must be vehicle counts >= 0, got {args.sizes!r}")
    if args.phases:
        depth = {label: d for label, d, *_ in PHASES}
        for label, value in phases(env_id=args.env).items():
            print(f"{value:8.1f} us  {'  ' * depth.get(label, 0)}{label}")
        return
    if args.against:
        figures = against(
            args.against,
            sizes=sizes,
            blocks=args.blocks,
            pin=not args.no_pin,
            pairs=args.pairs,
            env_id=args.env,
        )
    else:
        figures = ceiling(args.repeats) if args.ceiling else benchmarks(args.repeats, env_id=args.env)
    for key, value in figures.items():
        print(f"{key:<40} {value:12.3f}")
    if not args.against:
        print("\n".join(summary(figures)))
    if args.profile:
        print(profile(env_id=args.env))


if __name__ == "__main__":
    _main()
