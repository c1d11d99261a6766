//! The stepper: the whole state of one integration, advanced one attempt at a time by
//! [`Stepper::step`], which reports what happened as a [`StepOutcome`].

use super::events::GuardScratch;
use super::tableau::{combine, Span, Stages};
use super::{
    EndPoint, Event, HybridSystem, IntegrationError, Method, Observer, Options, Statistics,
};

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

/// What one call of [`Stepper::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// A step was accepted: the stepper moved to its end, in the same mode.
    Accepted,
    /// The error test failed, or the trial state was not finite (`error_norm` then need not be
    /// finite): the step size was reduced and the stepper did not move.
    Rejected {
        /// Error norm of the attempt (> 1 when finite).
        error_norm: f64,
    },
    /// The stepper reached the known switch instant `time` ([`HybridSystem::mode_end_time`]),
    /// with an accepted step shortened to end on it or, within rounding, already there; the mode
    /// changed there.
    LandedOnSwitch {
        /// The switch instant [s].
        time: f64,
    },
    /// A guard crossed zero inside the accepted step: the stepper moved to the located crossing
    /// and the mode changed there. The observer has received the [`Event`].
    GuardCrossed {
        /// Time of the crossing [s] (first instant at which the new mode holds).
        time: f64,
        /// Which guard of the old mode crossed.
        guard: usize,
    },
    /// Guard `guard` of the current mode was already negative at the step start (a mode that
    /// does not fit the state): the mode was changed at `time` without a step.
    ModeCorrected {
        /// Time [s] (the stepper's, unchanged).
        time: f64,
        /// Which guard of the old mode was negative.
        guard: usize,
    },
    /// The end time has been reached; every further call returns `Done` again.
    Done,
}

/// Tolerances of an adaptive integration, fixed when the stepper is built.
pub(super) struct Tolerances<const N: usize> {
    rtol: f64,
    atol: [f64; N],
    /// [`HybridSystem::relative_scale_cap`], NaN replaced by infinity.
    cap: [f64; N],
    /// [`HybridSystem::active_states`], the divisor of the mean square.
    active: f64,
}

/// `min(scale, cap)` for a `scale` that is not NaN and a `cap` that is not NaN (one `minsd`).
#[inline(always)]
fn capped(scale: f64, cap: f64) -> f64 {
    if scale < cap {
        scale
    } else {
        cap
    }
}

