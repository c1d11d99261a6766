//! Event-aware explicit Runge–Kutta integration of piecewise-smooth systems.
//!
//! A gear pair with backlash and a switching mesh stiffness is *piecewise smooth*: inside a
//! mode (contact state × stiffness segment) the right-hand side is smooth, across modes it
//! jumps. A generic ODE stepper that steps across a jump loses its order there, rejects steps
//! around it and, with dense output, interpolates across it. This integrator instead
//!
//! * holds the mode fixed within every step (each step integrates one smooth vector field);
//! * **lands exactly on known switch instants** (the time-driven stiffness switches): a step
//!   that would pass [`HybridSystem::mode_end_time`] is shortened to end on it, and the mode is
//!   changed there;
//! * **locates unknown switches** (backlash boundaries |δ| = b0, or a stiffness switch tied to the
//!   pinion's actual angle) as sign changes of guard functions checked on the step's dense
//!   output, refines each root by the Illinois method to a few ulps of time, and restarts from
//!   the located point in the new mode. For guards affine in the state a bound from the dense
//!   coefficients proves most steps crossing-free; a step the bound cannot clear is checked at
//!   16 points, so a grazing excursion shorter than a sixteenth of a step is the smallest that
//!   can be missed (4 points for other guards);
//! * reports its work in [`Statistics`].
//!
//! Methods ([`Method`]): adaptive Dormand–Prince 5(4) (FSAL, Hairer's 4th-order dense output,
//! PI step-size control as in Hairer's DOPRI5), the same tableau at a fixed step (for
//! convergence studies), and classical RK4 at a fixed step with cubic Hermite dense output.
//!
//! # Stepper and driver
//!
//! A [`Stepper`] holds the whole state of one integration: time, state, the FSAL derivative,
//! mode, step size, the PI controller's memory and the [`Statistics`]. [`Stepper::step`] takes
//! **one attempt** and says what happened, as a [`StepOutcome`] (the stop-reason loop of
//! diffsol's `OdeSolverStopReason`):
//!
//! * `Accepted`: a step in the current mode was accepted and the stepper moved to its end;
//! * `Rejected { error_norm }`: the error test failed (or the trial state was not finite); the
//!   step size was reduced and the stepper did not move;
//! * `LandedOnSwitch { time }`: the stepper reached the known switch instant `time` (a step
//!   shortened to end exactly on it) and the mode changed there;
//! * `GuardCrossed { time, guard }`: a guard crossing was located inside the accepted step; the
//!   stepper moved to it and the mode changed there;
//! * `ModeCorrected { time, guard }`: a guard was already negative at the step start (a mode
//!   handed in that does not fit the state); the mode changed without a step;
//! * `Done`: the end time is reached (and stays reached).
//!
//! Inside `step` the samples due in an accepted step go to the [`Observer`] from the step's
//! dense output (up to the crossing, when there is one) and a located crossing goes to
//! [`Observer::event`]; `max_steps`, a step size below the resolution of time and a non-finite
//! state are errors. [`integrate`] is the thin loop around it: build a stepper, call `step`
//! until `Done`, add the statistics, return the [`EndPoint`]. That loop is compiled twice, as is
//! and, chosen at run time, with AVX2 enabled (no FMA, so the results are bit-identical); `step`
//! and its helpers are `#[inline(always)]` so that the whole hot path is in the AVX2 copy.
//!
//! The code: `tableau.rs` (the Dormand–Prince and RK4 tableaux, the stage functions, the dense
//! output), `events.rs` (the crossing-free bound for affine guards, the interior checks, the
//! Illinois root location), `stepper.rs` (the stepper, its step-size control and error norm).
//!
//! **Scratch ownership.** As with RustFFT's caller-owned scratch, everything a step writes
//! besides the state lives in the stepper and is allocated once, when it is built: the stage
//! vectors, the trial state and derivative, the error estimate, the dense-output coefficients,
//! and the guard buffers (the values at the step start, which the interior checks then reuse
//! in turn with one more buffer, swapping references; the Illinois evaluations; the five
//! evaluations of the affine bound). None is cleared or copied whole per step. The guard
//! buffers are `[f64; MAX_GUARDS]`, but only the first `n` entries, `n` being what
//! [`HybridSystem::guards`] returns, are ever written or read, so the cost of a step scales
//! with the guards its mode has, not with [`MAX_GUARDS`].
//!
//! **Error norm.** The weight of component i is `atol_i + rtol·min(max(|y_i|, |y_new_i|),
//! cap_i)` and the norm is `sqrt(Σ_i (err_i / w_i)² / active_states())`, the sum over all `N`
//! components. [`HybridSystem::absolute_tolerance`], [`HybridSystem::relative_scale_cap`]
//! (default: no cap) and [`HybridSystem::active_states`] (default: `N`) are read once per
//! integration. A cap keeps a component that grows without bound (a rotation angle in a
//! run-up) from loosening its own tolerance; `active_states` lets a system padded with zeros
//! to a larger `N` (a train of meshes in a fixed-size array) get the norm of the unpadded one.
//! Hairer's first-step estimate uses the same weights (with |y_i|); its sums are not normalised
//! (as in Hairer's HINIT), so zero padding does not change it either.
//!
//! Why hand-written: the state is a `[f64; N]` on the stack, the right-hand side is
//! monomorphised into the stages, and no step straddles a discontinuity. The Rust ODE crates we
//! looked at either step across discontinuities (no stop-time list), offer event detection only
//! as a terminating callback without a restart in a new right-hand side, or allocate per step;
//! the comparison quoted in the project's first issue (library steppers 1.2–1.5× slower per step
//! on `[f64; 12]`, one crate's dense output returning a wrong final point) was not re-measured
//! here. What was measured is the comparison with SciPy: see `bench/` and the README.

