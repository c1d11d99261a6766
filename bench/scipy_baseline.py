#!/usr/bin/env python3
"""NumPy/SciPy baseline of the geardyn spur-gear-pair model (docs/model.md), written as a gear
researcher would write it: a Python right-hand side and ``scipy.integrate.solve_ivp``.

Two jobs:

1. the speed baseline that geardyn (Rust) is benchmarked against (``--json``, ``--repeat``);
2. an independent cross-check of geardyn's numbers: the DTE on the output grid (``--out``) must
   agree with geardyn's to ~1e-9 m on the paper case. A disagreement is a bug in one of them.

Self-installing
---------------
Needs only Python >= 3.11 with pip. If ``numpy``/``scipy`` cannot be imported, the script creates a
virtual environment ``bench/.venv`` next to itself (``python3 -m venv``), runs
``bench/.venv/bin/python3 -m pip install --quiet numpy scipy`` there (pip's output goes to stderr,
so ``--json`` stays one clean line on stdout), and re-executes itself with the venv's interpreter.
If the venv cannot be created (e.g. a Debian python without ``ensurepip``), it falls back to
``python3 -m pip install --quiet --user numpy scipy`` into the user site. Non-interactive.
``bench/.venv`` is git-ignored; delete it to force a fresh install.

Model (docs/model.md, not the paper's misprinted equations)
------------------------------------------------------
States ``[x1, y1, θ1, x2, y2, θ2, ẋ1, ẏ1, θ̇1, ẋ2, ẏ2, θ̇2]``. φ_i = ω_i t + θ_i + β_i, φ̇_i = ω_i + θ̇_i.
Per-gear 3x3 mass blocks solved in closed form (see ``make_rhs``; the gear's block is derived there).
Mesh force F_m = k_m f(δ) + c_m δ̇ [in contact], dead zone |δ| <= b0, c_m = 2 ξ_m sqrt(k_m m_e),
m_e = I1 I2/(I2 R1² + I1 R2²). Rectangular stiffness wave, t = 0 starts a double-tooth zone of length
(ε−1) T_m. R_i base radii, I_i = ½ m_i r_pitch,i², T2 = T1 R2/R1, gravity 9.81 m/s² along −y with
its torque on the offset mass centres. Initial state: static equilibrium at k̄ = k_d(ε−1) + k_s(2−ε)
with ρ = 0, gravity on, drive-flank contact, θ2 = 0, velocities 0 (closed form, ``static_state``).

Integration
-----------
``solve_ivp`` is called piecewise: one call per constant-stiffness segment (the switch instants
n·T_m and (n+ε−1)·T_m are known), so no step straddles a stiffness switch. Inside a call the contact
state (drive / free / back flank) is fixed; terminal events δ − b0 = 0 and δ + b0 = 0 (with the
crossing direction that leaves the current state) stop the call, the contact state is switched and
the integration restarts from the located event. The output grid t_k = transient + k·T_m/N,
k = 0 … round(duration·N/T_m) − 1, is sampled with ``t_eval`` (the solver's dense output).
Out of contact the step is capped at T_m/N (the free motion is slow and a long step could jump over
a brief return into contact). Limitation (scipy's, kept on purpose): an event is seen only as a sign
change of δ ∓ b0 between step ends, so an excursion across |δ| = b0 shorter than one step is missed.
The JSON field ``n_inconsistent`` counts grid samples whose δ contradicts the contact state they
were integrated in (0 for the paper case and any case without tooth separation; a warning goes to
stderr otherwise — e.g. ``--torque 0.5 --speed-rpm 15000 --rho1 3e-3 --duration 0.01`` rattles and
shows some). Treat such runs as unreliable for the cross-check.
The RHS is plain Python scalar arithmetic (math.sin/cos; ``y.tolist()``) returning a NumPy array —
the ordinary, reasonably written researcher version; no numba/cython, no vectorisation tricks.
Default atol (when ``--atol`` is not given) is 1e-4·rtol.

Self-checks (``--self-check`` runs them; results of the last run are in the commit message / report)
---------------------------------------------------------------------------------------------------
* static: at t = 0, δ = b0 + (T1/R1)/k̄ exactly (the initial state is that equilibrium), and with a
  constant stiffness k̄ (``stiffness_override``) and ρ = 0 the state stays put (|δ − δ0| tiny).
* periodicity: with ρ = 0 the kept DTE repeats every mesh period (max |DTE(t + T_m) − DTE(t)| ≪ 1e-9 m).
* convergence: DOP853 at rtol = 1e-12 vs 1e-10 agree to ≪ 1e-9 m on the whole output grid.

Examples
--------
    python3 bench/scipy_baseline.py --json                                   # paper case, ρ = 0
    python3 bench/scipy_baseline.py --rho1 3e-3 --rtol 1e-12 --out dte.csv --json
    python3 bench/scipy_baseline.py --method RK45 --rtol 1e-8 --repeat 3 --json
    python3 bench/scipy_baseline.py --reference --out ref.csv
    python3 bench/scipy_baseline.py --self-check
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _ensure_deps() -> None:
    """Make numpy and scipy importable, installing them if needed (see the module docstring)."""
    try:
        import numpy  # noqa: F401
        import scipy  # noqa: F401
        return
    except ImportError:
        pass
    if os.environ.get("GEARDYN_BENCH_BOOTSTRAPPED"):
        sys.exit("scipy_baseline: numpy/scipy still not importable after installing them")
    env = dict(os.environ, GEARDYN_BENCH_BOOTSTRAPPED="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
    venv = HERE / ".venv"
    py = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python3")
    if py.exists() and subprocess.run([str(py), "-c", "import numpy, scipy"],
                                      capture_output=True).returncode == 0:
        sys.stdout.flush()
        os.execve(str(py), [str(py), str(Path(__file__).resolve())] + sys.argv[1:], env)
    try:
        if not py.exists():
            print(f"scipy_baseline: creating {venv}", file=sys.stderr)
            subprocess.check_call([sys.executable, "-m", "venv", str(venv)], stdout=sys.stderr)
        print("scipy_baseline: installing numpy scipy into the venv", file=sys.stderr)
        subprocess.check_call([str(py), "-m", "pip", "install", "--quiet", "numpy", "scipy"],
                              stdout=sys.stderr, env=env)
        interp = str(py)
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"scipy_baseline: venv failed ({e}); installing into the user site", file=sys.stderr)
        subprocess.check_call([sys.executable, "-m", "pip", "install", "--quiet", "--user",
                               "numpy", "scipy"], stdout=sys.stderr, env=env)
        interp = sys.executable
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(interp, [interp, str(Path(__file__).resolve())] + sys.argv[1:], env)


_ensure_deps()

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

G = 9.81
DRIVE, FREE, BACK = 1, 0, -1


# ----------------------------------------------------------------------------------------------
# Parameters
# ----------------------------------------------------------------------------------------------
def contact_ratio(z1, z2, module, alpha, ha=1.0):
    """Involute contact ratio of a standard pair (docs/model.md §4)."""
    r1, r2 = 0.5 * module * z1, 0.5 * module * z2
    rb1, rb2 = r1 * math.cos(alpha), r2 * math.cos(alpha)
    ra1, ra2 = r1 + ha * module, r2 + ha * module
    a = r1 + r2
    path = math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - a * math.sin(alpha)
    return path / (math.pi * module * math.cos(alpha))


def make_params(a):
    """Derived parameters of the paper case (Table 1 + docs/model.md §6), overridden by the CLI."""
    z1, z2, m1, m2, module = 23, 47, 0.21, 0.37, 2.5e-3
    alpha = math.radians(20.0)
    r1, r2 = 0.5 * module * z1, 0.5 * module * z2
    R1, R2 = r1 * math.cos(alpha), r2 * math.cos(alpha)
    I1, I2 = 0.5 * m1 * r1**2, 0.5 * m2 * r2**2
    eps = contact_ratio(z1, z2, module, alpha)
    ks, kd = 1.3e8, 2.5e8
    om1 = a.speed_rpm * 2.0 * math.pi / 60.0
    om2 = om1 * z1 / z2
    p = dict(
        z1=z1, z2=z2, m1=m1, m2=m2, module=module, alpha=alpha, R1=R1, R2=R2, I1=I1, I2=I2,
        eps=eps, ks=ks, kd=kd, kbar=kd * (eps - 1.0) + ks * (2.0 - eps),
        me=I1 * I2 / (I2 * R1**2 + I1 * R2**2), xi=0.1, kb=6.56e7, cb=1.0e3, b0=a.backlash,
        T1=a.torque, T2=a.torque * R2 / R1, om1=om1, om2=om2, Tm=2.0 * math.pi / (z1 * om1),
        rho1=a.rho1, rho2=a.rho2, beta1=math.radians(a.beta1_deg),
        beta2=math.radians(a.beta2_deg), g=G, stiffness_override=None,
    )
    return p


def static_state(p):
    """Static equilibrium (docs/model.md §6) at k̄, ρ = 0, gravity on, drive flank, θ2 = 0, v = 0.

    With ρ = 0 and zero velocities the equations reduce to k x1 = −F sinα, k y1 = −F cosα − m1 g,
    0 = T1 − F R1 (so F = T1/R1; the gear's θ equation then holds because T2 = T1 R2/R1),
    k x2 = F sinα, k y2 = F cosα − m2 g, and F = k̄ (δ − b0)  =>  δ0 = b0 + F/k̄; θ1 from δ.
    """
    sa, ca = math.sin(p["alpha"]), math.cos(p["alpha"])
    F = p["T1"] / p["R1"]
    k = p["kb"]
    x1, y1 = -F * sa / k, (-F * ca - p["m1"] * p["g"]) / k
    x2, y2 = F * sa / k, (F * ca - p["m2"] * p["g"]) / k
    d0 = p["b0"] + F / p["kbar"]
    th2 = 0.0
    th1 = (d0 - (x1 - x2) * sa - (y1 - y2) * ca + p["R2"] * th2) / p["R1"]
    y = np.zeros(12)
    y[:6] = [x1, y1, th1, x2, y2, th2]
    return y


def dte(p, y):
    sa, ca = math.sin(p["alpha"]), math.cos(p["alpha"])
    return (y[0] - y[3]) * sa + (y[1] - y[4]) * ca + p["R1"] * y[2] - p["R2"] * y[5]


# ----------------------------------------------------------------------------------------------
# Right-hand side
# ----------------------------------------------------------------------------------------------
def make_rhs(p, km, contact):
    """RHS for one constant-stiffness segment (stiffness km) and a fixed contact state.

    Pinion block (docs/model.md §2): with
        F̃x1 = −F sinα − c ẋ1 − k x1 + m1 ρ1 φ̇1² cosφ1,
        F̃y1 = −F cosα − m1 g − c ẏ1 − k y1 + m1 ρ1 φ̇1² sinφ1,
        Q1  = T1 − F R1 − m1 g ρ1 cosφ1:
        I1 θ̈1 = Q1 + ρ1 (sinφ1 F̃x1 − cosφ1 F̃y1),
        ẍ1 = F̃x1/m1 + ρ1 sinφ1 θ̈1,  ÿ1 = F̃y1/m1 − ρ1 cosφ1 θ̈1.

    Gear block — derived here from the gear's equations of docs/model.md §2 (verified by hand):
        m2 ẍ2 − m2 ρ2 sinφ2 θ̈2 = F̃x2 := F sinα − c ẋ2 − k x2 + m2 ρ2 φ̇2² cosφ2
        m2 ÿ2 − m2 ρ2 cosφ2 θ̈2 = F̃y2 := F cosα − m2 g − c ẏ2 − k y2 − m2 ρ2 φ̇2² sinφ2
      so ẍ2 = F̃x2/m2 + ρ2 sinφ2 θ̈2 and ÿ2 = F̃y2/m2 + ρ2 cosφ2 θ̈2. Put into the θ2 equation
        (I2 + m2 ρ2²) θ̈2 − m2 ρ2 (ẍ2 sinφ2 + ÿ2 cosφ2) = Q2 := −T2 + F R2 + m2 g ρ2 cosφ2:
        (I2 + m2ρ2²) θ̈2 − ρ2 (sinφ2 F̃x2 + cosφ2 F̃y2) − m2 ρ2² (sin²φ2 + cos²φ2) θ̈2 = Q2
      =>  I2 θ̈2 = Q2 + ρ2 (sinφ2 F̃x2 + cosφ2 F̃y2)   — as stated in the brief. The same
      substitution for the pinion reproduces docs/model.md's pinion formula (checked too). The
      torsional and translational accelerations come out of one simultaneous solve per block.
    """
    sa, ca = math.sin(p["alpha"]), math.cos(p["alpha"])
    m1, m2, I1, I2, R1, R2 = p["m1"], p["m2"], p["I1"], p["I2"], p["R1"], p["R2"]
    kb, cb, b0, g = p["kb"], p["cb"], p["b0"], p["g"]
    T1, T2, om1, om2 = p["T1"], p["T2"], p["om1"], p["om2"]
    rho1, rho2, beta1, beta2 = p["rho1"], p["rho2"], p["beta1"], p["beta2"]
    cm = 2.0 * p["xi"] * math.sqrt(km * p["me"])
    sin, cos = math.sin, math.cos
    # signed offset of the spring law: f(δ) = δ − s·b0 in contact state s = ±1
    off = b0 if contact == DRIVE else -b0

    def rhs(t, yv):
        x1, y1, th1, x2, y2, th2, vx1, vy1, w1, vx2, vy2, w2 = yv.tolist()
        d = (x1 - x2) * sa + (y1 - y2) * ca + R1 * th1 - R2 * th2
        if contact == FREE:
            F = 0.0
        else:
            dd = (vx1 - vx2) * sa + (vy1 - vy2) * ca + R1 * w1 - R2 * w2
            F = km * (d - off) + cm * dd
        # pinion
        phi1 = om1 * t + th1 + beta1
        s1, c1 = sin(phi1), cos(phi1)
        cen1 = m1 * rho1 * (om1 + w1) ** 2
        fx1 = -F * sa - cb * vx1 - kb * x1 + cen1 * c1
        fy1 = -F * ca - m1 * g - cb * vy1 - kb * y1 + cen1 * s1
        q1 = T1 - F * R1 - m1 * g * rho1 * c1
        a_th1 = (q1 + rho1 * (s1 * fx1 - c1 * fy1)) / I1
        a_x1 = fx1 / m1 + rho1 * s1 * a_th1
        a_y1 = fy1 / m1 - rho1 * c1 * a_th1
        # gear
        phi2 = om2 * t + th2 + beta2
        s2, c2 = sin(phi2), cos(phi2)
        cen2 = m2 * rho2 * (om2 + w2) ** 2
        fx2 = F * sa - cb * vx2 - kb * x2 + cen2 * c2
        fy2 = F * ca - m2 * g - cb * vy2 - kb * y2 - cen2 * s2
        q2 = -T2 + F * R2 + m2 * g * rho2 * c2
        a_th2 = (q2 + rho2 * (s2 * fx2 + c2 * fy2)) / I2
        a_x2 = fx2 / m2 + rho2 * s2 * a_th2
        a_y2 = fy2 / m2 + rho2 * c2 * a_th2
        return np.array([vx1, vy1, w1, vx2, vy2, w2,
                         a_x1, a_y1, a_th1, a_x2, a_y2, a_th2])

    return rhs


def make_events(p, contact):
    """Terminal events that leave the current contact state; returns [(event, new_state)]."""
    sa, ca = math.sin(p["alpha"]), math.cos(p["alpha"])
    R1, R2, b0 = p["R1"], p["R2"], p["b0"]

    def ev_plus(t, yv):  # δ − b0
        return (yv[0] - yv[3]) * sa + (yv[1] - yv[4]) * ca + R1 * yv[2] - R2 * yv[5] - b0

    def ev_minus(t, yv):  # δ + b0
        return (yv[0] - yv[3]) * sa + (yv[1] - yv[4]) * ca + R1 * yv[2] - R2 * yv[5] + b0

    def mk(fun, direction):
        def e(t, yv):
            return fun(t, yv)
        e.terminal = True
        e.direction = direction
        return e

    if contact == DRIVE:
        return [(mk(ev_plus, -1.0), FREE)]
    if contact == BACK:
        return [(mk(ev_minus, +1.0), FREE)]
    return [(mk(ev_plus, +1.0), DRIVE), (mk(ev_minus, -1.0), BACK)]


def stiffness_segments(p, t_end):
    """Constant-stiffness segments [(t_a, t_b, k)] covering [0, t_end] (docs/model.md §4)."""
    Tm, eps = p["Tm"], p["eps"]
    segs = []
    if p["stiffness_override"] is not None:
        return [(0.0, t_end, p["stiffness_override"])]
    n = 0
    while True:
        for piece in (0, 1):
            ta = (n + (0.0 if piece == 0 else eps - 1.0)) * Tm
            tb = (n + (eps - 1.0 if piece == 0 else 1.0)) * Tm
            if ta >= t_end:
                return segs
            segs.append((ta, min(tb, t_end), p["kd"] if piece == 0 else p["ks"]))
        n += 1


# ----------------------------------------------------------------------------------------------
# Driver
# ----------------------------------------------------------------------------------------------
def simulate(p, transient, duration, nper, method, rtol, atol, y0=None, max_events=100000):
    """Integrate 0 … transient+duration; return (t_grid, dte_grid, stats, final state)."""
    Tm = p["Tm"]
    n_out = int(round(duration * nper / Tm))
    t_grid = transient + np.arange(n_out) * Tm / nper
    t_end = transient + duration
    segs = stiffness_segments(p, t_end)
    y = static_state(p) if y0 is None else np.array(y0, dtype=float)
    contact = DRIVE if dte(p, y) > p["b0"] else (BACK if dte(p, y) < -p["b0"] else FREE)
    out = np.empty((12, n_out))
    state = np.empty(n_out, dtype=np.int8)  # contact state the sample was integrated in
    done = 0  # grid samples written so far
    nfev = n_calls = n_events = 0
    min_span = 1e-12 * Tm
    for ta, tb, km in segs:
        t = ta
        while True:
            # grid points of this call: index >= done and t_k < tb (the last segment: t_k <= tb),
            # followed by tb itself (to get the end state) unless tb is a grid point
            hi = int(np.searchsorted(t_grid, tb, side="right" if tb >= t_end else "left"))
            tev = t_grid[done:hi]
            if tev.size == 0 or tev[-1] < tb:
                tev = np.append(tev, tb)
            evs = make_events(p, contact)
            # Out of contact the motion is slow (bearings only) and the solver takes long steps
            # that can jump over a brief excursion back into contact: cap the step at the
            # output spacing there. In contact the mesh stiffness keeps the steps short.
            sol = solve_ivp(make_rhs(p, km, contact), (t, tb), y, method=method, rtol=rtol,
                            atol=atol, t_eval=tev, events=[e for e, _ in evs],
                            max_step=(Tm / nper if contact == FREE else math.inf))
            n_calls += 1
            nfev += sol.nfev
            if sol.status < 0:
                raise RuntimeError(f"solve_ivp failed at t={t}: {sol.message}")
            ts, ys = sol.t, sol.y
            k_in = min(len(ts), hi - done)  # the outputs are a prefix of tev ([] if none)
            if k_in:
                out[:, done:done + k_in] = ys[:, :k_in]
                state[done:done + k_in] = contact
            done += k_in
            if sol.status == 0:
                y = ys[:, -1].copy()
                break
            # terminal event: switch contact state and restart from the located event
            for i, (_, new_state) in enumerate(evs):
                if sol.t_events[i].size:
                    t, y, contact = sol.t_events[i][0], sol.y_events[i][0].copy(), new_state
                    break
            n_events += 1
            if n_events > max_events:
                raise RuntimeError(f"more than {max_events} contact switches (chatter?) by t={t}")
            if tb - t <= min_span:
                break
    assert done == n_out, (done, n_out)
    sa, ca = math.sin(p["alpha"]), math.cos(p["alpha"])
    d = (out[0] - out[3]) * sa + (out[1] - out[4]) * ca + p["R1"] * out[2] - p["R2"] * out[5]
    # solve_ivp sees an event only as a sign change between step ends: a dip across |δ| = b0
    # shorter than one step goes unnoticed. Count grid samples whose δ contradicts the contact
    # state they were integrated in (0 for the paper case).
    b0 = p["b0"]
    bad = ((state == DRIVE) & (d < b0)) | ((state == BACK) & (d > -b0)) | \
          ((state == FREE) & (np.abs(d) > b0))
    stats = dict(nfev=int(nfev), n_segments=len(segs), n_calls=n_calls, n_events=n_events,
                 n_inconsistent=int(np.count_nonzero(bad)))
    return t_grid, d, stats, y


def parse(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rho1", type=float, default=0.0, help="pinion mass eccentricity [m]")
    ap.add_argument("--rho2", type=float, default=0.0, help="gear mass eccentricity [m]")
    ap.add_argument("--beta1-deg", type=float, default=0.0, help="pinion eccentricity phase [deg]")
    ap.add_argument("--beta2-deg", type=float, default=0.0, help="gear eccentricity phase [deg]")
    ap.add_argument("--speed-rpm", type=float, default=3000.0, help="input speed [rpm]")
    ap.add_argument("--torque", type=float, default=50.0, help="input torque T1 [N·m]")
    ap.add_argument("--backlash", type=float, default=5e-5, help="half clearance b0 [m]")
    ap.add_argument("--transient", type=float, default=0.02, help="discarded time [s]")
    ap.add_argument("--duration", type=float, default=0.08, help="kept time [s]")
    ap.add_argument("--samples-per-mesh-period", type=int, default=100)
    ap.add_argument("--method", choices=["DOP853", "RK45"], default="DOP853")
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--atol", type=float, default=None, help="default 1e-4·rtol")
    ap.add_argument("--reference", action="store_true",
                    help="reference accuracy: DOP853, rtol=1e-13, atol=1e-16")
    ap.add_argument("--out", help="write t,dte CSV (%%.17g) of the output grid")
    ap.add_argument("--repeat", type=int, default=1, help="time N repetitions, report the best")
    ap.add_argument("--json", action="store_true", help="print one JSON line of results")
    ap.add_argument("--self-check", action="store_true", help="run the correctness self-checks")
    a = ap.parse_args(argv)
    if a.reference:
        a.method, a.rtol, a.atol = "DOP853", 1e-13, 1e-16
    if a.atol is None:
        a.atol = float(f"{1e-4 * a.rtol:.6g}")
    return a


def self_check(a):
    """The checks described in the module docstring; exits non-zero on failure."""
    ok = True

    def report(name, value, limit):
        nonlocal ok
        good = value <= limit
        ok &= good
        print(f"{'PASS' if good else 'FAIL'} {name}: {value:.3e} (limit {limit:.1e})")

    p = make_params(a)
    p["rho1"] = p["rho2"] = 0.0
    y0 = static_state(p)
    d0 = dte(p, y0)
    report("static DTE = b0 + (T1/R1)/kbar at t=0 [m]",
           abs(d0 - (p["b0"] + p["T1"] / p["R1"] / p["kbar"])), 1e-18)
    pc = dict(p, stiffness_override=p["kbar"])
    _, dc, _, _ = simulate(pc, 0.0, 0.005, 20, "DOP853", 1e-10, 1e-14)
    report("constant k = kbar, rho = 0 stays static: max|DTE - DTE0| [m]",
           float(np.max(np.abs(dc - d0))), 1e-13)
    N = a.samples_per_mesh_period
    _, d10, s10, _ = simulate(p, a.transient, a.duration, N, "DOP853", 1e-10, 1e-14)
    report("rho = 0 periodic in T_m: max|DTE(t+Tm) - DTE(t)| [m]",
           float(np.max(np.abs(d10[N:] - d10[:-N]))), 1e-11)
    _, d12, s12, _ = simulate(p, a.transient, a.duration, N, "DOP853", 1e-12, 1e-16)
    report("rho = 0 DOP853 rtol 1e-12 vs 1e-10: max|dDTE| [m]",
           float(np.max(np.abs(d12 - d10))), 1e-11)
    pe = dict(p, rho1=3e-3)
    _, e10, _, _ = simulate(pe, a.transient, a.duration, N, "DOP853", 1e-10, 1e-14)
    _, e12, _, _ = simulate(pe, a.transient, a.duration, N, "DOP853", 1e-12, 1e-16)
    report("rho1 = 3 mm DOP853 rtol 1e-12 vs 1e-10: max|dDTE| [m]",
           float(np.max(np.abs(e12 - e10))), 1e-11)
    print(f"static DTE {d0:.12g} m; rho=0 DTE min/max {d12.min():.12g} / {d12.max():.12g} m; "
          f"nfev 1e-10: {s10['nfev']}, 1e-12: {s12['nfev']}")
    return 0 if ok else 1


def main(argv=None):
    a = parse(argv)
    if a.self_check:
        return self_check(a)
    p = make_params(a)
    best = math.inf
    for _ in range(max(1, a.repeat)):
        t0 = time.perf_counter()
        t, d, st, _ = simulate(p, a.transient, a.duration, a.samples_per_mesh_period,
                               a.method, a.rtol, a.atol)
        best = min(best, time.perf_counter() - t0)
    if a.out:
        np.savetxt(a.out, np.column_stack([t, d]), fmt="%.17g", delimiter=",",
                   header="t,dte", comments="")
    res = dict(method=a.method, rtol=a.rtol, atol=a.atol, wall_s=best, nfev=st["nfev"],
               n_segments=st["n_segments"], n_events=st["n_events"],
               dte_min=float(d.min()), dte_max=float(d.max()), dte_mean=float(d.mean()),
               n_calls=st["n_calls"], n_samples=int(d.size), contact_ratio=p["eps"],
               n_inconsistent=st["n_inconsistent"])
    if st["n_inconsistent"]:
        print(f"scipy_baseline: warning: {st['n_inconsistent']} samples contradict their contact "
              "state (a backlash crossing inside one step was missed)", file=sys.stderr)
    if a.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:>12} = {v:.12g}" if isinstance(v, float) else f"{k:>12} = {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
