"""Print every figure of the airframe report (``docs/coaxial_model.md``, ``docs/quadrotor_model.md``).

Run from the repository root: ``python docs/airframe_report.py``. It takes about a minute.

The figures are measured with the same simulation helpers that ``tests/vehicles`` asserts with
(imported from those test modules), so the numbers printed here are the ones the tests bound:

1. coaxial hover trim against Table 4.2's trimming speeds;
2. coaxial steady yaw rates against the headlock gyro (4.33) and Table 4.1;
3. coaxial linearised ``(p, q, a_up, b_up)`` matrices against (4.21), and the same block in the
   coordinates of (4.35), entry by entry;
4. the off-axis pitch response to an aileron step (the roll-pitch phase of Figs. 4.22-4.23, 4.7);
5. quadrotor frequency response against (5.1) from 0.3 to 10 rad/s (largest dB and deg errors),
   bandwidth and steady gain;
6. quadrotor steady gains and time constants against (5.2)-(5.4);
7. convergence of a 10 s open-loop response when the physics rate is doubled, both airframes;
8. the cost of one ``apply`` (one physics sub-step of model evaluation) for each airframe.
"""

from __future__ import annotations

import math
import sys
import time
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient
from scipy.linalg import expm
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "vehicles"))

import test_coaxial as tc  # noqa: E402
import test_quadrotor as tq  # noqa: E402

from uav_envs.frames import GRAVITY  # noqa: E402
from uav_envs.vehicles.base import Airframe  # noqa: E402
from uav_envs.vehicles.coaxial import DEFAULT_PHYSICS_HZ as COAX_HZ  # noqa: E402
from uav_envs.vehicles.coaxial import CoaxialHelicopter  # noqa: E402
from uav_envs.vehicles.quadrotor import DEFAULT_PHYSICS_HZ as QUAD_HZ  # noqa: E402
from uav_envs.vehicles.quadrotor import Quadrotor  # noqa: E402
from uav_envs.vehicles.wind import GustModel  # noqa: E402

#: Trimming speeds of Table 4.2 [rad/s].
OMEGA_STAR = (203.3769, 217.8807)
#: Entries differing from the thesis by more than this are flagged [1].
FLAG = 0.25


def heading(text: str) -> None:
    print(f"\n## {text}\n")


def pct(ours: float, ref: float) -> str:
    if ref == 0.0:
        return "exact" if ours == 0.0 else f"ref 0, ours {ours:.3g}"
    return f"{100.0 * (ours / ref - 1.0):+.1f} %"


def matrix_table(names_row: list[str], names_col: list[str], ours: Any, ref: Any, ref_name: str) -> None:
    """One line per entry: ours, thesis, relative difference, flag when above :data:`FLAG`."""
    print(f"| entry | ours | {ref_name} | difference |")
    print("|---|---|---|---|")
    for i, ri in enumerate(names_row):
        for j, cj in enumerate(names_col):
            o, r = float(ours[i, j]), float(ref[i, j])
            if r == 0.0 and abs(o) < 1e-6:
                continue
            flag = " **> 25 %**" if r != 0.0 and abs(o / r - 1.0) > FLAG else ""
            print(f"| [{ri}, {cj}] | {o:.4g} | {r:.4g} | {pct(o, r)}{flag} |")
    print("(all other entries are zero in both)")


# ------------------------------------------------------------------------------- coaxial
def coaxial_trim() -> None:
    heading("Coaxial hover trim (Table 4.2)")
    h = CoaxialHelicopter()
    sticks, internal = h.trim()
    x0, u0 = h.trim_state()
    print(f"trim sticks (ail, ele, thr, rud): {np.round(sticks, 4).tolist()}")
    for name, ours, ref in zip(("Omega_up", "Omega_dw"), internal[:2], OMEGA_STAR, strict=True):
        print(f"{name}: {ours:.2f} rad/s, Table 4.2 {ref:.1f} rad/s, {pct(ours, ref)} (bound 5 %)")
    print(f"gyro state r_fb: {internal[4]:.4f} rad")
    print(f"max |dx/dt| at trim (net force and torque): {np.abs(h.derivative(x0, u0)).max():.2e}")


