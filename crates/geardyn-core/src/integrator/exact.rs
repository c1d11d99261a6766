//! Exact propagation between switches, for systems whose vector field is linear in every mode.
//!
//! In a drivetrain of concentric gears on bearings whose meshes have a constant or
//! rectangular-wave stiffness driven by time (the paper's pair at ρ = 0), the right-hand side in
//! a mode (contact state × stiffness level) is `f(t, y) = A·y + b` with A and b constant. Its
//! flow over any interval τ is then known exactly: with the augmented state `z = (y, 1)` and
//! `M = [[A, b], [0, 0]]`, `z(t + τ) = exp(M·τ)·z(t)`. [`Method::Exact`](super::Method::Exact)
//! steps from stop to stop — an output sample, a known switch instant, the end — with these
//! propagators, so its error is that of the matrix exponential (a few ulps per interval), not a
//! truncation error, and its cost does not depend on how fast the mesh mode rings.
//!
//! * **Which systems.** [`HybridSystem::linear_key`] says whether a mode is linear and names
//!   its field: modes with the same key share A and b. A and b are read off the system's own
//!   right-hand side (n + 1 evaluations: at y = 0 and at each unit vector), so the mechanics
//!   stay in one place, and the first state the field is used at is checked against them (the
//!   integration stops with [`IntegrationError::NotLinear`] if `f` is not `A·y + b` there).
//! * **Balancing.** The field is held in the coordinates `z_i = y_i / s_i` with `s_i` the
//!   absolute-tolerance weights ([`HybridSystem::absolute_tolerance`] at 1): displacements in
//!   metres, angles as arc lengths, velocities at the mesh frequency. Without it a stiffness
//!   entry k/m ~ 1e9 s⁻² beside the unit entries of the kinematic rows would make the norm
//!   that sets the exponential's scaling a thousand times the field's fastest frequency.
//! * **Propagators.** `exp(M·τ)` comes from nalgebra's Padé scaling and squaring (one 13 × 13
//!   exponential for the pair) and is kept per field and τ: the output grid's spacing and the
//!   stretches between a switch and the neighbouring samples repeat every mesh period, so a run
//!   computes a handful. Intervals τ within a few ulps of the run's time of a kept one reuse it
//!   (the difference is the rounding of the times themselves). An interval that repeats nowhere
//!   (after a located crossing, inside the root search) is propagated by the Taylor series of
//!   `exp(M·τ)·z` applied to the vector, in sub-steps of norm ≤ ½.
//! * **Guards.** Intervals are at most `1/ρ(A)` long (ρ the spectral radius: about one radian
//!   of the fastest mode; longer stops are cut into equal chunks). Each mode's guards are read
//!   off as affine functions of z, with their rates along the field (`GuardLines`), so every
//!   interval first gets a bound from its end values and rates: on the cubic Hermite
//!   interpolant of the guard, g ≥ min(g0, g1) − (4/27)·τ·(|ġ0| + |ġ1|), and the interval is
//!   clear when min(g0, g1) exceeds ¼·τ·(|ġ0| + |ġ1|). Where it is not, the Hermite interpolant
//!   of the state gets the affine bound and the 16 interior checks of the Dormand–Prince
//!   stepper (`events.rs`), and a crossing found there is refined on the exact flow by a
//!   safeguarded Newton iteration (the guards are affine in y and do not depend on t for these
//!   systems, so ġ = g(ẏ) − g(0)). The Hermite interpolant is within (ρτ)⁴/384 ≈ 0.3 % of the
//!   swing of the fastest mode of the exact path; a grazing excursion past a guard shallower
//!   than that can be missed.
//!
//! Why hand-written: no Rust ODE crate offers exponential propagation of a switched affine
//! system with events; nalgebra supplies the matrix exponential and the eigenvalues.

use nalgebra::DMatrix;

use super::events::GuardScratch;
use super::stepper::is_finite;
use super::tableau::{Span, Stages};
use super::{
    EndPoint, Event, HybridSystem, IntegrationError, Observer, Options, Statistics, MAX_GUARDS,
};

/// Most propagators kept per field; further intervals are propagated without keeping them.
const MAX_KEPT: usize = 64;

