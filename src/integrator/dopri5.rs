//! The stepping loop: Dormand–Prince 5(4) (adaptive or fixed step) and classical RK4, with
//! landing on known switch instants and guard-crossing location on the dense output.

use super::{
    EndPoint, Event, HybridSystem, IntegrationError, Method, Observer, Options, Statistics,
    MAX_GUARDS,
};

// Dormand & Prince (1980) coefficients, as in Hairer, Nørsett & Wanner, "Solving ODEs I".
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// PI controller as in Hairer's DOPRI5, with a stronger integral term (β = 0.08 instead of
// DOPRI5's 0.04, the range Hairer & Wanner recommend for step-size stabilisation). On the paper
// case it cuts rejected steps 3-4× (0.8-4 % instead of 3-16 % across rtol 1e-4 … 1e-8) and
// reaches a given DTE error with ~10 % fewer RHS calls (59 k → 53 k at 1e-9 m); at a given rtol
// it takes more steps but is correspondingly ~3× more accurate (bench/results.md).
const SAFETY: f64 = 0.9;
const BETA: f64 = 0.08;
const EXPO1: f64 = 0.2 - BETA * 0.75;
const MAX_GROWTH: f64 = 10.0;
const MAX_SHRINK: f64 = 5.0;
/// ln(1e-4): the floor of the previous error in the PI controller.
const LN_FAC_OLD_MIN: f64 = -9.210340371976184;

/// Interior points (fractions of a step) at which guards are checked for a sign change.
const GUARD_CHECKS: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

/// Finer checks for affine guards whose bound could not rule out a crossing: the guard comes
/// close to zero in this step, so a short grazing excursion is looked for at 1/16 of a step.
const GUARD_CHECKS_FINE: [f64; 16] = [
    0.0625, 0.125, 0.1875, 0.25, 0.3125, 0.375, 0.4375, 0.5, 0.5625, 0.625, 0.6875, 0.75, 0.8125,
    0.875, 0.9375, 1.0,
];

/// Continuous extension of one step: y(θ) = r1 + θ(r2 + (1−θ)(r3 + θ(r4 + (1−θ)r5))).
/// With r5 = 0 this is the cubic Hermite interpolant (used for RK4).
struct Dense<const N: usize> {
    r: [[f64; N]; 5],
}

impl<const N: usize> Dense<N> {
    #[inline]
    fn eval(&self, theta: f64) -> [f64; N] {
        let t1 = 1.0 - theta;
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = self.r[0][i]
                + theta
                    * (self.r[1][i]
                        + t1 * (self.r[2][i] + theta * (self.r[3][i] + t1 * self.r[4][i])));
        }
        out
    }
}

#[inline(always)]
fn combine<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for (a, k) in terms {
        let ha = h * a;
        for i in 0..N {
            out[i] += ha * k[i];
        }
    }
    out
}