def coaxial_yaw() -> None:
    heading("Coaxial steady yaw rate against (4.33) and Table 4.1")
    h = CoaxialHelicopter()
    p = h.params
    table = -tc.TABLE_4_1_YAW_RATE  # logged with the opposite sign (see docs/coaxial_model.md)
    slope0 = float(table @ tc.TABLE_4_1_RUDDER / (tc.TABLE_4_1_RUDDER @ tc.TABLE_4_1_RUDDER))
    slope, icpt = np.polyfit(tc.TABLE_4_1_RUDDER, table, 1)
    scatter = float(np.sqrt(np.mean((table - slope0 * tc.TABLE_4_1_RUDDER) ** 2)))
    ours = np.array([tc.steady_yaw_rate(h, d) for d in tc.TABLE_4_1_RUDDER])
    retuned = CoaxialHelicopter(tc.dataclasses.replace(p, k_a=tc.K_A_OF_4_35))
    ours_643 = np.array([tc.steady_yaw_rate(retuned, d) for d in tc.TABLE_4_1_RUDDER])
    print(
        "| rudder | Table 4.1 abs r | K_a rud (4.33) | model, K_a 5.3819 | model / table | model, K_a 6.43 |"
    )
    print("|---|---|---|---|---|---|")
    for d, r_t, r_m, r_6 in zip(tc.TABLE_4_1_RUDDER, table, ours, ours_643, strict=True):
        print(f"| {d:.2f} | {r_t:.2f} | {p.k_a * d:.4f} | {r_m:.4f} | {r_m / r_t:.3f} | {r_6:.4f} |")
    worst = np.abs(ours / (p.k_a * tc.TABLE_4_1_RUDDER) - 1.0).max()
    print(f"largest |model - K_a rud| / (K_a rud): {worst:.2e}")
    print(f"Table 4.1 gain: through the origin {slope0:.3f} rad/s, with intercept {slope:.3f} rad/s")
    print(f"(intercept {icpt:+.3f} rad/s)")
    print(f"Table 4.1 scatter about the origin fit (RMS): {scatter:.3f} rad/s")
    print(f"RMS model - table, K_a = 5.3819: {np.sqrt(np.mean((ours - table) ** 2)):.3f} rad/s")
    print(f"RMS model - table, K_a = 6.43:   {np.sqrt(np.mean((ours_643 - table) ** 2)):.3f} rad/s")


def coaxial_linearisation() -> None:
    heading("Coaxial rate/flapping linearisation about hover: (p, q, a_up, b_up) against (4.21)")
    h = CoaxialHelicopter()
    f, g = tc.rate_flap_model_420(h)
    np.set_printoptions(precision=4, suppress=True, linewidth=120)
    print("ours A =\n", f, "\nours B (ail, ele) =\n", g)
    print("(4.21) A =\n", tc.F_421, "\n(4.21) B =\n", tc.G_421)
    states = ["p", "q", "a_up", "b_up"]
    matrix_table(states, states, f, tc.F_421, "(4.21)")
    matrix_table(states, ["ail", "ele"], g, tc.G_421, "(4.21)")
    p = h.params
    x_up, x_dw = tc.hover_x_terms(h)
    print(f"X_up = T_up l_up + K_beta = {x_up:.4f} N m, X_dw = {x_dw:.4f} N m")
    print(
        f"rate damping, both rotors -(X_up + X_dw) B_p / J_xx = {-(x_up + x_dw) * p.b_p / p.j_xx:.3f};"
        f" lower rotor only -X_dw B_p / J_xx = {-x_dw * p.b_p / p.j_xx:.3f} ((4.21): {tc.F_421[0, 0]})"
    )
    print(
        f"rate damping, both rotors -(X_up + X_dw) A_q / J_yy = {-(x_up + x_dw) * p.a_q / p.j_yy:.3f};"
        f" lower rotor only -X_dw A_q / J_yy = {-x_dw * p.a_q / p.j_yy:.3f} ((4.21): {tc.F_421[1, 1]})"
    )
    heading("The same block in the coordinates of (4.35): (p, q, phi_sb - phi, theta_sb - theta)")
    a_z, b_z = tc.rate_flap_subsystem(h)
    print("ours A =\n", a_z, "\nours B =\n", b_z)
    s35 = ["p", "q", "b_up(4.35)", "a_up(4.35)"]
    matrix_table(s35, s35, a_z, tc.F_435, "(4.35)")
    matrix_table(s35, ["ail", "ele"], b_z, tc.G_435, "(4.35)")


