//! Butcher tableaux and stage functions: Dormand–Prince 5(4) with Hairer's 4th-order dense
//! output, and classical RK4 with the cubic Hermite interpolant. The stage vectors, the new
//! state and derivative, the error estimate and the dense coefficients live in [`Stages`],
//! which the stepper owns and reuses from step to step.

use super::HybridSystem;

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

/// The time span of one step attempt: from `t` by `h` to `t_new` (`t_new` is the switch
/// instant itself when the step lands on one, not `t + h` rounded).
#[derive(Debug, Clone, Copy)]
pub(super) struct Span {
    pub(super) t: f64,
    pub(super) h: f64,
    pub(super) t_new: f64,
}

/// Continuous extension of one step: y(θ) = r0 + θ(r1 + (1−θ)(r2 + θ(r3 + (1−θ)r4))).
/// With r4 = 0 this is the cubic Hermite interpolant (used for RK4).
pub(super) struct Dense<const N: usize> {
    pub(super) r: [[f64; N]; 5],
}

impl<const N: usize> Dense<N> {
    #[inline(always)]
    pub(super) fn eval(&self, theta: f64) -> [f64; N] {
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

    /// Writes r0 … r3 from the end points of an accepted step, (y, f) at its start and
    /// (y_new, f_new) at its end; r4 is the scheme's (written by [`Stages::dp5`], zero for RK4).
    #[inline(always)]
    pub(super) fn fill_hermite(
        &mut self,
        y: &[f64; N],
        f: &[f64; N],
        y_new: &[f64; N],
        f_new: &[f64; N],
        h: f64,
    ) {
        self.r[0] = *y;
        for i in 0..N {
            let dy = y_new[i] - y[i];
            let bspl = h * f[i] - dy;
            self.r[1][i] = dy;
            self.r[2][i] = bspl;
            self.r[3][i] = dy - h * f_new[i] - bspl;
        }
    }
}

#[inline(always)]
pub(super) fn combine<const N: usize>(
    y: &[f64; N],
    h: f64,
    terms: &[(f64, &[f64; N])],
) -> [f64; N] {
    let mut out = *y;
    for (a, k) in terms {
        let ha = h * a;
        for i in 0..N {
            out[i] += ha * k[i];
        }
    }
    out
}

/// Work arrays of one step attempt, owned by the stepper and overwritten (never cleared) by
/// every attempt. k1 is the stepper's FSAL derivative and k7 is `f_new`.
pub(super) struct Stages<const N: usize> {
    /// k2 … k6 (Dormand–Prince); k2 … k4 (RK4).
    k: [[f64; N]; 5],
    /// The state at the end of the attempt.
    pub(super) y_new: [f64; N],
    /// The derivative there, in the attempt's mode.
    pub(super) f_new: [f64; N],
    /// The embedded error estimate (Dormand–Prince only).
    pub(super) err: [f64; N],
    /// Dense output of the attempt: r4 written by [`Stages::dp5`], r0 … r3 by
    /// [`Dense::fill_hermite`] once the attempt is accepted.
    pub(super) dense: Dense<N>,
}

impl<const N: usize> Stages<N> {
    pub(super) fn new() -> Self {
        Self {
            k: [[0.0; N]; 5],
            y_new: [0.0; N],
            f_new: [0.0; N],
            err: [0.0; N],
            dense: Dense { r: [[0.0; N]; 5] },
        }
    }

    /// One Dormand–Prince step over `s` from `(y, k1)`: writes `y_new`, `f_new`, `err` and the
    /// dense correction r4.
    #[inline(always)]
    pub(super) fn dp5<S: HybridSystem<N>>(
        &mut self,
        sys: &S,
        y: &[f64; N],
        k1: &[f64; N],
        mode: &S::Mode,
        s: Span,
    ) {
        let (t, h) = (s.t, s.h);
        let [k2, k3, k4, k5, k6] = &mut self.k;
        sys.derivatives(t + C2 * h, &combine(y, h, &[(A21, k1)]), mode, k2);
        let k2: &[f64; N] = k2;
        sys.derivatives(
            t + C3 * h,
            &combine(y, h, &[(A31, k1), (A32, k2)]),
            mode,
            k3,
        );
        let k3: &[f64; N] = k3;
        sys.derivatives(
            t + C4 * h,
            &combine(y, h, &[(A41, k1), (A42, k2), (A43, k3)]),
            mode,
            k4,
        );
        let k4: &[f64; N] = k4;
        sys.derivatives(
            t + C5 * h,
            &combine(y, h, &[(A51, k1), (A52, k2), (A53, k3), (A54, k4)]),
            mode,
            k5,
        );
        let k5: &[f64; N] = k5;
        sys.derivatives(
            s.t_new,
            &combine(
                y,
                h,
                &[(A61, k1), (A62, k2), (A63, k3), (A64, k4), (A65, k5)],
            ),
            mode,
            k6,
        );
        let k6: &[f64; N] = k6;
        self.y_new = combine(
            y,
            h,
            &[(A71, k1), (A73, k3), (A74, k4), (A75, k5), (A76, k6)],
        );
        sys.derivatives(s.t_new, &self.y_new, mode, &mut self.f_new);
        let k7 = &self.f_new;
        let dense5 = &mut self.dense.r[4];
        for i in 0..N {
            self.err[i] =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            dense5[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }

    /// One classical RK4 step over `s` from `(y, k1)`: writes `y_new` and `f_new`.
    #[inline(always)]
    pub(super) fn rk4<S: HybridSystem<N>>(
        &mut self,
        sys: &S,
        y: &[f64; N],
        k1: &[f64; N],
        mode: &S::Mode,
        s: Span,
    ) {
        let (t, h) = (s.t, s.h);
        let [k2, k3, k4, ..] = &mut self.k;
        sys.derivatives(t + 0.5 * h, &combine(y, h, &[(0.5, k1)]), mode, k2);
        let k2: &[f64; N] = k2;
        sys.derivatives(t + 0.5 * h, &combine(y, h, &[(0.5, k2)]), mode, k3);
        let k3: &[f64; N] = k3;
        sys.derivatives(s.t_new, &combine(y, h, &[(1.0, k3)]), mode, k4);
        let k4: &[f64; N] = k4;
        self.y_new = combine(
            y,
            h,
            &[
                (1.0 / 6.0, k1),
                (1.0 / 3.0, k2),
                (1.0 / 3.0, k3),
                (1.0 / 6.0, k4),
            ],
        );
        sys.derivatives(s.t_new, &self.y_new, mode, &mut self.f_new);
    }
}