mod events;
mod exact;
mod stepper;
mod tableau;

pub use stepper::{StepOutcome, Stepper};
use thiserror::Error;

/// Most guard functions a system can have active in one mode: a train of k ≤ 16 meshes has up
/// to two contact guards and two angle-driven stiffness-switch guards per mesh. The guard
/// buffers are allocated once per integration and only their first `n` entries (the count
/// [`HybridSystem::guards`] returns) are written and read, so a larger limit costs nothing per
/// step.
pub const MAX_GUARDS: usize = 64;

/// A system whose right-hand side is smooth inside each discrete mode.
pub trait HybridSystem<const N: usize> {
    /// The discrete state, held fixed inside a step.
    type Mode: Copy;

    /// `dy = f(t, y)` in `mode`.
    fn derivatives(&self, t: f64, y: &[f64; N], mode: &Self::Mode, dy: &mut [f64; N]);

    /// Known instant at which `mode` ends (`f64::INFINITY` if none).
    fn mode_end_time(&self, mode: &Self::Mode) -> f64;

    /// The mode that follows `mode` after landing on its end time.
    fn mode_after_end(&self, t: f64, y: &[f64; N], mode: &Self::Mode) -> Self::Mode;

    /// Writes the guard functions of `mode` into `out` and returns how many there are. Each
    /// guard is ≥ 0 while the mode is valid; the mode ends where one first becomes negative.
    fn guards(&self, t: f64, y: &[f64; N], mode: &Self::Mode, out: &mut [f64; MAX_GUARDS])
        -> usize;

    /// True when every guard of `mode` is an affine function of `(t, y)` (backlash boundaries
    /// |δ| = b0 with δ linear in the state, mesh positions linear in t and θ). The integrator then
    /// bounds the guards over a whole step from the dense-output coefficients and skips the
    /// interior checks when the bound proves that no guard can reach zero inside the step — the
    /// usual case far from a boundary. The default, `false`, always checks at the interior points.
    fn guards_are_affine(&self, _mode: &Self::Mode) -> bool {
        false
    }

    /// The mode entered when guard `which` of `mode` crosses zero at `(t, y)`.
    fn mode_after_guard(&self, which: usize, t: f64, y: &[f64; N], mode: &Self::Mode)
        -> Self::Mode;

    /// Absolute tolerance of each component (same units as the state).
    fn absolute_tolerance(&self, atol: f64) -> [f64; N];

    /// How many components of the state are meaningful; the error norm is the RMS over these.
    /// A system padded to a larger `N` (a train of meshes stored in a fixed-size array) keeps
    /// its padding at zero with a zero derivative and a positive absolute tolerance: the norm
    /// sums the weighted errors of all `N` components (the padding adds exactly 0) and divides
    /// by `active_states()` instead of `N`, so it equals the norm of the unpadded system. The
    /// default, `N`, is the plain RMS. Read once per integration.
    fn active_states(&self) -> usize {
        N
    }