def coaxial_aileron_step() -> None:
    heading("Coaxial aileron step +0.1 from hover: off-axis pitch response (Figs. 4.22-4.23, section 4.7)")
    h = CoaxialHelicopter()
    t = np.linspace(0.0, 1.0, 2001)
    sol = tc.simulate_model(h, np.array([0.1, 0.0, 0.0, 0.0]), 3.0, np.concatenate([t, [3.0]]))
    m = np.zeros((6, 6))
    m[:4, :4], m[:4, 4:] = tc.F_421, tc.G_421
    lin = np.array([expm(m * tk) @ [0.0, 0.0, 0.0, 0.0, 0.1, 0.0] for tk in t])
    a_z, _ = tc.rate_flap_subsystem(h)
    omega_d = float(np.abs(np.linalg.eigvals(a_z).imag).max())
    omega_d_421 = float(np.abs(np.linalg.eigvals(tc.F_421).imag).max())
    rows = (
        ("model", sol.y[tc.P, :-1], sol.y[tc.Q, :-1], omega_d),
        ("(4.21)", lin[:, 0], lin[:, 1], omega_d_421),
    )
    print("| | p peak [rad/s] at [s] | q peak [rad/s] at [s] | lag q after p [s] | lag x omega_d [deg] |")
    print("|---|---|---|---|---|")
    for label, p_rate, q_rate, w in rows:
        i, j = int(np.argmin(p_rate)), int(np.argmin(q_rate))
        lag = t[j] - t[i]
        print(
            f"| {label} | {p_rate[i]:.4f} at {t[i]:.4f} | {q_rate[j]:.4f} at {t[j]:.4f} | {lag:.4f} |"
            f" {math.degrees(lag * w):.1f} (omega_d = {w:.2f} rad/s) |"
        )
    ss = -np.linalg.solve(tc.F_421, tc.G_421 @ [0.1, 0.0])
    print(
        f"steady (p, q): model ({sol.y[tc.P, -1]:.4f}, {sol.y[tc.Q, -1]:.4f}),",
        f"(4.21) ({ss[0]:.4f}, {ss[1]:.4f})",
    )
    print(
        f"q / p at 5 ms: model {sol.y[tc.Q, 10] / sol.y[tc.P, 10]:.4f},",
        f"(4.21) {lin[10, 1] / lin[10, 0]:.4f}",
    )


# ----------------------------------------------------------------------------- quadrotor
def on_channel(channel: int, value: Callable[[float], float]) -> Callable[[float], Any]:
    """Sticks with ``value(t)`` on one channel and zero elsewhere."""
    return lambda t: tq.sticks_on(channel, value(t))


def constant(value: float) -> Callable[[float], float]:
    return lambda _t: value


