"""Minimum-time references of the full tailsitter model (``vtol3d``, and ``vtol2d`` in its faithful
plane): docs/planning.md, "The full model's limit".

Direct multiple shooting on the env's own transition: one node per env step, the step length of
each segment (start to target 1, target 1 to 2, ...) a decision variable, the passage tolerance as
a constraint at each segment's last node, the actuator limits, the floor and the off-path tube as
bounds, and the total time as the objective. IPOPT (through CasADi: ``pip install ./python[opt]``)
solves it with exact second derivatives, so the transition is written once more here as a CasADi
expression; ``check_transcription`` holds it to the Rust transition (``flyonic.Transition``) on
random states, and every reference is replayed through the Rust env, which has the last word.

A solve starts from a flight (a trained policy's, ``policy_flight``), in three stages:

1. free step lengths on the flight's node counts (the time-scaled problem);
2. the same on node counts re-meshed to the env's ``dt`` (``round(T_j / dt)`` nodes in segment j);
3. the env's step ``dt`` fixed, ``ceil(T_j / dt)`` nodes per segment (a feasibility problem), then
   one node fewer at a time in the segment of most slack while the replay still succeeds.

The result is a locally optimal, replay-verified plan (its open-loop actions fly every target in
the env at its own step), not a proof of optimality: another start can find a faster one, and the
best over the starts is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence

import numpy as np

from ._native import Env, Transition

NX = 18
# The ETH tailsitter (docs/parameters.md, eth_vtol_param) and the env's limits (docs/environments.md).
_P = dict(rho=1.2, ad=0.0133, kp1=1e-4, b_pitch=7.46e-6, b_yaw=4.12e-6, b_roll=3.19e-6,
          c_pitch=2.18e-4, c_roll=3.18e-4, kappa=8.72e-3, arm=0.14, kl1=0.1, kl2=0.1, kd1=1e-4,
          kd2=1e-4, mass=0.150, inertia=(4.62e-4, 2.32e-3, 1.87e-3))
# The actions of each kind (rotor thrusts [N], flap angles [rad]) and their limits.
LIMITS = {
    "vtol3d": (np.array([0.1, 0.1, -0.87, -0.87]), np.array([1.2, 1.2, 0.79, 0.79])),
    "vtol2d": (np.array([0.1, 0.1]), np.array([1.2, 1.2])),
}
Z_FLOOR = -5.0        # both tailsitter envs end below this height
MAX_RATE = 100.0      # and above this body rate [rad/s]
# Smoothing of the two kinks of the model (at airspeed 0 and at v_x = 0): |difference| to the
# Rust transition below 1e-11 on random states (check_transcription).
_EPS = 1e-10


def _casadi():
    try:
        import casadi
    except ImportError as e:  # pragma: no cover - the message is the point
        raise ImportError("flyonic.min_time needs CasADi: pip install ./python[opt]") from e
    return casadi


def _kind(kind: str) -> str:
    if kind not in LIMITS:
        raise ValueError(f"invalid kind = {kind!r}: must be one of {sorted(LIMITS)} (the tailsitter envs)")
    return kind


def transition_expression(kind: str = "vtol3d"):
    """The transition ``x' = F(x, u, h)`` of ``kind`` as a CasADi function (faithful model, no
    wing terms), rows as ``flyonic.Transition``'s: x_W, v_B, R_W row by row, omega_B. Actions are
    taken inside the model's limits (the NLP bounds them; the Rust step clamps). vtol2d: the two
    rotor thrusts, flaps at 0, and the planar restriction (docs/environments.md, The 2D
    restriction): the model sees the full v_B, then F_z, tau_x, tau_y, v_z, omega_x and omega_y are
    zeroed before the step."""
    ca = _casadi()
    p = _P
    planar = _kind(kind) == "vtol2d"
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", len(LIMITS[kind][0]))
    h = ca.SX.sym("h")
    pos, v, rot, w = x[0:3], x[3:6], ca.reshape(x[6:15], 3, 3).T, x[15:18]
    f_r, f_l = u[0], u[1]
    d_r, d_l = (0, 0) if planar else (u[2], u[3])
    vx, vz = v[0], v[2]
    nu2 = vx**2 + vz**2
    nu = ca.sqrt(nu2 + _EPS)
    s, c = vz / nu, vx / nu  # sin and cos of the angle of attack atan2(v_z, v_x)
    lift = (p["kl1"] * s * c**2 + p["kl2"] * s**3) * nu2
    drag = (p["kd1"] * s**2 * c + p["kd2"] * c) * nu2
    force = ca.vertcat(f_l + f_r - drag, 0, -lift)
    slip = (0.5 * (vx + ca.sqrt(vx**2 + _EPS))) ** 2  # max(0, v_x)^2
    disk = p["rho"] * p["ad"]
    vl2 = vz**2 + 2 * f_l / disk + slip
    vr2 = vz**2 + 2 * f_r / disk + slip
    pitch = (p["b_pitch"] + p["c_pitch"] * d_l) * vl2 + (p["b_pitch"] + p["c_pitch"] * d_r) * vr2 + p["kp1"] * s * nu2
    roll = (p["b_roll"] + p["c_roll"] * d_r) * vr2 - (p["b_roll"] + p["c_roll"] * d_l) * vl2
    yaw = p["b_yaw"] * (vr2 - vl2)
    torque = ca.vertcat(roll + p["kappa"] * (f_r - f_l), pitch, yaw + p["arm"] * (f_l - f_r))
    if planar:
        force = ca.vertcat(force[0], force[1], 0)
        torque = ca.vertcat(0, 0, torque[2])
        v = ca.vertcat(v[0], v[1], 0)
        w = ca.vertcat(0, 0, w[2])
    inertia = ca.DM(p["inertia"])
    gravity = ca.DM([0.0, 0.0, -9.81])
    # rigid_body_simple (docs/integrators.md): semi-implicit Euler, then the Rodrigues rotation.
    v_w1 = rot @ v + (rot @ force + gravity * p["mass"]) * (h / p["mass"])
    pos1 = pos + v_w1 * h
    w1 = w + ((torque - ca.cross(w, inertia * w)) / inertia) * h
    om = rot @ ((w + w1) * 0.5 * h)
    z = ca.sumsqr(om)
    a = sum((-z) ** k / math.factorial(2 * k + 1) for k in range(7))  # sin n / n
    b = sum((-z) ** k / math.factorial(2 * k + 2) for k in range(7))  # (1 - cos n) / n^2
    sk = ca.vertcat(ca.horzcat(0, -om[2], om[1]), ca.horzcat(om[2], 0, -om[0]), ca.horzcat(-om[1], om[0], 0))
    rot1 = (ca.DM.eye(3) + sk * a + sk @ sk * b) @ rot
    x1 = ca.vertcat(pos1, rot1.T @ v_w1, ca.reshape(rot1.T, 9, 1), w1)
    return ca.Function(f"{kind}_step", [x, u, h], [x1])


def check_transcription(rows: int = 200, seed: int = 0, kind: str = "vtol3d") -> float:
    """The largest difference between the CasADi and the Rust transition of ``kind`` over
    ``rows`` random states, actions and step lengths (attitudes uniform, speeds up to ~20 m/s)."""
    f, g = Transition(_kind(kind)), transition_expression(kind)
    u_low, u_high = LIMITS[kind]
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(rows):
        q = rng.normal(size=4)
        w0, x0, y0, z0 = q / np.linalg.norm(q)
        rot = np.array([
            [1 - 2 * (y0 * y0 + z0 * z0), 2 * (x0 * y0 - z0 * w0), 2 * (x0 * z0 + y0 * w0)],
            [2 * (x0 * y0 + z0 * w0), 1 - 2 * (x0 * x0 + z0 * z0), 2 * (y0 * z0 - x0 * w0)],
            [2 * (x0 * z0 - y0 * w0), 2 * (y0 * z0 + x0 * w0), 1 - 2 * (x0 * x0 + y0 * y0)],
        ])
        x = np.concatenate([rng.normal(size=3) * 5, rng.normal(size=3) * 6, rot.ravel(), rng.normal(size=3) * 5])
        u = rng.uniform(u_low, u_high)
        h = rng.uniform(0.005, 0.05)
        worst = max(worst, float(np.max(np.abs(f.step(x, u, h)[0] - np.array(g(x, u, h)).ravel()))))
    return worst


@dataclass
class Flight:
    """A flight on a course: states (K + 1 rows), actions (K rows), and the step after which each
    target was reached (``reach[j]`` for target j + 1)."""

    states: np.ndarray
    actions: np.ndarray
    reach: List[int]


def _row(env: Env) -> np.ndarray:
    import json

    episode = json.loads(env.get_state())["episode"]
    s = episode["states"][episode["cur"]]
    return np.array(s["x_w"] + s["v_b"] + sum(s["r_w"], []) + s["omega_b"], dtype=float)


def course_of(seed: int, config: Optional[dict] = None, kind: str = "vtol3d") -> np.ndarray:
    """The course ``flyonic fly --env KIND --seed SEED`` flies: the start, the targets and the
    dummy point, (N + 1) x 3."""
    env = Env(_kind(kind), config)
    env.reset(seed=seed)
    return np.array(env.course()[0])


def _fly(kind: str, env: Env, obs, act) -> Flight:
    """Step ``env`` with ``act(obs, k)`` (clipped to the limits) until it returns None or the
    episode ends, recording the states, the actions and the step of each target reached."""
    u_low, u_high = LIMITS[kind]
    states, actions, reach = [_row(env)], [], []
    reached = 1
    while True:
        a = act(obs, len(actions))
        if a is None:
            break
        a = np.clip(np.asarray(a, float), u_low, u_high)
        obs, _, terminated, truncated, info = env.step(a)
        states.append(_row(env))
        actions.append(a)
        while info["reached"] > reached:
            reach.append(len(actions))
            reached += 1
        if terminated or truncated:
            break
    return Flight(np.array(states), np.array(actions), reach)


def replay(course: np.ndarray, actions: np.ndarray, config: Optional[dict] = None, kind: str = "vtol3d") -> Flight:
    """Fly ``actions`` open loop on ``course`` in the Rust env of ``kind`` (actions clipped to
    the limits); stops at the episode's end."""
    env = Env(_kind(kind), config, strict_actions=False)
    obs, _ = env.reset(waypoints=np.asarray(course, float))
    return _fly(kind, env, obs, lambda _, k: actions[k] if k < len(actions) else None)