/// One mode's linear field in balanced coordinates `z_i = y_i / scale_i` and the constant
/// `z_n = aug`, with the propagators computed for it.
struct Field<const N: usize> {
    key: u64,
    /// The coordinate scales (tolerance weight × power-of-two balancing factor).
    scale: [f64; N],
    /// Their inverses.
    inverse: [f64; N],
    /// The value of the constant coordinate.
    aug: f64,
    /// M = [[A, b/aug], [0, 0]] in these coordinates, (n + 1) × (n + 1).
    m: DMatrix<f64>,
    /// The first n rows of M by columns (n + 1 of them), for the Taylor series.
    columns: Vec<[f64; N]>,
    /// ‖M‖₁, for the Taylor sub-steps.
    norm: f64,
    /// Longest interval propagated at once [s]: 1/ρ(A).
    chunk: f64,
    /// Kept propagators: τ and the columns of the first n rows of exp(M·τ) (n + 1 columns,
    /// each an array of the state's size, so that the product vectorises).
    kept: Vec<(f64, Vec<[f64; N]>)>,
    /// Whether the field has been checked against the right-hand side at a state.
    checked: bool,
    /// The mode's guards as affine functions of z, and their rates along the field.
    lines: GuardLines<N>,
}

/// The guards of a mode whose guards are affine in y: g_k = C_k·z + c_k and, along the field,
/// ġ_k = D_k·z + d_k (D_k = C_k·A, d_k = C_k·b in z's coordinates).
struct GuardLines<const N: usize> {
    c: Vec<([f64; N], f64)>,
    d: Vec<([f64; N], f64)>,
}

impl<const N: usize> GuardLines<N> {
    /// True when no guard can come near zero in an interval of length `tau` from `z0` to
    /// `z1`: on the cubic Hermite interpolant of g between the end values and rates, g ≥
    /// min(g0, g1) − (4/27)·τ·(|ġ0| + |ġ1|); the test asks for min(g0, g1) > ¼·τ·(|ġ0| + |ġ1|),
    /// a margin of 70 % over that bound for the interpolant's distance from the exact path.
    fn clear(&self, z0: &[f64; N], z1: &[f64; N], tau: f64) -> bool {
        let dot = |row: &[f64; N], z: &[f64; N]| -> f64 {
            let mut acc = [0.0; 4];
            for (i, (a, b)) in row.iter().zip(z).enumerate() {
                acc[i % 4] += a * b;
            }
            (acc[0] + acc[1]) + (acc[2] + acc[3])
        };
        self.c.iter().zip(&self.d).all(|((c, c0), (d, d0))| {
            let (g0, g1) = (dot(c, z0) + c0, dot(c, z1) + c0);
            let (r0, r1) = (dot(d, z0) + d0, dot(d, z1) + d0);
            g0.min(g1) > 0.25 * tau * (r0.abs() + r1.abs())
        })
    }
}

impl<const N: usize> Field<N> {
    /// The coordinates of the state `y` (its first n components).
    fn coordinates(&self, y: &[f64; N], n: usize) -> [f64; N] {
        let mut z = [0.0; N];
        for i in 0..n {
            z[i] = y[i] * self.inverse[i];
        }
        z
    }

    /// The state of coordinates `z`, with the inactive components of `like`.
    fn state_of(&self, z: &[f64; N], like: &[f64; N], n: usize) -> [f64; N] {
        let mut y = *like;
        for i in 0..n {
            y[i] = z[i] * self.scale[i];
        }
        y
    }
}

/// The integration state of the exact method.
struct Exact<'a, S: HybridSystem<N>, const N: usize> {
    system: &'a S,
    t_end: f64,
    max_steps: u64,
    /// Active states n.
    n: usize,
    /// The absolute-tolerance weights s_i, the first scale of every field's coordinates.
    weights: [f64; N],
    t: f64,
    y: [f64; N],
    mode: S::Mode,
    /// Index of the current mode's field in `fields`.
    field: usize,
    fields: Vec<Field<N>>,
    last_tau: f64,
    /// The current interval does not repeat (it starts at a located crossing or the start):
    /// its propagator is not kept.
    irregular: bool,
    steps: u64,
    stats: Statistics,
    stages: Stages<N>,
    guards: GuardScratch,
    buf: [f64; MAX_GUARDS],
}

/// Integrates with [`super::Method::Exact`]: as [`super::integrate`].
#[allow(clippy::too_many_arguments)]
pub(super) fn drive<S, O, const N: usize>(
    system: &S,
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
    let mut exact = Exact::new(system, options, t0, y0, mode0, t_end)?;
    while observer.next_sample_time() <= t0 {
        let ts = observer.next_sample_time();
        observer.sample(ts, &y0, &mode0);
    }
    let finished = loop {
        match exact.step(observer) {
            Ok(true) => break Ok(()),
            Ok(false) => {}
            Err(e) => break Err(e),
        }
    };
    stats.add(&exact.stats);
    finished.map(|()| EndPoint {
        time: exact.t,
        state: exact.y,
        mode: exact.mode,
        next_step: exact.last_tau,
    })
}