def quad_frequency_response() -> None:
    heading("Quadrotor (5.1): frequency response errors, 0.3-10.2 rad/s (ten multisine harmonics)")
    print("| simulation | channel | max magnitude error [dB] | max phase error [deg] |")
    print("|---|---|---|---|")
    for channel, name in ((0, "ail -> roll"), (1, "ele -> pitch")):
        for hz in (QUAD_HZ, 2 * QUAD_HZ):
            t, states = tq.bullet_run(
                Quadrotor(), on_channel(channel, tq.multisine), tq.SETTLE + tq.PERIOD, hz
            )
            u = np.array([tq.multisine(x) for x in t])
            db, deg = tq.response_errors(t, u, np.array([s.euler[channel] for s in states]))
            print(f"| PyBullet {hz} Hz | {name} | {db:.3f} | {deg:.2f} |")
        t, xs = tq.rk4_run(Quadrotor(), on_channel(channel, tq.multisine), tq.SETTLE + tq.PERIOD, 1 / 200)
        u = np.array([tq.multisine(x) for x in t])
        db, deg = tq.response_errors(t, u, xs[:, 6 + channel])
        print(f"| RK4 on derivative, 200 Hz | {name} | {db:.2e} | {deg:.2e} |")
    a, b = Quadrotor().linearize()

    def h_roll(w: float) -> complex:
        return complex(np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b[:, 0])[6])

    dc = abs(h_roll(1e-9))
    bw = brentq(lambda w: abs(h_roll(w)) - dc / math.sqrt(2.0), 0.1, 50.0)
    print(
        f"linearised roll channel: steady-state gain {dc:.4f} rad (thesis 0.6151),",
        f"-3 dB bandwidth {bw:.3f} rad/s",
    )
    print("(thesis: 3.89 rad/s; the -3 dB point of (5.1) itself is 3.899 rad/s)")


def quad_gains() -> None:
    heading("Quadrotor (5.2)-(5.4): steady gains and time constants in PyBullet")
    rows = []
    for channel, label, sign in ((0, "(5.2) v / phi", 1.0), (1, "(5.2) u / theta", -1.0)):
        t, states = tq.bullet_run(Quadrotor(), on_channel(channel, constant(0.05)), 80.0)
        angle = np.array([s.euler[channel] for s in states])
        vel = np.array([s.body_velocity[1 - channel] for s in states])
        window = (t > 5.0) & (t < 40.0)
        slope = np.polyfit(t[window], np.log(np.abs(vel[-1] - vel[window])), 1)[0]
        rows.append((f"{label} gain [m/s/rad]", vel[-1] / angle[-1], sign * tq.VEL_GAIN / tq.VEL_POLE))
        rows.append((f"{label} time constant [s]", -1.0 / slope, 1.0 / tq.VEL_POLE))
    t, states = tq.bullet_run(Quadrotor(), lambda t: tq.sticks_on(3, 0.05), 3.0)
    r = np.array([s.body_rates[2] for s in states])
    psi = np.array([s.euler[2] for s in states])
    rows.append(("(5.3) r / rud [rad/s]", r[-1] / 0.05, tq.YAW_GAIN))
    slope = np.polyfit(t[t > 1.5], psi[t > 1.5], 1)[0]
    rows.append(("(5.3) slope of psi / rud [rad/s]", slope / 0.05, tq.YAW_GAIN))
    t, states = tq.bullet_run(Quadrotor(), lambda t: tq.sticks_on(2, 0.1), 5.0)
    w = np.array([s.body_velocity[2] for s in states])
    rows.append(("(5.4) w / thr [m/s]", w[-1] / 0.1, tq.HEAVE_GAIN / tq.HEAVE_POLE))
    rows.append(("(5.4) time to 63.2 % [s]", float(np.interp(0.632, w / w[-1], t)), 1.0 / tq.HEAVE_POLE))
    print(f"PyBullet at {QUAD_HZ} Hz, sticks updated every sub-step; bound 5 %")
    print("| quantity | measured | thesis | error |")
    print("|---|---|---|---|")
    for label, ours, ref in rows:
        print(f"| {label} | {ours:.4f} | {ref:.4f} | {100 * (ours / ref - 1):+.2f} % |")
    print(f"take-off mass {Quadrotor().mass} kg")