def policy_flight(policy, course: np.ndarray, deterministic: bool = True, seed: int = 0) -> Flight:
    """A trained policy's flight on ``course`` (closed loop, the policy's own env config)."""
    kind = _kind(policy.env_kind)
    env = Env(kind, policy.config.get("env"), strict_actions=False)
    obs, _ = env.reset(waypoints=np.asarray(course, float))
    policy.seed(seed)
    return _fly(kind, env, obs, lambda o, _: policy.act(o, deterministic=deterministic))


@dataclass
class Reference:
    """A replay-verified minimum-time plan: ``time`` = steps x dt to the last target."""

    time: float
    steps: int
    actions: np.ndarray
    segment_steps: List[int]
    continuous_time: float
    start: str = ""
    history: List[str] = field(default_factory=list)


def _resample(flight: Flight, counts: Sequence[int]) -> tuple:
    """States and actions of ``flight`` interpolated onto ``counts[j]`` nodes per segment."""
    bounds = [0] + list(flight.reach)
    xs, us = [flight.states[0]], []
    for j, n in enumerate(counts):
        a, b = bounds[j], bounds[j + 1]
        for k in range(1, n + 1):
            t = a + (b - a) * k / n
            i = min(int(math.floor(t)), len(flight.states) - 2)
            frac = t - i
            xs.append((1 - frac) * flight.states[i] + frac * flight.states[i + 1])
            us.append(flight.actions[min(int(a + (b - a) * (k - 1) / n), len(flight.actions) - 1)])
    return np.array(xs), np.array(us)