impl<'a, S: HybridSystem<N>, const N: usize> Exact<'a, S, N> {
    fn new(
        system: &'a S,
        options: &Options,
        t0: f64,
        y0: [f64; N],
        mode0: S::Mode,
        t_end: f64,
    ) -> Result<Self, IntegrationError> {
        let mut f = [0.0; N];
        system.derivatives(t0, &y0, &mode0, &mut f);
        if !is_finite(&y0) || !is_finite(&f) {
            return Err(IntegrationError::NonFiniteState { time: t0 });
        }
        let n = system.active_states().min(N);
        let weights = system.absolute_tolerance(1.0);
        let mut exact = Exact {
            system,
            t_end,
            max_steps: options.max_steps,
            n,
            weights,
            t: t0,
            y: y0,
            mode: mode0,
            field: 0,
            fields: Vec::new(),
            last_tau: 0.0,
            irregular: false,
            steps: 0,
            stats: Statistics {
                rhs_evaluations: 1,
                ..Statistics::default()
            },
            stages: Stages::new(),
            guards: GuardScratch::new(),
            buf: [0.0; MAX_GUARDS],
        };
        exact.enter_mode()?;
        Ok(exact)
    }

    /// Finds (or builds) the field of the current mode and checks it at the current state.
    fn enter_mode(&mut self) -> Result<(), IntegrationError> {
        let key = self
            .system
            .linear_key(&self.mode)
            .ok_or(IntegrationError::NotLinear { time: self.t })?;
        self.field = match self.fields.iter().position(|fl| fl.key == key) {
            Some(i) => i,
            None => {
                let field = self.build_field(key);
                self.fields.push(field);
                self.fields.len() - 1
            }
        };
        if !self.fields[self.field].checked {
            self.check_field()?;
            self.fields[self.field].checked = true;
        }
        Ok(())
    }