# --------------------------------------------------------------------------- convergence
def convergence() -> None:
    heading("Convergence: 10 s open-loop response, physics rate f against 2 f")
    print("Coaxial (doublets on every stick, 50 Hz control; peak % / RMS % of each state group):")
    print("| f -> 2 f | " + " | ".join(tc.GROUPS) + " | pose measure of the quadrotor [%] |")
    print("|---" * (len(tc.GROUPS) + 2) + "|")
    rate_lines: list[str] = []
    random_sticks = np.random.default_rng(0).uniform(-0.1, 0.1, size=(500, 4))

    def random_schedule(t: float) -> Any:
        return random_sticks[round(t * tc.CONTROL_HZ)]

    runs = [(hz, "doublets", tc.doublet_schedule) for hz in (200, 300, COAX_HZ, 500, 2 * COAX_HZ)]
    runs.append((COAX_HZ, "random sticks (trim +- 0.1, new draw every 20 ms, seed 0)", random_schedule))
    for hz, label, schedule in runs:
        coarse = tc.simulate_pybullet(CoaxialHelicopter(), hz, 10.0, schedule)
        fine = tc.simulate_pybullet(CoaxialHelicopter(), 2 * hz, 10.0, schedule)
        change = tc.relative_change(coarse, fine)
        cells = " | ".join(f"{100 * a:.2f} / {100 * b:.2f}" for a, b in change.values())
        print(f"| {hz} -> {2 * hz}, {label} | {cells} | {100 * tc.pose_change(coarse, fine):.2f} |")
        if schedule is not tc.doublet_schedule or hz not in (COAX_HZ, 2 * COAX_HZ):
            continue
        rates = np.abs(coarse[:, 9:12] - fine[:, 9:12]).max(axis=0) / np.abs(fine[:, 9:12]).max()
        worst = int(np.argmax(np.abs(coarse[:, 11] - fine[:, 11])))
        rate_lines.append(
            f"{hz} -> {2 * hz} Hz: body-rate peak change per axis (p, q, r) / peak |rates|:"
            f" {np.round(100 * rates, 2).tolist()} %, largest r change at t = {worst / tc.CONTROL_HZ:.2f} s"
        )
        pose = np.r_[0:3, 6:9]
        excursion = np.abs(fine[:, pose] - fine[0, pose]).max(axis=0)
        per = np.abs(coarse[:, pose] - fine[:, pose]).max(axis=0) / excursion
        rate_lines.append(
            f"    pose measure per signal (N, E, D, roll, pitch, yaw): {np.round(100 * per, 3).tolist()} %"
        )
    print("\n".join(rate_lines))
    print("\nQuadrotor (aileron doublet, elevator, throttle and rudder steps; sampled every 0.1 s):")
    print("| f -> 2 f | max over N, E, D, roll, pitch, yaw of change / excursion | per signal [%] |")
    print("|---|---|---|")
    for hz in (QUAD_HZ, 2 * QUAD_HZ):
        coarse, fine = tq.open_loop_trajectory(hz), tq.open_loop_trajectory(2 * hz)
        excursion = np.abs(fine - fine[0]).max(axis=0)
        per = np.abs(coarse - fine).max(axis=0) / excursion
        change = 100 * tq.relative_change(coarse, fine)
        print(f"| {hz} -> {2 * hz} | {change:.2f} % | {np.round(100 * per, 3).tolist()} |")
    print("\nQuadrotor, the other states (peak change / peak value, %):")
    for hz in (QUAD_HZ, 2 * QUAD_HZ):
        coarse_g, fine_g = quad_groups(hz), quad_groups(2 * hz)
        quad_cells = {
            k: round(100 * float(np.abs(coarse_g[k] - fine_g[k]).max() / np.abs(fine_g[k]).max()), 3)
            for k in coarse_g
        }
        print(f"{hz} -> {2 * hz} Hz: {quad_cells}")