    /// Cap on the magnitude each component's relative tolerance is applied to: the error
    /// weight of component i is `atol_i + rtol·min(max(|y_i|, |y_new_i|), cap_i)` (and
    /// `atol_i + rtol·min(|y_i|, cap_i)` in the first-step estimate). A rotation angle that
    /// grows without bound in a run-up is then judged relative to at most, say, one revolution
    /// rather than to its total. The default, infinity (a NaN is taken as infinity too), leaves
    /// the weights unchanged. Read once per integration.
    fn relative_scale_cap(&self) -> [f64; N] {
        [f64::INFINITY; N]
    }

    /// A name for the vector field of `mode` when it is linear: `Some(key)` when in `mode` the
    /// right-hand side is f(t, y) = A·y + b with A and b constant (independent of t), the same
    /// A and b for every mode with the same key, and the guards are affine in y and independent
    /// of t. [`Method::Exact`] needs it of every mode it meets. The default, `None`: not linear.
    fn linear_key(&self, _mode: &Self::Mode) -> Option<u64> {
        None
    }
}

/// Integration method and its step control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4) with tolerances `rtol` [-] and `atol` (passed to
    /// [`HybridSystem::absolute_tolerance`]).
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (system units, see [`HybridSystem::absolute_tolerance`]).
        atol: f64,
    },
    /// Dormand–Prince 5th-order solution at a fixed step `h` [s] (no error control).
    Dopri5Fixed {
        /// Step [s].
        h: f64,
    },
    /// Classical Runge–Kutta 4 at a fixed step `h` [s].
    Rk4 {
        /// Step [s].
        h: f64,
    },
    /// Exact propagation between stops by the matrix exponential of each mode's linear field
    /// (`exact.rs`), for systems whose every mode has a [`HybridSystem::linear_key`]; run by
    /// [`integrate`], not by a [`Stepper`].
    Exact,
}

/// Work done by one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Statistics {
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Rejected steps (error test failed).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Known switch instants landed on.
    pub switches_landed: u64,
    /// Guard crossings located (backlash boundaries, angle-driven switches).
    pub events_located: u64,
}

impl Statistics {
    /// Adds another integration's counts.
    pub fn add(&mut self, other: &Statistics) {
        self.accepted_steps += other.accepted_steps;
        self.rejected_steps += other.rejected_steps;
        self.rhs_evaluations += other.rhs_evaluations;
        self.switches_landed += other.switches_landed;
        self.events_located += other.events_located;
    }
}

/// Why an integration stopped early.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IntegrationError {
    /// The step size fell below the resolution of time.
    #[error("step size fell to {step:.3e} s at t = {time:.9e} s (the solution is too stiff or not smooth here)")]
    StepSizeTooSmall {
        /// Time reached [s].
        time: f64,
        /// Step size tried [s].
        step: f64,
    },
    /// More steps than allowed.
    #[error("more than {max_steps} steps before t = {time:.9e} s (raise simulation.max_steps or loosen simulation.rtol)")]
    TooManySteps {
        /// Time reached [s].
        time: f64,
        /// The limit.
        max_steps: u64,
    },
    /// The state became NaN or infinite.
    #[error("the state became non-finite at t = {time:.9e} s (the response diverged)")]
    NonFiniteState {
        /// Time reached [s].
        time: f64,
    },
    /// The exact method met a mode whose right-hand side is not linear with constant
    /// coefficients.
    #[error("the exact method met a mode that is not linear with constant coefficients at t = {time:.9e} s (use simulation.method = \"dopri5\")")]
    NotLinear {
        /// Time reached [s].
        time: f64,
    },
}

/// A located guard crossing.
#[derive(Debug, Clone, Copy)]
pub struct Event<const N: usize> {
    /// Time of the crossing [s] (first instant at which the new mode holds).
    pub time: f64,
    /// State there.
    pub state: [f64; N],
    /// Which guard of the old mode crossed.
    pub guard: usize,
}

/// Receives what the integrator produces.
pub trait Observer<const N: usize, M> {
    /// The next time at which a sample is wanted (`f64::INFINITY` when no more are).
    fn next_sample_time(&self) -> f64;
    /// The sample at the time last returned by `next_sample_time`.
    fn sample(&mut self, t: f64, y: &[f64; N], mode: &M);
    /// A located guard crossing, with the mode before and after.
    fn event(&mut self, _event: &Event<N>, _before: &M, _after: &M) {}
}

/// The end point of an integration.
#[derive(Debug, Clone, Copy)]
pub struct EndPoint<const N: usize, M> {
    /// Final time [s].
    pub time: f64,
    /// Final state.
    pub state: [f64; N],
    /// Final mode.
    pub mode: M,
    /// Last step size proposed by the controller [s] (a good first step for a continuation).
    pub next_step: f64,
}