    /// Reads A and b of the current mode off the right-hand side and balances them.
    fn build_field(&mut self, key: u64) -> Field<N> {
        let (n, w, t) = (self.n, self.weights, self.t);
        let sys = self.system;
        let mut b = [0.0; N];
        sys.derivatives(t, &[0.0; N], &self.mode, &mut b);
        let mut a = DMatrix::<f64>::zeros(n, n);
        let (mut unit, mut col) = ([0.0; N], [0.0; N]);
        for j in 0..n {
            unit[j] = w[j];
            sys.derivatives(t, &unit, &self.mode, &mut col);
            unit[j] = 0.0;
            for i in 0..n {
                a[(i, j)] = (col[i] - b[i]) / w[i];
            }
        }
        self.stats.rhs_evaluations += n as u64 + 1;
        let d = balance(&mut a);
        let mut scale = [1.0; N];
        for i in 0..n {
            scale[i] = w[i] * d[i];
        }
        let norm_a = column_norm(&a);
        let b_sum: f64 = (0..n).map(|i| (b[i] / scale[i]).abs()).sum();
        let aug = if norm_a > 0.0 && b_sum > norm_a {
            (b_sum / norm_a).log2().round().exp2()
        } else {
            1.0
        };
        let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&a);
        for i in 0..n {
            m[(i, n)] = b[i] / scale[i] / aug;
        }
        let radius = a
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        let lines = self.guard_lines(&scale, &m, aug);
        let norm = column_norm(&m);
        let chunk = if radius > 0.0 && radius.is_finite() {
            1.0 / radius
        } else if norm > 0.0 {
            1.0 / norm
        } else {
            f64::INFINITY
        };
        let columns = columns_of(&m);
        let mut inverse = [1.0; N];
        for i in 0..n {
            inverse[i] = 1.0 / scale[i];
        }
        Field {
            key,
            scale,
            inverse,
            aug,
            m,
            columns,
            norm,
            chunk,
            kept: Vec::new(),
            checked: false,
            lines,
        }
    }

    /// The current mode's guards as affine functions of the coordinates of `scale`, and their
    /// rates along the field M (with the constant coordinate `aug`).
    fn guard_lines(&mut self, scale: &[f64; N], m: &DMatrix<f64>, aug: f64) -> GuardLines<N> {
        let (n, t, sys) = (self.n, self.t, self.system);
        let (mut zero, mut at) = ([0.0; MAX_GUARDS], [0.0; MAX_GUARDS]);
        let count = sys.guards(t, &[0.0; N], &self.mode, &mut zero);
        let mut c = vec![([0.0; N], 0.0); count];
        let mut unit = [0.0; N];
        for j in 0..n {
            unit[j] = scale[j];
            sys.guards(t, &unit, &self.mode, &mut at);
            unit[j] = 0.0;
            for (k, row) in c.iter_mut().enumerate() {
                row.0[j] = at[k] - zero[k];
            }
        }
        for (k, row) in c.iter_mut().enumerate() {
            row.1 = zero[k];
        }
        let d = c
            .iter()
            .map(|(row, _)| {
                let mut out = [0.0; N];
                for (j, o) in out.iter_mut().enumerate().take(n) {
                    *o = (0..n).map(|i| row[i] * m[(i, j)]).sum();
                }
                let constant = (0..n).map(|i| row[i] * m[(i, n)]).sum::<f64>() * aug;
                (out, constant)
            })
            .collect();
        GuardLines { c, d }
    }

    /// Checks that the right-hand side is A·y + b of the current field at the current state
    /// and at a second time, to rounding.
    fn check_field(&mut self) -> Result<(), IntegrationError> {
        let n = self.n;
        let mut probe = [0.0; N];
        let t_probe = self.t + 0.37 * self.fields[self.field].chunk.min(1.0);
        self.system
            .derivatives(t_probe, &self.y, &self.mode, &mut probe);
        self.stats.rhs_evaluations += 1;
        let fl = &self.fields[self.field];
        let z = fl.coordinates(&self.y, n);
        for i in 0..n {
            let mut lin = fl.m[(i, n)] * fl.aug;
            let mut size = lin.abs();
            for j in 0..n {
                lin += fl.m[(i, j)] * z[j];
                size += (fl.m[(i, j)] * z[j]).abs();
            }
            let other = probe[i] / fl.scale[i];
            if !((other - lin).abs() <= 1e-9 * size + f64::MIN_POSITIVE) {
                return Err(IntegrationError::NotLinear { time: self.t });
            }
        }
        Ok(())
    }

    /// The kept propagator of the current field for an interval within rounding of `tau`,
    /// computing (and keeping) it when there is none; `None` when none is kept and no more
    /// can be.
    fn propagator(&mut self, tau: f64) -> Option<usize> {
        let tol = 16.0 * f64::EPSILON * self.t.abs().max(self.t_end.abs());
        let fl = &mut self.fields[self.field];
        if let Some(i) = fl.kept.iter().position(|(k, _)| (k - tau).abs() <= tol) {
            return Some(i);
        }
        if fl.kept.len() >= MAX_KEPT {
            return None;
        }
        fl.kept.push((tau, columns_of(&(&fl.m * tau).exp())));
        Some(fl.kept.len() - 1)
    }

    /// The exact state a time `tau` after the current point (by a kept propagator when
    /// `keep`, else by the Taylor series).
    fn advanced(&mut self, tau: f64, keep: bool) -> [f64; N] {
        self.advanced_with_coordinates(tau, keep).0
    }

    /// [`Self::advanced`], with the coordinates of the current and the new state.
    fn advanced_with_coordinates(
        &mut self,
        tau: f64,
        keep: bool,
    ) -> ([f64; N], [f64; N], [f64; N]) {
        let n = self.n;
        let slot = if keep { self.propagator(tau) } else { None };
        let fl = &self.fields[self.field];
        let z = fl.coordinates(&self.y, n);
        let mut out = [0.0; N];
        match slot {
            Some(k) => {
                let (constant, columns) = fl.kept[k].1.split_last().expect("n + 1 columns");
                for (o, c) in out.iter_mut().zip(constant) {
                    *o = c * fl.aug;
                }
                for (col, zj) in columns.iter().zip(&z) {
                    for (o, c) in out.iter_mut().zip(col) {
                        *o += c * zj;
                    }
                }
            }
            None => out = taylor(&fl.columns, fl.norm, tau, &z, fl.aug),
        }
        (fl.state_of(&out, &self.y, n), z, out)
    }

    /// One interval (or a mode change); true once the end is reached.
    fn step<O: Observer<N, S::Mode>>(
        &mut self,
        observer: &mut O,
    ) -> Result<bool, IntegrationError> {
        if self.t >= self.t_end {
            return Ok(true);
        }
        self.steps += 1;
        if self.steps > self.max_steps {
            return Err(IntegrationError::TooManySteps {
                time: self.t,
                max_steps: self.max_steps,
            });
        }
        let sys = self.system;
        let n_guards = sys.guards(self.t, &self.y, &self.mode, &mut self.guards.start);
        if let Some(guard) = (0..n_guards).find(|&i| self.guards.start[i] < 0.0) {
            self.mode = sys.mode_after_guard(guard, self.t, &self.y, &self.mode);
            self.enter_mode()?;
            return Ok(false);
        }
        let mode_end = sys.mode_end_time(&self.mode);
        let mut stop = mode_end.min(self.t_end);
        let ts = observer.next_sample_time();
        if ts > self.t && ts < stop {
            stop = ts;
        }
        let t = self.t;
        if stop - t <= 4.0 * f64::EPSILON * t.abs().max(f64::MIN_POSITIVE) {
            self.t = stop;
            self.arrive(observer, stop == mode_end)?;
            return Ok(self.t >= self.t_end);
        }
        let chunk = self.fields[self.field].chunk;
        let (tau, t_new, landing) = if stop - t > chunk {
            let tau = (stop - t) / ((stop - t) / chunk).ceil();
            (tau, t + tau, false)
        } else {
            (stop - t, stop, true)
        };
        let (y_new, z0, z1) = self.advanced_with_coordinates(tau, !self.irregular);
        if !is_finite(&y_new) {
            return Err(IntegrationError::NonFiniteState { time: t_new });
        }
        self.stats.accepted_steps += 1;
        self.last_tau = tau;
        let span = Span { t, h: tau, t_new };
        if let Some((guard, s, y_ev)) = self.crossing(n_guards, span, &y_new, [&z0, &z1]) {
            self.cross(observer, guard, t + s, y_ev)?;
            return Ok(false);
        }
        self.t = t_new;
        self.y = y_new;
        if landing {
            self.irregular = false;
            self.arrive(observer, stop == mode_end)?;
        }
        Ok(self.t >= self.t_end)
    }

    /// At a stop: delivers the samples due and, on a known switch, changes the mode.
    fn arrive<O: Observer<N, S::Mode>>(
        &mut self,
        observer: &mut O,
        on_switch: bool,
    ) -> Result<(), IntegrationError> {
        self.deliver(observer, self.t);
        if on_switch {
            self.mode = self.system.mode_after_end(self.t, &self.y, &self.mode);
            self.enter_mode()?;
            self.stats.switches_landed += 1;
        }
        Ok(())
    }

    /// Hands `observer` the samples due up to `t_stop`, where the stepper is.
    fn deliver<O: Observer<N, S::Mode>>(&mut self, observer: &mut O, t_stop: f64) {
        loop {
            let ts = observer.next_sample_time();
            if !(ts <= t_stop) {
                break;
            }
            observer.sample(ts, &self.y, &self.mode);
        }
    }

    /// The earliest guard crossing in the interval over `span` to `(y_new, f_new)`, refined on
    /// the exact flow, as (guard, offset from the start, state there).
    fn crossing(
        &mut self,
        n_guards: usize,
        span: Span,
        y_new: &[f64; N],
        [z0, z1]: [&[f64; N]; 2],
    ) -> Option<(usize, f64, [f64; N])> {
        if n_guards == 0 {
            return None;
        }
        let fl = &self.fields[self.field];
        // The lines were read when the field was built; a mode with another guard count (not
        // one the key names) takes the full checks.
        if fl.lines.c.len() == n_guards && fl.lines.clear(z0, z1, span.h) {
            return None;
        }
        let sys = self.system;
        let mut f = [0.0; N];
        sys.derivatives(span.t, &self.y, &self.mode, &mut f);
        let st = &mut self.stages;
        st.y_new = *y_new;
        sys.derivatives(span.t_new, y_new, &self.mode, &mut st.f_new);
        self.stats.rhs_evaluations += 2;
        st.dense.fill_hermite(&self.y, &f, y_new, &st.f_new, span.h);
        if self
            .guards
            .no_crossing_possible(sys, st, span, &self.mode, n_guards)
        {
            return None;
        }
        let (guard, theta) = self
            .guards
            .find_crossing(sys, st, span, &self.mode, n_guards, true)?;
        self.refine(guard, theta * span.h, span.h, y_new)
    }

    /// Guard `which` and its rate at `s` after the current point, on the exact flow.
    fn guard_at(&mut self, which: usize, s: f64) -> (f64, f64, [f64; N]) {
        let y = self.advanced(s, false);
        let sys = self.system;
        let t = self.t + s;
        sys.guards(t, &y, &self.mode, &mut self.buf);
        let g = self.buf[which];
        let mut f = [0.0; N];
        sys.derivatives(t, &y, &self.mode, &mut f);
        sys.guards(t, &f, &self.mode, &mut self.buf);
        let gf = self.buf[which];
        sys.guards(t, &[0.0; N], &self.mode, &mut self.buf);
        self.stats.rhs_evaluations += 1;
        (g, gf - self.buf[which], y)
    }

    /// The first instant after the crossing of guard `which` near `s0` in (0, τ] on the exact
    /// flow: a Newton iteration kept inside a bracket [lo, hi] with g(lo) ≥ 0 > g(hi).
    /// `None` when the exact flow does not cross (the interpolant's crossing was spurious).
    fn refine(
        &mut self,
        which: usize,
        s0: f64,
        tau: f64,
        y_end: &[f64; N],
    ) -> Option<(usize, f64, [f64; N])> {
        let res = 4.0 * f64::EPSILON * self.t.abs().max((self.t + tau).abs());
        let (mut lo, mut hi) = (0.0, f64::NAN);
        let mut y_hi = [0.0; N];
        let (g0, rate0, y0) = self.guard_at(which, s0);
        let (mut s, mut g, mut rate) = (s0, g0, rate0);
        if g0 < 0.0 {
            (hi, y_hi) = (s0, y0);
        } else {
            lo = s0;
            self.system
                .guards(self.t + tau, y_end, &self.mode, &mut self.buf);
            if self.buf[which] < 0.0 {
                (hi, y_hi) = (tau, *y_end);
            } else {
                for k in 1..16 {
                    let sk = s0 + (tau - s0) * k as f64 / 16.0;
                    let (gk, _, yk) = self.guard_at(which, sk);
                    if gk < 0.0 {
                        (hi, y_hi) = (sk, yk);
                        break;
                    }
                    lo = sk;
                }
                if hi.is_nan() {
                    return None;
                }
                let (gh, rh, _) = self.guard_at(which, hi);
                (s, g, rate) = (hi, gh, rh);
            }
        }
        for _ in 0..60 {
            if hi - lo <= res {
                break;
            }
            let mut next = s - g / rate;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            let (gn, rn, yn) = self.guard_at(which, next);
            if gn < 0.0 {
                (hi, y_hi) = (next, yn);
            } else {
                lo = next;
            }
            let converged = (next - s).abs() <= res;
            (s, g, rate) = (next, gn, rn);
            if converged {
                if gn < 0.0 {
                    break;
                }
                // Converged just before the crossing: the first point past it.
                let past = next + res;
                if past >= hi {
                    break;
                }
                let (gp, _, yp) = self.guard_at(which, past);
                if gp < 0.0 {
                    (hi, y_hi) = (past, yp);
                    break;
                }
                lo = past;
            }
        }
        Some((which, hi, y_hi))
    }

    /// Moves to the located crossing of `guard` at `(t_ev, y_ev)` and enters the next mode.
    fn cross<O: Observer<N, S::Mode>>(
        &mut self,
        observer: &mut O,
        guard: usize,
        t_ev: f64,
        y_ev: [f64; N],
    ) -> Result<(), IntegrationError> {
        self.t = t_ev;
        self.y = y_ev;
        self.deliver(observer, t_ev);
        let new_mode = self.system.mode_after_guard(guard, t_ev, &y_ev, &self.mode);
        let event = Event {
            time: t_ev,
            state: y_ev,
            guard,
        };
        observer.event(&event, &self.mode, &new_mode);
        self.stats.events_located += 1;
        self.irregular = true;
        self.mode = new_mode;
        self.enter_mode()?;
        Ok(())
    }
}