/// One Dormand–Prince step: returns (y_new, f_new, error vector, dense correction r5/h).
#[inline(always)]
fn dp5_step<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    k1: &[f64; N],
    mode: &S::Mode,
    h: f64,
    t_new: f64,
) -> ([f64; N], [f64; N], [f64; N], [f64; N]) {
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let mut k5 = [0.0; N];
    let mut k6 = [0.0; N];
    let mut k7 = [0.0; N];
    sys.derivatives(t + C2 * h, &combine(y, h, &[(A21, k1)]), mode, &mut k2);
    sys.derivatives(
        t + C3 * h,
        &combine(y, h, &[(A31, k1), (A32, &k2)]),
        mode,
        &mut k3,
    );
    sys.derivatives(
        t + C4 * h,
        &combine(y, h, &[(A41, k1), (A42, &k2), (A43, &k3)]),
        mode,
        &mut k4,
    );
    sys.derivatives(
        t + C5 * h,
        &combine(y, h, &[(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)]),
        mode,
        &mut k5,
    );
    sys.derivatives(
        t_new,
        &combine(
            y,
            h,
            &[(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
        ),
        mode,
        &mut k6,
    );
    let y_new = combine(
        y,
        h,
        &[(A71, k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)],
    );
    sys.derivatives(t_new, &y_new, mode, &mut k7);
    let mut err = [0.0; N];
    let mut dense5 = [0.0; N];
    for i in 0..N {
        err[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        dense5[i] =
            h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
    }
    (y_new, k7, err, dense5)
}

/// One classical RK4 step: returns (y_new, f_new).
#[inline(always)]
fn rk4_step<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    k1: &[f64; N],
    mode: &S::Mode,
    h: f64,
    t_new: f64,
) -> ([f64; N], [f64; N]) {
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    sys.derivatives(t + 0.5 * h, &combine(y, h, &[(0.5, k1)]), mode, &mut k2);
    sys.derivatives(t + 0.5 * h, &combine(y, h, &[(0.5, &k2)]), mode, &mut k3);
    sys.derivatives(t_new, &combine(y, h, &[(1.0, &k3)]), mode, &mut k4);
    let y_new = combine(
        y,
        h,
        &[
            (1.0 / 6.0, k1),
            (1.0 / 3.0, &k2),
            (1.0 / 3.0, &k3),
            (1.0 / 6.0, &k4),
        ],
    );
    let mut f_new = [0.0; N];
    sys.derivatives(t_new, &y_new, mode, &mut f_new);
    (y_new, f_new)
}

#[inline(always)]
/// RMS of the weighted error over the first `active` components (the rest is zero padding,
/// whose zero tolerance would give 0/0).
fn error_norm<const N: usize>(
    err: &[f64; N],
    y: &[f64; N],
    y_new: &[f64; N],
    rtol: f64,
    atol: &[f64; N],
    active: usize,
) -> f64 {
    let mut sum = 0.0;
    for i in 0..active {
        let sk = atol[i] + rtol * y[i].abs().max(y_new[i].abs());
        let r = err[i] / sk;
        sum += r * r;
    }
    (sum / active as f64).sqrt()
}

/// Hairer's starting-step estimate.
fn initial_step<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    f: &[f64; N],
    mode: &S::Mode,
    rtol: f64,
    atol: &[f64; N],
    max_step: f64,
    stats: &mut Statistics,
) -> f64 {
    let active = sys.active_states().min(N);
    let mut dnf = 0.0;
    let mut dny = 0.0;
    for i in 0..active {
        let sk = atol[i] + rtol * y[i].abs();
        dnf += (f[i] / sk).powi(2);
        dny += (y[i] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(max_step);
    let y1 = combine(y, h, &[(1.0, f)]);
    let mut f1 = [0.0; N];
    sys.derivatives(t + h, &y1, mode, &mut f1);
    stats.rhs_evaluations += 1;
    let mut der2: f64 = 0.0;
    for i in 0..active {
        let sk = atol[i] + rtol * y[i].abs();
        der2 += ((f1[i] - f[i]) / sk).powi(2);
    }
    let der2 = der2.sqrt() / h;
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(0.2)
    };
    (100.0 * h).min(h1).min(max_step)
}

/// Earliest root in `(a, b]` of guard `which`, with `g(a) ≥ 0 > g(b)`, by the Illinois method.
/// Returns the right end of the final bracket: the first point known to be in the new mode.
fn locate_root<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    dense: &Dense<N>,
    t: f64,
    h: f64,
    mode: &S::Mode,
    which: usize,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
) -> f64 {
    let resolution = 4.0 * f64::EPSILON * t.abs().max((t + h).abs()).max(f64::MIN_POSITIVE) / h;
    let mut guards = [0.0; MAX_GUARDS];
    let mut side = 0i8;
    for _ in 0..200 {
        if b - a <= resolution {
            break;
        }
        let mut c = (a * fb - b * fa) / (fb - fa);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let y = dense.eval(c);
        sys.guards(t + c * h, &y, mode, &mut guards);
        let fc = guards[which];
        if fc < 0.0 {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    b
}

/// For guards affine in (t, y): true when no guard can reach zero inside the step. On the dense
/// output y(θ) = r0 + θ(r1 + (1−θ)(r2 + θ(r3 + (1−θ)r4))) an affine guard is
/// g(θ) = g(0) + θ·(g(1) − g(0)) + θ(1−θ)(d2 + θ(d3 + (1−θ)d4)) with d_i = g(t, r_i) − g(t, 0), so
/// it stays above min(g(0), g(1)) − ¼(|d2| + |d3| + |d4|) on the whole step.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn no_crossing_possible<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    dense: &Dense<N>,
    t: f64,
    t_new: f64,
    y_new: &[f64; N],
    mode: &S::Mode,
    g_start: &[f64; MAX_GUARDS],
    n_guards: usize,
) -> bool {
    let mut g_end = [0.0; MAX_GUARDS];
    let mut g_zero = [0.0; MAX_GUARDS];
    let mut g_r = [[0.0; MAX_GUARDS]; 3];
    sys.guards(t_new, y_new, mode, &mut g_end);
    sys.guards(t, &[0.0; N], mode, &mut g_zero);
    for (k, g) in g_r.iter_mut().enumerate() {
        sys.guards(t, &dense.r[k + 2], mode, g);
    }
    (0..n_guards).all(|j| {
        let bound = 0.25
            * ((g_r[0][j] - g_zero[j]).abs()
                + (g_r[1][j] - g_zero[j]).abs()
                + (g_r[2][j] - g_zero[j]).abs());
        g_start[j].min(g_end[j]) > bound
    })
}

#[inline(always)]
fn is_finite<const N: usize>(y: &[f64; N]) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// [`drive`] compiled with AVX2 enabled: the state-vector arithmetic of the stages, the error
/// estimate and the dense output (12 lanes = three 4-wide vectors) runs at twice the SSE2 width.
/// No fused multiply–add is enabled, so the results are bit-identical to [`drive`].
///
/// # Safety
/// The CPU must support AVX2 (`is_x86_feature_detected!("avx2")`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn drive_avx2<S, O, const N: usize>(
    sys: &S,
    options: &Options,
    t0: f64,
    y0: [f64; N],
    mode0: S::Mode,
    t_end: f64,
    observer: &mut O,
    stats: &mut Statistics,
) -> Result<EndPoint<N, S::Mode>, IntegrationError>
where
    S: HybridSystem<N>,
    O: Observer<N, S::Mode>,
{
    drive(sys, options, t0, y0, mode0, t_end, observer, stats)
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn drive<S, O, const N: usize>(
    sys: &S,
    options: &Options,
    t0: f64,
    y0: [f64; N],
    mode0: S::Mode,
    t_end: f64,
    observer: &mut O,
    stats: &mut Statistics,
) -> Result<EndPoint<N, S::Mode>, IntegrationError>
where
    S: HybridSystem<N>,
    O: Observer<N, S::Mode>,
{
    let mut t = t0;
    let mut y = y0;
    let mut mode = mode0;
    let mut f = [0.0; N];
    sys.derivatives(t, &y, &mode, &mut f);
    stats.rhs_evaluations += 1;
    if !is_finite(&y) || !is_finite(&f) {
        return Err(IntegrationError::NonFiniteState { time: t });
    }
    while observer.next_sample_time() <= t {
        let ts = observer.next_sample_time();
        observer.sample(ts, &y, &mode);
    }

    let max_step = options.max_step.min(t_end - t0).max(f64::MIN_POSITIVE);
    let active = sys.active_states().min(N);
    let (adaptive, rtol, atol) = match options.method {
        Method::Dopri5 { rtol, atol } => (true, rtol, sys.absolute_tolerance(atol)),
        _ => (false, 0.0, [0.0; N]),
    };
    let use_rk4 = matches!(options.method, Method::Rk4 { .. });
    let mut h = match options.method {
        Method::Dopri5 { .. } => match options.first_step {
            Some(h) => h.min(max_step),
            None => initial_step(sys, t, &y, &f, &mode, rtol, &atol, max_step, stats),
        },
        Method::Dopri5Fixed { h } | Method::Rk4 { h } => h,
    };
    let nominal_h = h;
    // ln of the previous accepted step's error (floored at 1e-4), for the PI controller: the
    // factor err^EXPO1 / err_old^BETA is formed as one exp of a difference of logarithms.
    let mut ln_fac_old: f64 = (1e-4f64).ln();
    let mut last_rejected = false;
    let mut steps: u64 = 0;
    let mut guards = [0.0; MAX_GUARDS];
    let mut guards_check = [0.0; MAX_GUARDS];

    while t < t_end {
        steps += 1;
        if steps > options.max_steps {
            return Err(IntegrationError::TooManySteps {
                time: t,
                max_steps: options.max_steps,
            });
        }
        // A guard already negative at a step start (a mode handed in that does not fit the
        // state) switches the mode at once.
        let n_guards = sys.guards(t, &y, &mode, &mut guards);
        if let Some(which) = (0..n_guards).find(|&i| guards[i] < 0.0) {
            mode = sys.mode_after_guard(which, t, &y, &mode);
            sys.derivatives(t, &y, &mode, &mut f);
            stats.rhs_evaluations += 1;
            continue;
        }

        let mode_end = sys.mode_end_time(&mode);
        let stop = mode_end.min(t_end);
        let proposal = h;
        let mut h_try = h.min(max_step);
        let landing = t + h_try >= stop;
        if landing {
            h_try = stop - t;
        } else if adaptive && t + 1.5 * h_try > stop {
            // Split what is left into two equal steps rather than leave a sliver.
            h_try = 0.5 * (stop - t);
        }
        let t_new = if landing { stop } else { t + h_try };
        if h_try <= 4.0 * f64::EPSILON * t.abs().max(f64::MIN_POSITIVE) {
            if landing {
                // Already on the switch (within rounding): take it without a step.
                t = stop;
                if stop == mode_end {
                    mode = sys.mode_after_end(t, &y, &mode);
                    sys.derivatives(t, &y, &mode, &mut f);
                    stats.rhs_evaluations += 1;
                    stats.switches_landed += 1;
                }
                continue;
            }
            return Err(IntegrationError::StepSizeTooSmall {
                time: t,
                step: h_try,
            });
        }

        let (y_new, f_new, dense5, err) = if use_rk4 {
            let (y_new, f_new) = rk4_step(sys, t, &y, &f, &mode, h_try, t_new);
            stats.rhs_evaluations += 4;
            (y_new, f_new, [0.0; N], 0.0)
        } else {
            let (y_new, f_new, e, d) = dp5_step(sys, t, &y, &f, &mode, h_try, t_new);
            stats.rhs_evaluations += 6;
            let err = if adaptive {
                error_norm(&e, &y, &y_new, rtol, &atol, active)
            } else {
                0.0
            };
            (y_new, f_new, d, err)
        };

        let finite = is_finite(&y_new) && err.is_finite();
        if adaptive && (!finite || err > 1.0) {
            stats.rejected_steps += 1;
            h = if finite {
                h_try / MAX_SHRINK.min(err.powf(EXPO1) / SAFETY)
            } else {
                h_try * 0.1
            };
            last_rejected = true;
            continue;
        }
        if !finite {
            return Err(IntegrationError::NonFiniteState { time: t_new });
        }
        stats.accepted_steps += 1;

        // Next step size.
        let h_next = if adaptive {
            let ln_err = err.ln();
            let fac = ((EXPO1 * ln_err - BETA * ln_fac_old).exp() / SAFETY)
                .clamp(1.0 / MAX_GROWTH, MAX_SHRINK);
            let mut h_next = h_try / fac;
            ln_fac_old = ln_err.max(LN_FAC_OLD_MIN);
            if last_rejected {
                h_next = h_next.min(h_try);
            }
            last_rejected = false;
            if landing && h_try < proposal {
                // The step was shortened to land on a switch: the full step proposed before
                // stays acceptable, so do not let the short one shrink the next.
                h_next = h_next.max(proposal);
            }
            h_next
        } else {
            nominal_h
        };

        let mut r = [[0.0; N]; 5];
        r[0] = y;
        for i in 0..N {
            let dy = y_new[i] - y[i];
            let bspl = h_try * f[i] - dy;
            r[1][i] = dy;
            r[2][i] = bspl;
            r[3][i] = dy - h_try * f_new[i] - bspl;
        }
        r[4] = dense5;
        let dense = Dense { r };

        // Guard crossings on the dense output.
        let mut crossing: Option<(usize, f64)> = None;
        let affine = sys.guards_are_affine(&mode);
        if n_guards > 0
            && !(affine
                && no_crossing_possible(sys, &dense, t, t_new, &y_new, &mode, &guards, n_guards))
        {
            let checks: &[f64] = if affine {
                &GUARD_CHECKS_FINE
            } else {
                &GUARD_CHECKS
            };
            let mut theta_prev = 0.0;
            let mut g_prev = guards;
            for &theta in checks {
                let (tc, yc) = if theta == 1.0 {
                    (t_new, y_new)
                } else {
                    (t + theta * h_try, dense.eval(theta))
                };
                sys.guards(tc, &yc, &mode, &mut guards_check);
                let mut best: Option<(usize, f64)> = None;
                for which in 0..n_guards {
                    if guards_check[which] < 0.0 {
                        let root = locate_root(
                            sys,
                            &dense,
                            t,
                            h_try,
                            &mode,
                            which,
                            (theta_prev, g_prev[which]),
                            (theta, guards_check[which]),
                        );
                        if best.is_none_or(|(_, b)| root < b) {
                            best = Some((which, root));
                        }
                    }
                }
                if best.is_some() {
                    crossing = best;
                    break;
                }
                theta_prev = theta;
                g_prev = guards_check;
            }
        }

        match crossing {
            Some((which, theta)) => {
                let (t_ev, y_ev) = if theta >= 1.0 {
                    (t_new, y_new)
                } else {
                    (t + theta * h_try, dense.eval(theta))
                };
                while observer.next_sample_time() <= t_ev {
                    let ts = observer.next_sample_time();
                    let ys = if ts >= t_ev {
                        y_ev
                    } else {
                        dense.eval((ts - t) / h_try)
                    };
                    observer.sample(ts, &ys, &mode);
                }
                let new_mode = sys.mode_after_guard(which, t_ev, &y_ev, &mode);
                observer.event(
                    &Event {
                        time: t_ev,
                        state: y_ev,
                        guard: which,
                    },
                    &mode,
                    &new_mode,
                );
                stats.events_located += 1;
                t = t_ev;
                y = y_ev;
                mode = new_mode;
                sys.derivatives(t, &y, &mode, &mut f);
                stats.rhs_evaluations += 1;
                h = if adaptive { h_next } else { nominal_h };
            }
            None => {
                while observer.next_sample_time() <= t_new {
                    let ts = observer.next_sample_time();
                    let ys = if ts >= t_new {
                        y_new
                    } else {
                        dense.eval((ts - t) / h_try)
                    };
                    observer.sample(ts, &ys, &mode);
                }
                t = t_new;
                y = y_new;
                f = f_new;
                if landing && stop == mode_end {
                    mode = sys.mode_after_end(t, &y, &mode);
                    sys.derivatives(t, &y, &mode, &mut f);
                    stats.rhs_evaluations += 1;
                    stats.switches_landed += 1;
                }
                h = h_next;
            }
        }
    }
    Ok(EndPoint {
        time: t,
        state: y,
        mode,
        next_step: h,
    })
}