/// Options of one integration.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Method and step control.
    pub method: Method,
    /// Abandon after this many steps.
    pub max_steps: u64,
    /// First step to try [s] (adaptive only); `None` estimates it.
    pub first_step: Option<f64>,
    /// Largest step allowed [s].
    pub max_step: f64,
}

/// Integrates `system` from `(t0, y0)` in `mode0` to `t_end`, feeding `observer`; adds the
/// work done to `stats`. A [`Stepper`] stepped until [`StepOutcome::Done`].
pub fn integrate<S, O, const N: usize>(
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
    if options.method == Method::Exact {
        return exact::drive(system, options, t0, y0, mode0, t_end, observer, stats);
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { drive_avx2(system, options, t0, y0, mode0, t_end, observer, stats) };
    }
    drive(system, options, t0, y0, mode0, t_end, observer, stats)
}

/// [`drive`] compiled with AVX2 enabled: the state-vector arithmetic of the stages, the error
/// estimate and the dense output (12 lanes = three 4-wide vectors) runs at twice the SSE2 width.
/// [`Stepper::step`] and everything it calls on the hot path are `#[inline(always)]`, so they
/// are compiled into this function. No fused multiply–add is enabled, so the results are
/// bit-identical to [`drive`].
///
/// # Safety
/// The CPU must support AVX2 (`is_x86_feature_detected!("avx2")`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn drive_avx2<S, O, const N: usize>(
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
    drive(system, options, t0, y0, mode0, t_end, observer, stats)
}

/// The loop of [`integrate`]: build a stepper, step it until [`StepOutcome::Done`].
#[inline(always)]
fn drive<S, O, const N: usize>(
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
    let mut stepper = match Stepper::new(system, options, t0, y0, mode0, t_end, observer) {
        Ok(stepper) => stepper,
        Err(e) => {
            // The start was not finite: the one evaluation of the derivative there.
            stats.rhs_evaluations += 1;
            return Err(e);
        }
    };
    let finished = loop {
        match stepper.step(observer) {
            Ok(StepOutcome::Done) => break Ok(()),
            Ok(_) => {}
            Err(e) => break Err(e),
        }
    };
    stats.add(stepper.statistics());
    finished.map(|()| stepper.end_point())
}

#[cfg(test)]
mod tests {
    use super::stepper::Tolerances;
    use super::*;

    /// y'' = −y from (1, 0) with a guard `c − y ≥ 0` just below the crest: the solution pokes
    /// above c for a phase of 2·acos(c) only, much less than one step at a loose tolerance.
    struct Crest {
        level: f64,
    }

    impl HybridSystem<2> for Crest {
        type Mode = u8;
        fn derivatives(&self, _t: f64, y: &[f64; 2], _m: &u8, dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
        fn mode_end_time(&self, _m: &u8) -> f64 {
            f64::INFINITY
        }
        fn mode_after_end(&self, _t: f64, _y: &[f64; 2], m: &u8) -> u8 {
            *m
        }
        fn guards(&self, _t: f64, y: &[f64; 2], m: &u8, out: &mut [f64; MAX_GUARDS]) -> usize {
            out[0] = if *m == 0 {
                self.level - y[0]
            } else {
                y[0] - self.level
            };
            1
        }
        fn mode_after_guard(&self, _w: usize, _t: f64, _y: &[f64; 2], m: &u8) -> u8 {
            1 - *m
        }
        fn absolute_tolerance(&self, atol: f64) -> [f64; 2] {
            [atol; 2]
        }
        fn guards_are_affine(&self, _m: &u8) -> bool {
            true
        }
    }

    struct Events(Vec<f64>);
    impl Observer<2, u8> for Events {
        fn next_sample_time(&self) -> f64 {
            f64::INFINITY
        }
        fn sample(&mut self, _t: f64, _y: &[f64; 2], _m: &u8) {}
        fn event(&mut self, e: &Event<2>, _b: &u8, _a: &u8) {
            self.0.push(e.time);
        }
    }