/// exp(M·τ)·(z, aug) by its Taylor series, in sub-steps of ‖M·τ‖₁ ≤ ½ (each summed until a
/// term is below 1e-17 of the sum); the first n components. `columns` are M's first n rows by
/// columns, the last one the constant's. M's last row is zero, so the constant coordinate stays
/// `aug` and enters only the first term.
fn taylor<const N: usize>(
    columns: &[[f64; N]],
    norm: f64,
    tau: f64,
    z: &[f64; N],
    aug: f64,
) -> [f64; N] {
    let (constant, columns) = columns.split_last().expect("n + 1 columns");
    let pieces = ((norm * tau.abs()) / 0.5).ceil().max(1.0) as usize;
    let h = tau / pieces as f64;
    let mut acc = *z;
    for _ in 0..pieces {
        let mut term = acc;
        let mut term_aug = aug;
        for k in 1..=40 {
            let mut next = [0.0; N];
            for (o, c) in next.iter_mut().zip(constant) {
                *o = c * term_aug;
            }
            for (col, tj) in columns.iter().zip(&term) {
                for (o, c) in next.iter_mut().zip(col) {
                    *o += c * tj;
                }
            }
            let c = h / k as f64;
            let (mut size, mut small) = (0.0f64, 0.0f64);
            for ((a, t), v) in acc.iter_mut().zip(term.iter_mut()).zip(&next) {
                size = size.max(a.abs());
                *t = c * v;
                *a += *t;
                small = small.max(t.abs());
            }
            term_aug = 0.0;
            if small <= 1e-17 * size {
                break;
            }
        }
    }
    acc
}

