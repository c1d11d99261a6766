//! Guard crossings inside an accepted step: the crossing-free bound for affine guards, the
//! interior sign checks on the dense output, and root location by the Illinois method.
//!
//! Every guard buffer is a `[f64; MAX_GUARDS]` in [`GuardScratch`], owned by the stepper and
//! reused: `HybridSystem::guards` writes the first `n` entries, and only those are read. Nothing
//! here clears or copies a whole buffer, so the cost scales with the guards a mode has, not
//! with [`MAX_GUARDS`].

use super::tableau::{Dense, Span, Stages};
use super::{HybridSystem, MAX_GUARDS};

/// Interior points (fractions of a step) at which guards are checked for a sign change.
const GUARD_CHECKS: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

/// Finer checks for affine guards whose bound could not rule out a crossing: the guard comes
/// close to zero in this step, so a short grazing excursion is looked for at 1/16 of a step.
const GUARD_CHECKS_FINE: [f64; 16] = [
    0.0625, 0.125, 0.1875, 0.25, 0.3125, 0.375, 0.4375, 0.5, 0.5625, 0.625, 0.6875, 0.75, 0.8125,
    0.875, 0.9375, 1.0,
];

/// The guard values of one step, allocated once per integration.
pub(super) struct GuardScratch {
    /// At the step start (written by the stepper); the interior checks reuse it afterwards.
    pub(super) start: [f64; MAX_GUARDS],
    /// The other buffer of the interior checks: they alternate between `start` and this one,
    /// one holding the current point and the other the previous.
    check: [f64; MAX_GUARDS],
    /// Evaluations inside the Illinois iteration.
    root: [f64; MAX_GUARDS],
    /// The affine bound: at the step end, at the zero state and at r2, r3, r4.
    end: [f64; MAX_GUARDS],
    zero: [f64; MAX_GUARDS],
    r: [[f64; MAX_GUARDS]; 3],
}

impl GuardScratch {
    pub(super) fn new() -> Self {
        Self {
            start: [0.0; MAX_GUARDS],
            check: [0.0; MAX_GUARDS],
            root: [0.0; MAX_GUARDS],
            end: [0.0; MAX_GUARDS],
            zero: [0.0; MAX_GUARDS],
            r: [[0.0; MAX_GUARDS]; 3],
        }
    }

    /// For guards affine in (t, y): true when none of the first `n` guards can reach zero
    /// inside the step. On the dense output y(θ) = r0 + θ(r1 + (1−θ)(r2 + θ(r3 + (1−θ)r4))) an
    /// affine guard is g(θ) = g(0) + θ·(g(1) − g(0)) + θ(1−θ)(d2 + θ(d3 + (1−θ)d4)) with
    /// d_i = g(t, r_i) − g(t, 0), so it stays above min(g(0), g(1)) − ¼(|d2| + |d3| + |d4|) on the
    /// whole step. `start` must hold the guards at the step start.
    #[inline(always)]
    pub(super) fn no_crossing_possible<S: HybridSystem<N>, const N: usize>(
        &mut self,
        sys: &S,
        st: &Stages<N>,
        span: Span,
        mode: &S::Mode,
        n: usize,
    ) -> bool {
        sys.guards(span.t_new, &st.y_new, mode, &mut self.end);
        sys.guards(span.t, &[0.0; N], mode, &mut self.zero);
        for (k, g) in self.r.iter_mut().enumerate() {
            sys.guards(span.t, &st.dense.r[k + 2], mode, g);
        }
        (0..n).all(|j| {
            let bound = 0.25
                * ((self.r[0][j] - self.zero[j]).abs()
                    + (self.r[1][j] - self.zero[j]).abs()
                    + (self.r[2][j] - self.zero[j]).abs());
            self.start[j].min(self.end[j]) > bound
        })
    }

    /// The earliest crossing of the first `n` guards in the step, as (guard, θ): the guards are
    /// checked for a sign change at 16 points (`fine`, for affine guards the bound could not
    /// clear) or 4, and the earliest root in the first interval with a change is located.
    /// `start` must hold the guards at the step start; it is overwritten.
    #[inline(always)]
    pub(super) fn find_crossing<S: HybridSystem<N>, const N: usize>(
        &mut self,
        sys: &S,
        st: &Stages<N>,
        span: Span,
        mode: &S::Mode,
        n: usize,
        fine: bool,
    ) -> Option<(usize, f64)> {
        let checks: &[f64] = if fine {
            &GUARD_CHECKS_FINE
        } else {
            &GUARD_CHECKS
        };
        let Self {
            start,
            check,
            root: buf,
            ..
        } = self;
        // The previous point starts as the step start; the buffers swap roles after each
        // check (swapping the references, not the values).
        let (mut before, mut now) = (start, check);
        let mut theta_prev = 0.0;
        for &theta in checks {
            if theta == 1.0 {
                sys.guards(span.t_new, &st.y_new, mode, now);
            } else {
                let yc = st.dense.eval(theta);
                sys.guards(span.t + theta * span.h, &yc, mode, now);
            }
            let mut best: Option<(usize, f64)> = None;
            for which in 0..n {
                if now[which] < 0.0 {
                    let bracket = ((theta_prev, before[which]), (theta, now[which]));
                    let root = locate_root(sys, &st.dense, span, mode, which, bracket, buf);
                    if best.is_none_or(|(_, b)| root < b) {
                        best = Some((which, root));
                    }
                }
            }
            if best.is_some() {
                return best;
            }
            theta_prev = theta;
            std::mem::swap(&mut before, &mut now);
        }
        None
    }
}

/// Earliest root in `(a, b]` of guard `which`, with `g(a) ≥ 0 > g(b)`, by the Illinois method
/// on the dense output (`buf` receives the guard evaluations). Returns the right end of the
/// final bracket: the first point known to be in the new mode.
///
/// Not inlined: it runs only in the rare check interval with a sign change, and inlined into
/// the check loop it made the compiler reload the dense coefficients on every check.
#[inline(never)]
fn locate_root<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    dense: &Dense<N>,
    span: Span,
    mode: &S::Mode,
    which: usize,
    ((mut a, mut fa), (mut b, mut fb)): ((f64, f64), (f64, f64)),
    buf: &mut [f64; MAX_GUARDS],
) -> f64 {
    let (t, h) = (span.t, span.h);
    let resolution = 4.0 * f64::EPSILON * t.abs().max((t + h).abs()).max(f64::MIN_POSITIVE) / h;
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
        sys.guards(t + c * h, &y, mode, buf);
        let fc = buf[which];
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