    #[test]
    fn grazing_crossings_shorter_than_a_quarter_step_are_located() {
        // Start just past the crest at t = −0.5 (y = cos t): the crossings of y = c are at
        // t = 2πk ± acos(c), 0.09 apart for c = 0.999, with steps of about 0.5 at rtol 1e-4.
        let level: f64 = 0.999;
        let sys = Crest { level };
        let options = Options {
            method: Method::Dopri5 {
                rtol: 1e-4,
                atol: 1e-8,
            },
            max_steps: 100_000,
            first_step: None,
            max_step: f64::INFINITY,
        };
        let t0: f64 = -0.5;
        let y0 = [t0.cos(), -t0.sin()];
        let mut events = Events(Vec::new());
        let mut stats = Statistics::default();
        let t_end = 4.0 * std::f64::consts::TAU;
        integrate(&sys, &options, t0, y0, 0u8, t_end, &mut events, &mut stats).unwrap();
        let steps_per_period = stats.accepted_steps as f64 / (t_end - t0) * std::f64::consts::TAU;
        assert!(
            steps_per_period < 20.0,
            "steps too small for the test to mean anything"
        );
        let a = level.acos();
        let expected: Vec<f64> = (0..5)
            .flat_map(|k| {
                let c = k as f64 * std::f64::consts::TAU;
                [c - a, c + a]
            })
            .filter(|&t| t > t0 && t < t_end)
            .collect();
        assert_eq!(
            events.0.len(),
            expected.len(),
            "located {:?}, expected {expected:?}",
            events.0
        );
        for (got, want) in events.0.iter().zip(&expected) {
            // The loose solution drifts in phase (≈ 4e-4 per period here); the two crossings of
            // one crest are 0.089 apart, so 1e-2 still tells every crossing from its neighbour.
            assert!(
                (got - want).abs() < 1e-2,
                "crossing at {got}, expected {want}"
            );
        }
    }

    /// y'' = −y from (1, 0), so y = cos t: a known switch at t = 1 (the mode's end time; the
    /// vector field is the same on both sides) and a guard y − 0.5 ≥ 0 that first crosses at
    /// t = π/3 (then 0.5 − y ≥ 0, crossing back at 5π/3).
    struct Oscillator {
        affine: bool,
    }

    #[derive(Debug, Clone, Copy, PartialEq)]
    struct OscMode {
        switched: bool,
        below: bool,
    }

    impl HybridSystem<2> for Oscillator {
        type Mode = OscMode;
        fn derivatives(&self, _t: f64, y: &[f64; 2], _m: &OscMode, dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
        fn mode_end_time(&self, m: &OscMode) -> f64 {
            if m.switched {
                f64::INFINITY
            } else {
                1.0
            }
        }
        fn mode_after_end(&self, _t: f64, _y: &[f64; 2], m: &OscMode) -> OscMode {
            OscMode {
                switched: true,
                ..*m
            }
        }
        fn guards(&self, _t: f64, y: &[f64; 2], m: &OscMode, out: &mut [f64; MAX_GUARDS]) -> usize {
            out[0] = if m.below { 0.5 - y[0] } else { y[0] - 0.5 };
            1
        }
        fn guards_are_affine(&self, _m: &OscMode) -> bool {
            self.affine
        }
        fn mode_after_guard(&self, _w: usize, _t: f64, _y: &[f64; 2], m: &OscMode) -> OscMode {
            OscMode {
                below: !m.below,
                ..*m
            }
        }
        fn absolute_tolerance(&self, atol: f64) -> [f64; 2] {
            [atol; 2]
        }
    }

    /// Keeps the located events (time, guard, mode before, mode after) and the samples.
    struct Recorder<M> {
        next: f64,
        every: f64,
        samples: Vec<(f64, f64)>,
        events: Vec<(f64, usize, M, M)>,
    }

    impl<M> Recorder<M> {
        fn new(every: f64) -> Self {
            Self {
                next: 0.0,
                every,
                samples: Vec::new(),
                events: Vec::new(),
            }
        }
    }

    impl<const N: usize, M: Copy> Observer<N, M> for Recorder<M> {
        fn next_sample_time(&self) -> f64 {
            self.next
        }
        fn sample(&mut self, t: f64, y: &[f64; N], _m: &M) {
            self.samples.push((t, y[0]));
            self.next += self.every;
        }
        fn event(&mut self, e: &Event<N>, before: &M, after: &M) {
            self.events.push((e.time, e.guard, *before, *after));
        }
    }

    fn dopri(rtol: f64, atol: f64) -> Options {
        Options {
            method: Method::Dopri5 { rtol, atol },
            max_steps: 100_000,
            first_step: None,
            max_step: f64::INFINITY,
        }
    }