/// The first n rows of an (n + 1) × (n + 1) matrix by columns, each an array of the state's size.
fn columns_of<const N: usize>(m: &DMatrix<f64>) -> Vec<[f64; N]> {
    let n = m.nrows() - 1;
    (0..=n)
        .map(|j| {
            let mut c = [0.0; N];
            for (i, v) in c.iter_mut().enumerate().take(n) {
                *v = m[(i, j)];
            }
            c
        })
        .collect()
}

/// ‖A‖₁, the largest column sum.
fn column_norm(a: &DMatrix<f64>) -> f64 {
    a.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Balances `a` in place by a diagonal similarity D⁻¹·A·D with power-of-two factors (Parlett
/// and Reinsch's iteration, as LAPACK's `gebal` without permutations) and returns D's diagonal.
fn balance(a: &mut DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut d = vec![1.0; n];
    for _ in 0..100 {
        let mut done = true;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| a[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| a[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut f, mut cc) = (1.0, c);
            while cc < r / 2.0 {
                f *= 2.0;
                cc *= 4.0;
            }
            while cc >= r * 2.0 {
                f /= 2.0;
                cc /= 4.0;
            }
            if (cc + r) / f < 0.95 * (c + r) {
                done = false;
                d[i] *= f;
                for j in 0..n {
                    a[(j, i)] *= f;
                    a[(i, j)] /= f;
                }
            }
        }
        if done {
            break;
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::super::{integrate, Method, Options};
    use super::*;

    /// A damped oscillator x'' = −ω_m²·(x − e_m) − 2ζ·ω_m·x' whose frequency ω_m and rest
    /// point e_m switch between two levels every `period` (known instants), with a guard that
    /// the motion never reaches.
    struct Switched {
        period: f64,
        zeta: f64,
        levels: [(f64, f64); 2],
    }

    impl HybridSystem<2> for Switched {
        type Mode = u32;
        fn derivatives(&self, _t: f64, y: &[f64; 2], m: &u32, dy: &mut [f64; 2]) {
            let (w, e) = self.levels[(*m % 2) as usize];
            dy[0] = y[1];
            dy[1] = -w * w * (y[0] - e) - 2.0 * self.zeta * w * y[1];
        }
        fn mode_end_time(&self, m: &u32) -> f64 {
            (*m + 1) as f64 * self.period
        }
        fn mode_after_end(&self, _t: f64, _y: &[f64; 2], m: &u32) -> u32 {
            *m + 1
        }
        fn guards(&self, _t: f64, y: &[f64; 2], _m: &u32, out: &mut [f64; MAX_GUARDS]) -> usize {
            out[0] = 10.0 - y[0];
            1
        }
        fn mode_after_guard(&self, _w: usize, _t: f64, _y: &[f64; 2], m: &u32) -> u32 {
            *m
        }
        fn absolute_tolerance(&self, atol: f64) -> [f64; 2] {
            [atol, atol * 3.0]
        }
        fn linear_key(&self, m: &u32) -> Option<u64> {
            Some(u64::from(*m % 2))
        }
    }

    /// The closed form of the damped oscillator over `t` from (x0, v0) at (ω, e, ζ < 1).
    fn closed_form(w: f64, e: f64, zeta: f64, (x0, v0): (f64, f64), t: f64) -> (f64, f64) {
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let (a, b) = (x0 - e, (v0 + zeta * w * (x0 - e)) / wd);
        let (s, c, decay) = ((wd * t).sin(), (wd * t).cos(), (-zeta * w * t).exp());
        let x = e + decay * (a * c + b * s);
        let v = decay * ((-zeta * w) * (a * c + b * s) + wd * (-a * s + b * c));
        (x, v)
    }

    struct Grid {
        dt: f64,
        next: usize,
        samples: Vec<(f64, [f64; 2])>,
        events: Vec<(f64, [f64; 2])>,
    }

    impl<M> Observer<2, M> for Grid {
        fn next_sample_time(&self) -> f64 {
            self.next as f64 * self.dt
        }
        fn sample(&mut self, t: f64, y: &[f64; 2], _m: &M) {
            self.samples.push((t, *y));
            self.next += 1;
        }
        fn event(&mut self, e: &Event<2>, _b: &M, _a: &M) {
            self.events.push((e.time, e.state));
        }
    }

    fn grid(dt: f64) -> Grid {
        Grid {
            dt,
            next: 0,
            samples: Vec::new(),
            events: Vec::new(),
        }
    }

    fn options() -> Options {
        Options {
            method: Method::Exact,
            max_steps: 1_000_000,
            first_step: None,
            max_step: f64::INFINITY,
        }
    }

    /// Forty switches of frequency and rest point, sampled off the switch instants: every
    /// sample equals the segment-by-segment closed form to 1e-13 of the swing.
    #[test]
    fn switched_oscillator_equals_its_closed_form_segment_by_segment() {
        let sys = Switched {
            period: 0.37,
            zeta: 0.05,
            levels: [(7.0, 0.2), (11.0, -0.1)],
        };
        let mut obs = grid(0.013);
        let mut stats = Statistics::default();
        let end = integrate(
            &sys,
            &options(),
            0.0,
            [1.0, 0.0],
            0,
            40.0 * 0.37,
            &mut obs,
            &mut stats,
        )
        .unwrap();
        assert_eq!(stats.switches_landed, 40);
        assert_eq!(end.mode, 40);
        // The reference: the closed form from switch to switch, then to each sample.
        let mut starts = vec![(1.0, 0.0)];
        for k in 0..40 {
            let (w, e) = sys.levels[k % 2];
            starts.push(closed_form(w, e, sys.zeta, starts[k], sys.period));
        }
        assert!(obs.samples.len() > 1100);
        for (t, y) in &obs.samples {
            let k = ((t / sys.period).floor() as usize).min(39);
            let (w, e) = sys.levels[k % 2];
            let (x, v) = closed_form(w, e, sys.zeta, starts[k], t - k as f64 * sys.period);
            assert!((y[0] - x).abs() < 1e-13, "x at {t}: {} vs {x}", y[0]);
            assert!((y[1] - v).abs() < 1e-12, "v at {t}: {} vs {v}", y[1]);
        }
        let (x, v) = starts[40];
        assert!((end.state[0] - x).abs() < 1e-13 && (end.state[1] - v).abs() < 1e-12);
    }

    /// x'' = −x from (1, 0) until x falls to c (guard x − c ≥ 0), then free flight x'' = 0:
    /// the crossing is at t = acos(c) with x' = −√(1 − c²), and the flight is a straight line.
    struct Drop {
        level: f64,
    }

    impl HybridSystem<2> for Drop {
        type Mode = u8;
        fn derivatives(&self, _t: f64, y: &[f64; 2], m: &u8, dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = if *m == 0 { -y[0] } else { 0.0 };
        }
        fn mode_end_time(&self, _m: &u8) -> f64 {
            f64::INFINITY
        }
        fn mode_after_end(&self, _t: f64, _y: &[f64; 2], m: &u8) -> u8 {
            *m
        }
        fn guards(&self, _t: f64, y: &[f64; 2], m: &u8, out: &mut [f64; MAX_GUARDS]) -> usize {
            if *m == 0 {
                out[0] = y[0] - self.level;
                1
            } else {
                0
            }
        }
        fn mode_after_guard(&self, _w: usize, _t: f64, _y: &[f64; 2], _m: &u8) -> u8 {
            1
        }
        fn absolute_tolerance(&self, atol: f64) -> [f64; 2] {
            [atol; 2]
        }
        fn linear_key(&self, m: &u8) -> Option<u64> {
            Some(u64::from(*m))
        }
    }

    #[test]
    fn a_guard_crossing_is_located_on_the_exact_flow() {
        for level in [0.9, 0.3, -0.6, 0.999] {
            let sys = Drop { level };
            let mut obs = grid(0.1);
            let mut stats = Statistics::default();
            integrate(
                &sys,
                &options(),
                0.0,
                [1.0, 0.0],
                0,
                4.0,
                &mut obs,
                &mut stats,
            )
            .unwrap();
            assert_eq!(obs.events.len(), 1, "level {level}");
            let (t_ev, y_ev) = obs.events[0];
            let (t_star, v_star) = (level.acos(), -(1.0 - level * level).sqrt());
            assert!((t_ev - t_star).abs() < 1e-14, "{t_ev} vs {t_star}");
            assert!(y_ev[0] < level && level - y_ev[0] < 1e-14, "{}", y_ev[0]);
            assert!((y_ev[1] - v_star).abs() < 1e-14);
            for (t, y) in &obs.samples {
                let (x, v) = if *t < t_star {
                    (t.cos(), -t.sin())
                } else {
                    (level + v_star * (t - t_star), v_star)
                };
                assert!(
                    (y[0] - x).abs() < 1e-13 && (y[1] - v).abs() < 1e-13,
                    "at {t}"
                );
            }
        }
    }

    /// A system that says its field is linear when it is not (x'' = −x³) is stopped where the
    /// field is first checked.
    struct Cubic;

    impl HybridSystem<2> for Cubic {
        type Mode = ();
        fn derivatives(&self, _t: f64, y: &[f64; 2], _m: &(), dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -y[0] * y[0] * y[0];
        }
        fn mode_end_time(&self, _m: &()) -> f64 {
            f64::INFINITY
        }
        fn mode_after_end(&self, _t: f64, _y: &[f64; 2], _m: &()) {}
        fn guards(&self, _t: f64, _y: &[f64; 2], _m: &(), _o: &mut [f64; MAX_GUARDS]) -> usize {
            0
        }
        fn mode_after_guard(&self, _w: usize, _t: f64, _y: &[f64; 2], _m: &()) {}
        fn absolute_tolerance(&self, atol: f64) -> [f64; 2] {
            [atol; 2]
        }
        fn linear_key(&self, _m: &()) -> Option<u64> {
            Some(0)
        }
    }

    #[test]
    fn a_field_that_is_not_linear_is_refused() {
        let mut stats = Statistics::default();
        let got = integrate(
            &Cubic,
            &options(),
            0.0,
            [0.5, 0.0],
            (),
            1.0,
            &mut grid(0.1),
            &mut stats,
        );
        assert_eq!(got.unwrap_err(), IntegrationError::NotLinear { time: 0.0 });
    }
}