def quad_groups(hz: int) -> dict[str, Any]:
    """Velocity, body rates and delivered motor torques of the quadrotor's open-loop flight every 0.1 s."""
    q = Quadrotor()
    client = tq.new_client(hz)
    body = q.spawn(client, (0.0, 0.0, -10.0))
    q.reset()
    rows = []
    every = round(0.1 * hz)
    for k in range(round(10.0 * hz) + 1):
        q.set_sticks(tq.open_loop_sticks(k / hz))
        s = q.apply(client, body, 1.0 / hz)
        if k % every == 0:
            rows.append(np.concatenate([s.velocity, s.body_rates, q.internal]))
        client.stepSimulation()
    client.disconnect()
    a = np.array(rows)
    return {"velocity": a[:, 0:3], "body rates": a[:, 3:6], "motor torques": a[:, 8:11]}


# -------------------------------------------------------------------------------- timing
def best(fn: Callable[[], object], n: int = 5000) -> float:
    """Best of 5 repeats of ``n`` calls, per call [us] of this process's CPU time.

    CPU time rather than wall time: on a shared machine the process is descheduled at random, which
    wall time would count.
    """
    return min(timeit.repeat(fn, number=n, repeat=5, timer=time.process_time)) / n * 1e6


def time_airframe(frame: Airframe, hz: int) -> tuple[float, float, float, float]:
    """``apply``, ``Airframe.apply``, ``wrench + internal_derivative`` and ``stepSimulation`` [us]."""
    client = BulletClient(connection_mode=pybullet.DIRECT)
    client.setGravity(0.0, 0.0, -GRAVITY)
    client.setTimeStep(1.0 / hz)
    body = frame.spawn(client, [0.0, 0.0, -10.0], [0.05, -0.03, 0.2])
    frame.reset()
    frame.set_sticks(frame.trim()[0] + np.array([0.05, -0.05, 0.02, 0.05]))
    dt = 1.0 / hz
    wind = np.array([0.5, -0.2, 0.1])
    t_apply = best(lambda: frame.apply(client, body, dt, wind))
    t_base = best(lambda: Airframe.apply(frame, client, body, dt, wind))
    state = frame.apply(client, body, dt)
    internal, sticks = frame.internal.copy(), frame.sticks.copy()
    t_model = best(
        lambda: (
            frame.wrench(internal, state, sticks, wind),
            frame.internal_derivative(internal, state, sticks),
        )
    )
    t_step = best(client.stepSimulation)
    client.disconnect()
    return t_apply, t_base, t_model, t_step


def timing() -> None:
    heading("Cost of one physics sub-step (CPU time, best of 5 x 5000 calls, this machine)")

    print(
        "| airframe | apply [us] | Airframe.apply (base, numpy) [us] | wrench + internal_derivative [us] |"
        " stepSimulation [us] | sub-steps per 50 Hz step | model + physics per env step [us] |"
    )
    print("|---|---|---|---|---|---|---|")
    for frame, hz in ((CoaxialHelicopter(), COAX_HZ), (Quadrotor(), QUAD_HZ)):
        t_apply, t_base, t_model, t_step = time_airframe(frame, hz)
        sub = hz // 50
        per_step = sub * (t_apply + t_step)
        print(
            f"| {frame.name} | {t_apply:.1f} | {t_base:.1f} | {t_model:.1f} | {t_step:.1f} | {sub} |"
            f" {per_step:.0f} (= {1e6 / per_step:.0f} steps/s for the vehicle alone) |"
        )
    gust = GustModel(0.5, np.random.default_rng(0))
    clock = iter(np.arange(0.0, 1e6, 0.004).tolist())
    position = np.zeros(3)
    t_gust = best(lambda: gust.velocity(next(clock), position, 1.0))
    print(f"GustModel.velocity (turbulence and gusts, one query): {t_gust:.1f} us")
    print("targets, everything included: 2500 env steps/s (quadrotor) = 400 us, 1500 (coaxial) = 667 us")


def main() -> None:
    print("# uav-envs airframe report (python docs/airframe_report.py)")
    coaxial_trim()
    coaxial_yaw()
    coaxial_linearisation()
    coaxial_aileron_step()
    quad_frequency_response()
    quad_gains()
    convergence()
    timing()


if __name__ == "__main__":
    main()