def _solve(kind, course, x0, counts, x_init, u_init, h_bounds, r_tol, off_path, margin, fixed_h=None, max_iter=500):
    """One NLP: returns (ok, X, U, H)."""
    ca = _casadi()
    step = transition_expression(kind)
    u_low, u_high = LIMITS[kind]
    nu = len(u_low)
    targets = np.asarray(course, float)[1 : 1 + len(counts)]
    starts = np.asarray(course, float)[: len(counts)]
    K = int(sum(counts))
    seg = np.repeat(np.arange(len(counts)), counts)
    opti = ca.Opti()
    X = opti.variable(NX, K + 1)
    U = opti.variable(nu, K)
    T = opti.variable(1, K)  # position of each node's projection on its segment, in [0, 1]
    H = opti.variable(len(counts)) if fixed_h is None else ca.DM([fixed_h] * len(counts))
    opti.subject_to(X[:, 0] == x0)
    for k in range(K):
        opti.subject_to(X[:, k + 1] == step(X[:, k], U[:, k], H[int(seg[k])]))
        a, b = starts[seg[k]], targets[seg[k]]
        off = X[0:3, k + 1] - (a + T[k] * (b - a))
        opti.subject_to(ca.sumsqr(off) <= (off_path - 0.5) ** 2)
        opti.subject_to(ca.sumsqr(X[15:18, k + 1]) <= (0.9 * MAX_RATE) ** 2)
    ends = np.cumsum(counts)
    for j, e in enumerate(ends):
        opti.subject_to(ca.sumsqr(X[0:3, int(e)] - targets[j]) <= (r_tol - margin) ** 2)
    opti.subject_to(opti.bounded(0, T, 1))
    for i in range(nu):
        opti.subject_to(opti.bounded(u_low[i], U[i, :], u_high[i]))
    opti.subject_to(X[2, :] >= Z_FLOOR + 0.5)
    du = U[:, 1:] - U[:, :-1]
    smooth = 1e-6 * ca.sumsqr(du)
    if fixed_h is None:
        opti.subject_to(opti.bounded(h_bounds[0], H, h_bounds[1]))
        opti.minimize(ca.dot(ca.DM(counts), H) + smooth)
        opti.set_initial(H, float(np.mean(h_bounds)))
    else:
        opti.minimize(smooth)
    opti.set_initial(X, x_init.T)
    opti.set_initial(U, u_init.T)
    opti.set_initial(T, 0.5)
    opts = {"print_level": 0, "max_iter": max_iter, "tol": 1e-8, "constr_viol_tol": 1e-9, "acceptable_iter": 0}
    opti.solver("ipopt", {"expand": True, "print_time": False}, opts)
    try:
        sol = opti.solve()
    except RuntimeError:
        return False, None, None, None
    h = np.atleast_1d(np.array(sol.value(H), float)).ravel()
    return True, np.array(sol.value(X)).T, np.array(sol.value(U)).T, h