    /// Steps `stepper` to the end; returns the outcomes other than `Accepted` and `Rejected`
    /// and the number of those two.
    fn run_outcomes<S: HybridSystem<2>, O: Observer<2, S::Mode>>(
        stepper: &mut Stepper<'_, S, 2>,
        observer: &mut O,
    ) -> (Vec<StepOutcome>, usize, usize) {
        let (mut outcomes, mut accepted, mut rejected) = (Vec::new(), 0, 0);
        loop {
            match stepper.step(observer).unwrap() {
                StepOutcome::Accepted => accepted += 1,
                StepOutcome::Rejected { error_norm } => {
                    assert!(error_norm > 1.0, "rejected with norm {error_norm}");
                    rejected += 1;
                }
                StepOutcome::Done => {
                    outcomes.push(StepOutcome::Done);
                    return (outcomes, accepted, rejected);
                }
                other => outcomes.push(other),
            }
        }
    }

    #[test]
    fn stepper_lands_on_the_switch_locates_the_guard_and_ends_done() {
        let crossing = std::f64::consts::FRAC_PI_3;
        for affine in [true, false] {
            let sys = Oscillator { affine };
            let mode0 = OscMode {
                switched: false,
                below: false,
            };
            let mut rec = Recorder::new(0.25);
            let options = dopri(1e-12, 1e-14);
            let mut stepper =
                Stepper::new(&sys, &options, 0.0, [1.0, 0.0], mode0, 2.0, &mut rec).unwrap();
            assert_eq!(
                rec.samples,
                vec![(0.0, 1.0)],
                "the sample at t0 is delivered by new()"
            );
            let (outcomes, accepted, _) = run_outcomes(&mut stepper, &mut rec);
            assert_eq!(outcomes.len(), 3, "affine {affine}: {outcomes:?}");
            assert_eq!(outcomes[0], StepOutcome::LandedOnSwitch { time: 1.0 });
            match outcomes[1] {
                StepOutcome::GuardCrossed { time, guard } => {
                    assert_eq!(guard, 0);
                    assert!(
                        (time - crossing).abs() < 1e-9,
                        "affine {affine}: crossing at {time}, expected π/3 = {crossing}"
                    );
                }
                other => panic!("expected a guard crossing, got {other:?}"),
            }
            assert_eq!(outcomes[2], StepOutcome::Done);
            assert_eq!(stepper.time(), 2.0);
            assert_eq!(
                *stepper.mode(),
                OscMode {
                    switched: true,
                    below: true
                }
            );
            assert!((stepper.state()[0] - 2f64.cos()).abs() < 1e-10);
            assert_eq!(
                stepper.step(&mut rec).unwrap(),
                StepOutcome::Done,
                "Done stays Done"
            );

            let stats = stepper.statistics();
            // Landing on the switch and reaching the crossing are accepted steps too.
            assert_eq!(stats.accepted_steps, accepted as u64 + 2);
            assert_eq!((stats.switches_landed, stats.events_located), (1, 1));
            // The observer saw the event with both modes, and every sample on the grid.
            assert_eq!(rec.events.len(), 1);
            let (t_ev, guard, before, after) = rec.events[0];
            assert_eq!((guard, before.below, after.below), (0, false, true));
            assert!(before.switched && after.switched && (t_ev - crossing).abs() < 1e-9);
            assert_eq!(rec.samples.len(), 9);
            for &(t, y) in &rec.samples {
                assert!((y - t.cos()).abs() < 1e-10, "sample at {t}: {y}");
            }
        }
    }

    #[test]
    fn stepper_corrects_a_mode_that_does_not_fit_the_start() {
        let sys = Oscillator { affine: true };
        let wrong = OscMode {
            switched: false,
            below: true,
        };
        let mut rec = Recorder::new(f64::INFINITY);
        rec.next = f64::INFINITY;
        let options = dopri(1e-8, 1e-10);
        let mut stepper =
            Stepper::new(&sys, &options, 0.0, [1.0, 0.0], wrong, 0.5, &mut rec).unwrap();
        assert_eq!(
            stepper.step(&mut rec).unwrap(),
            StepOutcome::ModeCorrected {
                time: 0.0,
                guard: 0
            }
        );
        assert!(!stepper.mode().below);
        assert!(rec.events.is_empty(), "a correction is not a located event");
    }