/// `f64::max(a, b)` for an `a` that is not NaN (one `maxsd`; `f64::max` adds a NaN fix-up for
/// either operand). Here `a` is |y| of the current state; were it NaN, the trial state would be
/// NaN too and rejected whatever its norm.
#[inline(always)]
fn larger(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

impl<const N: usize> Tolerances<N> {
    pub(super) fn new<S: HybridSystem<N>>(system: &S, rtol: f64, atol: f64) -> Self {
        let active = system.active_states();
        debug_assert!(
            (1..=N).contains(&active),
            "active_states() = {active}, N = {N}"
        );
        Self {
            rtol,
            atol: system.absolute_tolerance(atol),
            cap: system
                .relative_scale_cap()
                .map(|c| if c.is_nan() { f64::INFINITY } else { c }),
            active: active as f64,
        }
    }

    /// Tolerances of a fixed-step method (never used).
    fn none() -> Self {
        Self {
            rtol: 0.0,
            atol: [0.0; N],
            cap: [f64::INFINITY; N],
            active: N as f64,
        }
    }

    /// RMS over the active components of the weighted error estimate, with weights
    /// `atol_i + rtol·min(max(|y_i|, |y_new_i|), cap_i)`. `y` is finite, so the scale is never
    /// NaN while `y_new` is finite (and when it is not, the attempt is rejected whatever the
    /// norm).
    #[inline(always)]
    pub(super) fn error_norm(&self, err: &[f64; N], y: &[f64; N], y_new: &[f64; N]) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let scale = capped(larger(y[i].abs(), y_new[i].abs()), self.cap[i]);
            let sk = self.atol[i] + self.rtol * scale;
            let r = err[i] / sk;
            sum += r * r;
        }
        (sum / self.active).sqrt()
    }

    /// Hairer's starting-step estimate (one more evaluation of the right-hand side). Its sums
    /// are not normalised (as in Hairer's HINIT), so zero padding leaves it unchanged as it is.
    fn initial_step<S: HybridSystem<N>>(
        &self,
        sys: &S,
        t: f64,
        y: &[f64; N],
        f: &[f64; N],
        mode: &S::Mode,
        max_step: f64,
        stats: &mut Statistics,
    ) -> f64 {
        let (rtol, atol, cap) = (self.rtol, &self.atol, &self.cap);
        let mut dnf = 0.0;
        let mut dny = 0.0;
        for i in 0..N {
            let sk = atol[i] + rtol * capped(y[i].abs(), cap[i]);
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
        for i in 0..N {
            let sk = atol[i] + rtol * capped(y[i].abs(), cap[i]);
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
}

/// Memory of the PI step-size controller.
struct Controller {
    /// ln of the previous accepted step's error (floored at 1e-4): the factor
    /// err^EXPO1 / err_old^BETA is formed as one exp of a difference of logarithms.
    ln_fac_old: f64,
    last_rejected: bool,
}

impl Controller {
    fn new() -> Self {
        Self {
            ln_fac_old: (1e-4f64).ln(),
            last_rejected: false,
        }
    }

    /// The step to retry with after a rejected attempt of `h`.
    #[inline(always)]
    fn rejected(&mut self, h: f64, err: f64, finite: bool) -> f64 {
        self.last_rejected = true;
        if finite {
            h / MAX_SHRINK.min(err.powf(EXPO1) / SAFETY)
        } else {
            h * 0.1
        }
    }

    /// The step to try after `trial` was accepted with error norm `err`.
    #[inline(always)]
    fn accepted(&mut self, err: f64, trial: &Trial) -> f64 {
        let h = trial.span.h;
        let ln_err = err.ln();
        let fac = ((EXPO1 * ln_err - BETA * self.ln_fac_old).exp() / SAFETY)
            .clamp(1.0 / MAX_GROWTH, MAX_SHRINK);
        let mut h_next = h / fac;
        self.ln_fac_old = ln_err.max(LN_FAC_OLD_MIN);
        if self.last_rejected {
            h_next = h_next.min(h);
        }
        self.last_rejected = false;
        if trial.landing && h < trial.proposal {
            // The step was shortened to land on a switch: the full step proposed before stays
            // acceptable, so do not let the short one shrink the next.
            h_next = h_next.max(trial.proposal);
        }
        h_next
    }
}

/// One planned attempt.
struct Trial {
    span: Span,
    /// The attempt ends on the stop time (the mode's end or the integration's).
    landing: bool,
    /// ... and that stop time is the mode's end: the mode changes there.
    on_switch: bool,
    /// The step the controller proposed before it was cut to the stop time or `max_step`.
    proposal: f64,
}

/// What the planning of an attempt decided.
enum Plan {
    Attempt(Trial),
    /// No attempt: the stepper was already on the stop time (within rounding).
    Without(StepOutcome),
}

/// The state of one integration of a [`HybridSystem`]: time, state, FSAL derivative, mode,
/// step size, the PI controller's memory, the statistics, and every scratch buffer a step needs
/// (stage vectors, dense-output coefficients, guard values), allocated once here and reused.
///
/// [`Stepper::step`] takes one attempt and says what happened; [`super::integrate`] is a loop
/// over it until [`StepOutcome::Done`].
pub struct Stepper<'a, S: HybridSystem<N>, const N: usize> {
    system: &'a S,
    t_end: f64,
    max_step: f64,
    max_steps: u64,
    adaptive: bool,
    rk4: bool,
    /// The fixed step (fixed-step methods) or the first step (adaptive).
    nominal_h: f64,
    tol: Tolerances<N>,

    t: f64,
    y: [f64; N],
    /// dy/dt at (t, y) in `mode` (first stage of the next attempt).
    f: [f64; N],
    mode: S::Mode,
    /// The step the next attempt starts from.
    h: f64,
    pi: Controller,
    steps: u64,
    stats: Statistics,

    stages: Stages<N>,
    guards: GuardScratch,
}

/// True when no component is infinite or NaN: `v − v` is 0 for a finite `v` and NaN otherwise,
/// so the sum of the differences is 0 exactly when all are finite. Four independent partial
/// sums and no early exit, so that the check (on every attempt) vectorises.
#[inline(always)]
#[allow(clippy::eq_op)]
pub(super) fn is_finite<const N: usize>(y: &[f64; N]) -> bool {
    let mut acc = [0.0f64; 4];
    for (i, v) in y.iter().enumerate() {
        acc[i % 4] += v - v;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) == 0.0
}

impl<'a, S: HybridSystem<N>, const N: usize> Stepper<'a, S, N> {
    /// A stepper at `(t0, y0)` in `mode0`, to integrate `system` to `t_end` with `options`.
    /// Evaluates the derivative there (and, adaptive without `first_step`, estimates the first
    /// step) and hands `observer` the samples due at or before `t0`.
    pub fn new<O: Observer<N, S::Mode>>(
        system: &'a S,
        options: &Options,
        t0: f64,
        y0: [f64; N],
        mode0: S::Mode,
        t_end: f64,
        observer: &mut O,
    ) -> Result<Self, IntegrationError> {
        let mut f = [0.0; N];
        system.derivatives(t0, &y0, &mode0, &mut f);
        if !is_finite(&y0) || !is_finite(&f) {
            return Err(IntegrationError::NonFiniteState { time: t0 });
        }
        while observer.next_sample_time() <= t0 {
            let ts = observer.next_sample_time();
            observer.sample(ts, &y0, &mode0);
        }
        let mut stats = Statistics {
            rhs_evaluations: 1,
            ..Statistics::default()
        };
        let max_step = options.max_step.min(t_end - t0).max(f64::MIN_POSITIVE);
        let (adaptive, tol) = match options.method {
            Method::Dopri5 { rtol, atol } => (true, Tolerances::new(system, rtol, atol)),
            _ => (false, Tolerances::none()),
        };
        let h = match options.method {
            Method::Dopri5 { .. } => match options.first_step {
                Some(h) => h.min(max_step),
                None => tol.initial_step(system, t0, &y0, &f, &mode0, max_step, &mut stats),
            },
            Method::Dopri5Fixed { h } | Method::Rk4 { h } => h,
            Method::Exact => {
                panic!("the stepper runs the Runge–Kutta methods; integrate runs Method::Exact")
            }
        };
        Ok(Self {
            system,
            t_end,
            max_step,
            max_steps: options.max_steps,
            adaptive,
            rk4: matches!(options.method, Method::Rk4 { .. }),
            nominal_h: h,
            tol,
            t: t0,
            y: y0,
            f,
            mode: mode0,
            h,
            pi: Controller::new(),
            steps: 0,
            stats,
            stages: Stages::new(),
            guards: GuardScratch::new(),
        })
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn state(&self) -> &[f64; N] {
        &self.y
    }

    /// Current mode.
    pub fn mode(&self) -> &S::Mode {
        &self.mode
    }

    /// The step the next attempt will start from [s].
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Work done so far (the construction's evaluations included).
    pub fn statistics(&self) -> &Statistics {
        &self.stats
    }

    /// Time, state, mode and proposed next step, as [`super::integrate`] returns them.
    pub fn end_point(&self) -> EndPoint<N, S::Mode> {
        EndPoint {
            time: self.t,
            state: self.y,
            mode: self.mode,
            next_step: self.h,
        }
    }

    /// Takes one attempt: a step in the current mode, shortened to land on the mode's end time
    /// or the end of the integration, with guard crossings located on its dense output. Samples
    /// due inside an accepted step (up to the crossing, if any) and located events go to
    /// `observer`. Counts towards `max_steps` unless it returns [`StepOutcome::Done`].
    #[inline(always)]
    pub fn step<O: Observer<N, S::Mode>>(
        &mut self,
        observer: &mut O,
    ) -> Result<StepOutcome, IntegrationError> {
        let more = self.t < self.t_end;
        if !more {
            return Ok(StepOutcome::Done);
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
            self.refresh_derivative();
            return Ok(StepOutcome::ModeCorrected {
                time: self.t,
                guard,
            });
        }
        let trial = match self.plan()? {
            Plan::Attempt(trial) => trial,
            Plan::Without(outcome) => return Ok(outcome),
        };
        let err = self.attempt(trial.span);
        let finite = is_finite(&self.stages.y_new) && err.is_finite();
        if self.adaptive && (!finite || err > 1.0) {
            self.stats.rejected_steps += 1;
            self.h = self.pi.rejected(trial.span.h, err, finite);
            return Ok(StepOutcome::Rejected { error_norm: err });
        }
        if !finite {
            return Err(IntegrationError::NonFiniteState {
                time: trial.span.t_new,
            });
        }
        self.stats.accepted_steps += 1;
        self.h = if self.adaptive {
            self.pi.accepted(err, &trial)
        } else {
            self.nominal_h
        };
        let Stages {
            dense,
            y_new,
            f_new,
            ..
        } = &mut self.stages;
        dense.fill_hermite(&self.y, &self.f, y_new, f_new, trial.span.h);
        Ok(match self.crossing(n_guards, trial.span) {
            Some((guard, theta)) => self.cross(observer, trial.span, guard, theta),
            None => self.advance(observer, &trial),
        })
    }

    /// Evaluates the derivative at the current point (after a mode change).
    #[inline(always)]
    fn refresh_derivative(&mut self) {
        self.system
            .derivatives(self.t, &self.y, &self.mode, &mut self.f);
        self.stats.rhs_evaluations += 1;
    }

    /// Changes the mode at its end time, where the stepper now is.
    #[inline(always)]
    fn switch_at_end(&mut self) -> StepOutcome {
        self.mode = self.system.mode_after_end(self.t, &self.y, &self.mode);
        self.refresh_derivative();
        self.stats.switches_landed += 1;
        StepOutcome::LandedOnSwitch { time: self.t }
    }

    /// The next attempt's span: the proposed step, capped at `max_step`, cut to land on the
    /// stop time (mode end or `t_end`) or, adaptive, split in two equal steps rather than leave
    /// a sliver before it.
    #[inline(always)]
    fn plan(&mut self) -> Result<Plan, IntegrationError> {
        let mode_end = self.system.mode_end_time(&self.mode);
        let stop = mode_end.min(self.t_end);
        let t = self.t;
        let proposal = self.h;
        let mut h = proposal.min(self.max_step);
        let landing = t + h >= stop;
        if landing {
            h = stop - t;
        } else if self.adaptive && t + 1.5 * h > stop {
            h = 0.5 * (stop - t);
        }
        let t_new = if landing { stop } else { t + h };
        let on_switch = landing && stop == mode_end;
        if h <= 4.0 * f64::EPSILON * t.abs().max(f64::MIN_POSITIVE) {
            if !landing {
                return Err(IntegrationError::StepSizeTooSmall { time: t, step: h });
            }
            // Already on the stop time (within rounding): take it without a step.
            self.t = stop;
            return Ok(Plan::Without(if on_switch {
                self.switch_at_end()
            } else {
                StepOutcome::Done
            }));
        }
        Ok(Plan::Attempt(Trial {
            span: Span { t, h, t_new },
            landing,
            on_switch,
            proposal,
        }))
    }

    /// Runs the scheme over `span` into the stages; returns the error norm (0 at a fixed step).
    #[inline(always)]
    fn attempt(&mut self, span: Span) -> f64 {
        let sys = self.system;
        if self.rk4 {
            self.stages.rk4(sys, &self.y, &self.f, &self.mode, span);
            self.stats.rhs_evaluations += 4;
            0.0
        } else {
            self.stages.dp5(sys, &self.y, &self.f, &self.mode, span);
            self.stats.rhs_evaluations += 6;
            if self.adaptive {
                self.tol
                    .error_norm(&self.stages.err, &self.y, &self.stages.y_new)
            } else {
                0.0
            }
        }
    }

    /// The earliest guard crossing in the accepted step, as (guard, θ), unless the affine
    /// bound proves there is none.
    #[inline(always)]
    fn crossing(&mut self, n_guards: usize, span: Span) -> Option<(usize, f64)> {
        if n_guards == 0 {
            return None;
        }
        let sys = self.system;
        let affine = sys.guards_are_affine(&self.mode);
        if affine
            && self
                .guards
                .no_crossing_possible(sys, &self.stages, span, &self.mode, n_guards)
        {
            return None;
        }
        self.guards
            .find_crossing(sys, &self.stages, span, &self.mode, n_guards, affine)
    }

    /// Moves to the end of the accepted step (changing the mode if it landed on its end).
    #[inline(always)]
    fn advance<O: Observer<N, S::Mode>>(&mut self, observer: &mut O, trial: &Trial) -> StepOutcome {
        let span = trial.span;
        let st = &self.stages;
        deliver_samples(observer, st, span, span.t_new, &st.y_new, &self.mode);
        self.t = span.t_new;
        self.y = self.stages.y_new;
        self.f = self.stages.f_new;
        if trial.on_switch {
            self.switch_at_end()
        } else {
            StepOutcome::Accepted
        }
    }

    /// Moves to the crossing of `guard` at θ of the accepted step and enters the next mode.
    #[inline(always)]
    fn cross<O: Observer<N, S::Mode>>(
        &mut self,
        observer: &mut O,
        span: Span,
        guard: usize,
        theta: f64,
    ) -> StepOutcome {
        let st = &self.stages;
        let (t_ev, y_ev) = if theta >= 1.0 {
            (span.t_new, st.y_new)
        } else {
            (span.t + theta * span.h, st.dense.eval(theta))
        };
        deliver_samples(observer, st, span, t_ev, &y_ev, &self.mode);
        let new_mode = self.system.mode_after_guard(guard, t_ev, &y_ev, &self.mode);
        let event = Event {
            time: t_ev,
            state: y_ev,
            guard,
        };
        observer.event(&event, &self.mode, &new_mode);
        self.stats.events_located += 1;
        self.t = t_ev;
        self.y = y_ev;
        self.mode = new_mode;
        self.refresh_derivative();
        StepOutcome::GuardCrossed { time: t_ev, guard }
    }
}

/// Hands `observer` the samples due up to `t_stop` (where the state is `y_stop`) from the dense
/// output of the step over `span`.
#[inline(always)]
fn deliver_samples<O: Observer<N, M>, M, const N: usize>(
    observer: &mut O,
    st: &Stages<N>,
    span: Span,
    t_stop: f64,
    y_stop: &[f64; N],
    mode: &M,
) {
    loop {
        let ts = observer.next_sample_time();
        if !(ts <= t_stop) {
            break;
        }
        let ys = if ts >= t_stop {
            *y_stop
        } else {
            st.dense.eval((ts - span.t) / span.h)
        };
        observer.sample(ts, &ys, mode);
    }
}