def solve(course: np.ndarray, start: Flight, dt: float = 0.025, r_tol: float = 1.0, off_path: float = 5.0,
          margin: float = 0.02, config: Optional[dict] = None, label: str = "", kind: str = "vtol3d",
          max_iter: int = 500) -> Optional[Reference]:
    """The three stages of the module docs from ``start`` on the env ``kind`` (its faithful
    defaults: dt 0.025 s, r_tol 1 m, a 5 m tube); None if no stage-3 plan replays."""
    _kind(kind)
    x0 = start.states[0]
    counts = [b - a for a, b in zip([0] + start.reach[:-1], start.reach)]
    history = []
    ok, X, U, H = _solve(kind, course, x0, counts, start.states[: sum(counts) + 1], start.actions[: sum(counts)],
                         (0.4 * dt, 1.6 * dt), r_tol, off_path, margin, max_iter=max_iter)
    if not ok:
        return None
    seg_t = [n * h for n, h in zip(counts, H)]
    history.append(f"stage 1: {sum(seg_t):.4f} s on {counts} nodes")
    flight1 = Flight(X, U, list(np.cumsum(counts)))
    counts2 = [max(1, round(t / dt)) for t in seg_t]
    x2, u2 = _resample(flight1, counts2)
    ok, X2, U2, H2 = _solve(kind, course, x0, counts2, x2, u2, (0.5 * dt, 1.5 * dt), r_tol, off_path, margin, max_iter=max_iter)
    if ok:
        seg_t = [n * h for n, h in zip(counts2, H2)]
        flight1 = Flight(X2, U2, list(np.cumsum(counts2)))
        history.append(f"stage 2: {sum(seg_t):.4f} s on {counts2} nodes")
    continuous = sum(seg_t)
    counts3 = [max(1, math.ceil(t / dt - 1e-9)) for t in seg_t]
    best = None
    tried = set()
    while tuple(counts3) not in tried and len(tried) < 8:
        tried.add(tuple(counts3))
        x3, u3 = _resample(flight1, counts3)
        ok, X3, U3, _ = _solve(kind, course, x0, counts3, x3, u3, None, r_tol, off_path, margin, fixed_h=dt, max_iter=max_iter)
        flown = replay(course, U3, config, kind) if ok else None
        if not (ok and len(flown.reach) == len(counts3)):
            history.append(f"stage 3: {counts3} {'does not replay' if ok else 'infeasible'}")
            if best is None:
                counts3 = [n + 1 for n in counts3]
                continue
            break
        steps = flown.reach[-1]
        history.append(f"stage 3: {counts3} replays, every target in {steps} steps")
        best = Reference(steps * dt, steps, U3[:steps], list(counts3), continuous, label, list(history))
        flight1 = Flight(X3, U3, list(np.cumsum(counts3)))
        # One node fewer in the segment whose continuous time is shortest of its whole steps.
        slack = [n * dt - t for n, t in zip(counts3, seg_t)]
        j = int(np.argmax(slack))
        counts3 = list(counts3)
        counts3[j] -= 1
        if counts3[j] < 1:
            break
    if best is not None:
        best.history = history
    return best


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m flyonic.min_time --policy P [P ...] --seeds 1-20 --out FILE.json``: the
    reference of each course from each policy's deterministic flight, the best kept, written as
    JSON with the policies' own times and the gaps after every course (a row printed per course;
    run again, it continues a file of the same policies)."""
    import argparse
    import json
    import os
    import time

    from .policy import Policy

    ap = argparse.ArgumentParser(prog="python -m flyonic.min_time", description=main.__doc__)
    ap.add_argument("--policy", nargs="+", required=True, help="trained vtol3d or vtol2d checkpoints (one kind): starts, and the policies compared")
    ap.add_argument("--seeds", default="1-20", help="courses: those `flyonic fly --env KIND --seed S` flies (a-b or a,b,c)")
    ap.add_argument("--out", required=True, help="the JSON file to write (atomically)")
    ap.add_argument("--max-iter", type=int, default=500, help="IPOPT iterations per solve (default 500)")
    args = ap.parse_args(argv)
    if "-" in args.seeds:
        lo, hi = (int(s) for s in args.seeds.split("-"))
        seeds = list(range(lo, hi + 1))
    else:
        seeds = [int(s) for s in args.seeds.split(",")]
    policies = [Policy.load(p) for p in args.policy]
    kind = policies[0].env_kind
    for p in policies:
        if p.env_kind != kind or kind not in LIMITS:
            raise SystemExit(f"--policy {p.path}: trained on {p.env_kind}; all must be of one tailsitter env ({sorted(LIMITS)})")
    print(f"{kind} transcription against the Rust transition: max |difference| {check_transcription(kind=kind):.1e}")
    doc = {"env": kind, "dt": 0.025, "what": "replay-verified locally optimal minimum-time plans of the full model (flyonic.min_time)",
           "policies": [p.path for p in policies], "courses": []}
    if os.path.exists(args.out):  # continue a file of the same policies: its courses are kept
        with open(args.out) as f:
            old = json.load(f)
        if old.get("env") == kind and old.get("policies") == doc["policies"]:
            doc["courses"] = old["courses"]
    # Courses solved before are kept; those without a plan are tried again.
    doc["courses"] = [row for row in doc["courses"] if "time" in row]
    done = {row["seed"] for row in doc["courses"]}
    for seed in seeds:
        if seed in done:
            continue
        course = course_of(seed, kind=kind)
        t0 = time.time()
        own, best = [], None
        for p in policies:
            flight = policy_flight(p, course)
            finished = len(flight.reach) == len(course) - 2
            own.append(flight.reach[-1] * 0.025 if finished else None)
            if not finished:
                continue
            ref = solve(course, flight, label=p.path, kind=kind, max_iter=args.max_iter)
            if ref is not None and (best is None or ref.steps < best.steps):
                best = ref
        row = {"seed": seed, "course": np.asarray(course).tolist(), "policy_times": own}
        if best is not None:
            row.update(time=best.time, steps=best.steps, continuous_time=best.continuous_time,
                       segment_steps=best.segment_steps, start=best.start, history=best.history,
                       actions=best.actions.tolist(),
                       gaps=[None if t is None else t / best.time for t in own])
        doc["courses"].append(row)
        doc["courses"].sort(key=lambda r: r["seed"])
        tmp = args.out + ".tmp"
        with open(tmp, "w") as f:  # after every course, atomically: an interrupted run keeps its courses
            json.dump(doc, f)
        os.replace(tmp, args.out)
        times = ", ".join("–" if t is None else f"{t:.3f}" for t in own)
        gaps = ", ".join("–" if t is None else f"{t / best.time:.3f}" for t in own) if best else "–"
        ref_text = f"{best.time:.3f} s" if best else "none"
        print(f"course {seed}: policies {times} s, reference {ref_text}, gaps {gaps} ({time.time() - t0:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