    #[test]
    fn fixed_step_rk4_lands_exactly_on_the_switch() {
        let sys = Oscillator { affine: true };
        let mode0 = OscMode {
            switched: false,
            below: false,
        };
        let options = Options {
            method: Method::Rk4 { h: 0.03 },
            ..dopri(0.0, 0.0)
        };
        let mut rec = Recorder::new(f64::INFINITY);
        rec.next = f64::INFINITY;
        let mut stepper =
            Stepper::new(&sys, &options, 0.0, [1.0, 0.0], mode0, 2.0, &mut rec).unwrap();
        let (outcomes, accepted, rejected) = run_outcomes(&mut stepper, &mut rec);
        assert_eq!(rejected, 0);
        assert_eq!(outcomes[0], StepOutcome::LandedOnSwitch { time: 1.0 });
        assert!(
            matches!(outcomes[1], StepOutcome::GuardCrossed { time, .. } if (time - std::f64::consts::FRAC_PI_3).abs() < 1e-6)
        );
        assert_eq!(outcomes[2], StepOutcome::Done);
        // `Accepted`: 33 whole steps before the switch (the one cut to land on t = 1 is the
        // `LandedOnSwitch`), one after it (the step cut at the crossing, t = 1.047, is the
        // `GuardCrossed`), then 31 whole steps and the one cut to land on t = 2.
        assert_eq!(accepted, 33 + 1 + 31 + 1);
        assert_eq!(stepper.statistics().accepted_steps, 68);
        assert_eq!(stepper.step_size(), 0.03);
    }

    /// The oscillator with its state padded with zeros to `N` components; `ACTIVE` is what
    /// `active_states` reports.
    struct Padded<const ACTIVE: usize>;

    impl<const N: usize, const ACTIVE: usize> HybridSystem<N> for Padded<ACTIVE> {
        type Mode = ();
        fn derivatives(&self, _t: f64, y: &[f64; N], _m: &(), dy: &mut [f64; N]) {
            *dy = [0.0; N];
            dy[0] = y[1];
            dy[1] = -y[0];
        }
        fn mode_end_time(&self, _m: &()) -> f64 {
            f64::INFINITY
        }
        fn mode_after_end(&self, _t: f64, _y: &[f64; N], _m: &()) {}
        fn guards(&self, _t: f64, _y: &[f64; N], _m: &(), _out: &mut [f64; MAX_GUARDS]) -> usize {
            0
        }
        fn mode_after_guard(&self, _w: usize, _t: f64, _y: &[f64; N], _m: &()) {}
        fn absolute_tolerance(&self, atol: f64) -> [f64; N] {
            [atol; N]
        }
        fn active_states(&self) -> usize {
            ACTIVE
        }
    }

    fn run_padded<const N: usize, const ACTIVE: usize>() -> (Statistics, EndPoint<N, ()>) {
        let mut y0 = [0.0; N];
        y0[0] = 1.0;
        let mut stats = Statistics::default();
        let mut rec = Recorder::new(f64::INFINITY);
        rec.next = f64::INFINITY;
        let end = integrate(
            &Padded::<ACTIVE>,
            &dopri(1e-7, 1e-9),
            0.0,
            y0,
            (),
            20.0,
            &mut rec,
            &mut stats,
        )
        .unwrap();
        (stats, end)
    }

    #[test]
    fn zero_padding_with_active_states_gives_the_unpadded_integration() {
        let (stats2, end2) = run_padded::<2, 2>();
        let (stats4, end4) = run_padded::<4, 2>();
        assert_eq!(stats2, stats4);
        assert_eq!(end2.time, end4.time);
        assert_eq!(end2.next_step.to_bits(), end4.next_step.to_bits());
        assert_eq!(end2.state[0].to_bits(), end4.state[0].to_bits());
        assert_eq!(end2.state[1].to_bits(), end4.state[1].to_bits());
        assert_eq!(&end4.state[2..], &[0.0, 0.0]);
        // Dividing by N = 4 instead would halve the mean square and lengthen the steps.
        let (stats44, _) = run_padded::<4, 4>();
        assert!(
            stats44.accepted_steps < stats4.accepted_steps,
            "{stats44:?} vs {stats4:?}"
        );
    }

    /// A run-up: θ' = ω, ω' = a(1 + ½ sin θ), so θ grows without bound; `cap` is returned by
    /// `relative_scale_cap`.
    struct RunUp {
        cap: [f64; 2],
    }

