#!/usr/bin/env python3
"""Does an 8th-order method pay on a faulty signal's ring-down? A timing model, not a test.

What sets a faulty signal's step count (README, "One faulty record's signal alone") is the pair's
9.85 kHz mesh mode ringing after each of the 850 stiffness jumps a second. This script isolates
that: one mode, x'' + 2ζω√κ x' + ω²κ x = ω² x0, with ζ = 0.1 and the stiffness factor κ
alternating 1 and 1.35 every 1/850 s, integrated switch to switch (as geardyn lands on every
switch) and sampled at 20 kHz over 0.05 s. It counts SciPy's right-hand-side evaluations of
RK45 (the Dormand–Prince 5(4) tableau geardyn uses) and DOP853 at five tolerances, with the
velocity tolerance atol·ω_m (ω_m = 2π·425/s, the 17/38 pair's mesh frequency at 1500 rpm) as in
geardyn's weights, and the largest sample error against DOP853 at rtol 1e-13.

Run with the environment `bench/scipy_baseline.py` makes (numpy, scipy):

    bench/.venv/bin/python3 bench/ring_down_order.py

Result (2026-12-25, SciPy 1.17.1): at geardyn's default tolerances (rtol 1e-8, atol 1e-12 m)
RK45 takes 1.26 M evaluations a second for an error of 2.6e-13 m. DOP853 reaches that error with
~0.86 M, interpolated between 0.76 M (2.2e-12 m) and 0.92 M (8.6e-14 m): 31 % fewer. But each
DOP853 stage sums about twice as many earlier stages, so it would save perhaps a fifth of the
integration, not the ~40 % that 50 ms for the 1 s signal needs. The gap widens with the accuracy:
at 3.5e-14 m, 1.88 M against ~1.05 M.
"""
import numpy as np
from scipy.integrate import solve_ivp

W = 2 * np.pi * 9850.0  # the mode [rad/s]
W_MESH = 2 * np.pi * 425.0  # the mesh frequency [rad/s]: the velocities' tolerance scale
ZETA = 0.1
X0 = 1.2e-6  # static deflection [m]
PERIOD = 1 / 850.0  # time between stiffness jumps [s]
KAPPA = [1.0, 1.35]
T_END = 0.05
SAMPLES = np.arange(0.0, T_END, 1 / 20000.0)


def rhs(kappa):
    wk2, c = W * W * kappa, 2 * ZETA * W * np.sqrt(kappa)
    return lambda t, y: [y[1], W * W * X0 - c * y[1] - wk2 * y[0]]


def run(method, rtol, atol):
    """Evaluations and the samples of x, integrated switch to switch."""
    y, t, nfev, out, i = np.array([X0, 0.0]), 0.0, 0, [], 0
    while t < T_END - 1e-15:
        t1 = min(t + PERIOD, T_END)
        t_eval = list(SAMPLES[(SAMPLES >= t) & (SAMPLES < t1)]) + [t1]
        s = solve_ivp(rhs(KAPPA[i % 2]), (t, t1), y, method=method, rtol=rtol,
                      atol=[atol, atol * W_MESH], t_eval=t_eval)
        nfev += s.nfev
        out.append(s.y[0][:-1])
        y, t, i = s.y[:, -1], t1, i + 1
    return nfev, np.concatenate(out)


def main():
    _, ref = run("DOP853", 1e-13, 1e-19)
    for method in ["RK45", "DOP853"]:
        for k in range(6, 11):
            rtol, atol = 10.0**-k, 10.0 ** -(k + 4)
            n, x = run(method, rtol, atol)
            err = np.max(np.abs(x - ref))
            print(f"{method:6s} rtol {rtol:.0e} atol {atol:.0e} m: "
                  f"{n / T_END:9.0f} evaluations/s, max error {err:.2e} m")


if __name__ == "__main__":
    main()