    impl HybridSystem<2> for RunUp {
        type Mode = ();
        fn derivatives(&self, _t: f64, y: &[f64; 2], _m: &(), dy: &mut [f64; 2]) {
            dy[0] = y[1];
            dy[1] = 100.0 * (1.0 + 0.5 * y[0].sin());
        }
        fn mode_end_time(&self, _m: &()) -> f64 {
            f64::INFINITY
        }
        fn mode_after_end(&self, _t: f64, _y: &[f64; 2], _m: &()) {}
        fn guards(&self, _t: f64, _y: &[f64; 2], _m: &(), _out: &mut [f64; MAX_GUARDS]) -> usize {
            0
        }
        fn mode_after_guard(&self, _w: usize, _t: f64, _y: &[f64; 2], _m: &()) {}
        fn absolute_tolerance(&self, atol: f64) -> [f64; 2] {
            [atol; 2]
        }
        fn relative_scale_cap(&self) -> [f64; 2] {
            self.cap
        }
    }

    #[test]
    fn relative_scale_cap_bounds_the_error_weight() {
        // The weight formula: atol_i + rtol·min(max(|y_i|, |y_new_i|), cap_i).
        let sys = RunUp {
            cap: [1.0, f64::NAN],
        };
        let tol = Tolerances::new(&sys, 1e-3, 1e-6);
        let (y, y_new) = ([-400.0, 300.0], [500.0, -200.0]);
        let norm = tol.error_norm(&[1e-3, 1e-3], &y, &y_new);
        let rms = |w: [f64; 2]| {
            let r = [1e-3 / w[0], 1e-3 / w[1]];
            ((r[0] * r[0] + r[1] * r[1]) / 2.0).sqrt()
        };
        let expected = rms([1e-6 + 1e-3 * 1.0, 1e-6 + 1e-3 * 300.0]); // a NaN cap is no cap
        assert_eq!(norm, expected);
        let uncapped = Tolerances::new(
            &RunUp {
                cap: [f64::INFINITY; 2],
            },
            1e-3,
            1e-6,
        );
        let expected = rms([1e-6 + 1e-3 * 500.0, 1e-6 + 1e-3 * 300.0]);
        assert_eq!(uncapped.error_norm(&[1e-3, 1e-3], &y, &y_new), expected);
    }

    #[test]
    fn capped_relative_scale_keeps_a_growing_angle_accurate() {
        let run = |cap: [f64; 2], rtol: f64| {
            let mut stats = Statistics::default();
            let mut rec = Recorder::new(f64::INFINITY);
            rec.next = f64::INFINITY;
            let end = integrate(
                &RunUp { cap },
                &dopri(rtol, 1e-9),
                0.0,
                [0.0, 0.0],
                (),
                3.0,
                &mut rec,
                &mut stats,
            )
            .unwrap();
            (stats.accepted_steps, end.state[0])
        };
        let (_, reference) = run([1.0; 2], 1e-13);
        let (steps_free, theta_free) = run([f64::INFINITY; 2], 1e-6);
        let (steps_capped, theta_capped) = run([1.0; 2], 1e-6);
        assert!(reference > 400.0, "θ(3) = {reference}: not a run-up");
        let (err_free, err_capped) = (
            (theta_free - reference).abs(),
            (theta_capped - reference).abs(),
        );
        assert!(
            steps_capped > steps_free,
            "{steps_capped} vs {steps_free} steps"
        );
        // Measured: 253 → 692 steps, θ error 1.6e-4 → 3.0e-7 rad.
        assert!(
            err_capped < 1e-2 * err_free,
            "θ error {err_capped:e} capped vs {err_free:e} uncapped"
        );
    }

    #[test]
    fn portable_and_avx2_loops_agree_bit_for_bit() {
        let sys = Crest { level: 0.999 };
        let options = Options {
            method: Method::Dopri5 {
                rtol: 1e-6,
                atol: 1e-9,
            },
            max_steps: 100_000,
            first_step: None,
            max_step: f64::INFINITY,
        };
        let run = |portable: bool| {
            let mut events = Events(Vec::new());
            let mut stats = Statistics::default();
            let (t0, y0) = (-0.5f64, [0.5f64.cos(), 0.5f64.sin()]);
            let end = if portable {
                drive(&sys, &options, t0, y0, 0u8, 20.0, &mut events, &mut stats)
            } else {
                integrate(&sys, &options, t0, y0, 0u8, 20.0, &mut events, &mut stats)
            }
            .unwrap();
            let bits: Vec<u64> = events.0.iter().map(|t| t.to_bits()).collect();
            (
                stats,
                bits,
                end.state.map(f64::to_bits),
                end.next_step.to_bits(),
            )
        };
        let portable = run(true);
        assert!(portable.1.len() >= 4, "too few crossings to compare");
        assert_eq!(portable, run(false));
    }
}
