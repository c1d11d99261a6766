//! One run of the gear pair: initial state, transient, and the kept window sampled on the
//! output grid of docs/model.md §7.
//!
//! The output grid is `t_k = t_window + k·T_m/N` for `k = 0 … round(duration·N/T_m) − 1`,
//! where `t_window = t0 + transient`. The run integrates once, straight through the transient
//! and the window, to `t_window + count·T_m/N`: a whole number of sample intervals, so that a
//! continuation can start exactly where the run ended.
//!
//! Samples and located contact events go to a [`SampleSink`]; [`Recorder`] keeps them all (for
//! `geardyn run`), a sweep uses a sink that keeps only statistics, so memory stays flat.

use crate::dynamics::{
    initial_state, Equations, GearPair, MeshState, Mode, SimulationSettings, State,
};
use crate::integrator::{
    self, EndPoint, Event, HybridSystem, IntegrationError, Observer, Options, Statistics,
    MAX_GUARDS,
};
use crate::mesh::{Contact, MeshPhase};

impl HybridSystem<12> for Equations {
    type Mode = Mode;

    #[inline(always)]
    fn derivatives(&self, t: f64, y: &State, mode: &Mode, dy: &mut State) {
        Equations::derivatives(self, t, y, mode, dy)
    }

    fn mode_end_time(&self, mode: &Mode) -> f64 {
        match self.phase {
            MeshPhase::Time if mode.segment.end.is_finite() => {
                self.time_of_mesh_position(mode.segment.end)
            }
            _ => f64::INFINITY,
        }
    }

    fn mode_after_end(&self, _t: f64, _y: &State, mode: &Mode) -> Mode {
        Mode {
            contact: mode.contact,
            segment: self.stiffness.next_segment(&mode.segment),
        }
    }

    #[inline]
    fn guards(&self, t: f64, y: &State, mode: &Mode, out: &mut [f64; MAX_GUARDS]) -> usize {
        let dte = self.dte(y);
        let b0 = self.law.backlash;
        let mut n = match mode.contact {
            Contact::Drive => {
                out[0] = dte - b0;
                1
            }
            Contact::Separated => {
                out[0] = b0 - dte;
                out[1] = dte + b0;
                2
            }
            Contact::Back => {
                out[0] = -b0 - dte;
                1
            }
        };
        if self.phase == MeshPhase::Angle && mode.segment.end.is_finite() {
            let u = self.mesh_position(t, y);
            out[n] = mode.segment.end - u;
            out[n + 1] = u - mode.segment.start;
            n += 2;
        }
        n
    }

    /// δ ∓ b0 is linear in the state; the angle-driven mesh position is linear in t and θ1.
    #[inline(always)]
    fn guards_are_affine(&self, _mode: &Mode) -> bool {
        true
    }

    fn mode_after_guard(&self, which: usize, t: f64, y: &State, mode: &Mode) -> Mode {
        let contact_guards = if mode.contact == Contact::Separated {
            2
        } else {
            1
        };
        if which < contact_guards {
            let contact = match (mode.contact, which) {
                (Contact::Drive, _) | (Contact::Back, _) => Contact::Separated,
                (Contact::Separated, 0) => Contact::Drive,
                (Contact::Separated, _) => Contact::Back,
            };
            Mode {
                contact,
                segment: mode.segment,
            }
        } else if which == contact_guards {
            Mode {
                contact: mode.contact,
                segment: self.stiffness.next_segment(&mode.segment),
            }
        } else {
            // The pinion turned backwards out of its segment (angle-driven mesh only).
            Mode {
                contact: mode.contact,
                segment: self.stiffness.segment_at(self.mesh_position(t, y)),
            }
        }
    }

    fn absolute_tolerance(&self, atol: f64) -> State {
        // atol is a length [m]; angles are weighed by their arc length on the base circle and
        // velocities by the mesh circular frequency, so every component is judged in metres.
        let (r1, r2) = self.base_radii();
        let w = self.mesh_circular_frequency();
        let mut tol = [
            atol,
            atol,
            atol / r1,
            atol,
            atol,
            atol / r2,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ];
        for i in 0..6 {
            tol[i + 6] = tol[i] * w;
        }
        tol
    }
}

/// Receives the kept window's samples and the located contact events.
pub trait SampleSink {
    /// Sample `index` of the output grid at time `t` [s].
    fn sample(&mut self, index: usize, t: f64, state: &State, mesh: &MeshState, contact: Contact);
    /// A located backlash crossing at `t` [s] with DTE `dte` [m] (any time, transient included).
    fn contact_event(&mut self, _t: f64, _dte: f64, _before: Contact, _after: Contact) {}
}

/// Where a run starts.
#[derive(Debug, Clone, Copy)]
pub struct Start {
    /// Start time [s].
    pub time: f64,
    /// Start state.
    pub state: State,
    /// First step to try [s].
    pub first_step: Option<f64>,
}

/// What a run returns besides its samples.
#[derive(Debug, Clone, Copy)]
pub struct RunEnd {
    /// Final time, state and mode.
    pub end: EndPoint<12, Mode>,
    /// Integrator statistics.
    pub statistics: Statistics,
    /// Number of samples delivered.
    pub samples: usize,
}

/// The output grid of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputGrid {
    /// Time of the first sample [s].
    pub first: f64,
    /// Sample interval T_m/N [s].
    pub interval: f64,
    /// Number of samples.
    pub count: usize,
}

impl OutputGrid {
    /// Time of sample `k` [s].
    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        self.first + k as f64 * self.interval
    }
    /// End of the window: one interval past the last sample [s].
    pub fn end(&self) -> f64 {
        self.time(self.count)
    }
}

/// A prepared run of one pair with one set of settings.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Right-hand side.
    pub equations: Equations,
    /// The pair.
    pub pair: GearPair,
    /// Run settings.
    pub settings: SimulationSettings,
}

impl Simulation {
    /// Prepares a run.
    pub fn new(pair: &GearPair, settings: &SimulationSettings) -> Self {
        Self {
            equations: Equations::new(pair),
            pair: pair.clone(),
            settings: settings.clone(),
        }
    }

    /// The initial state chosen by the settings, at t = 0.
    pub fn default_start(&self) -> Start {
        Start {
            time: 0.0,
            state: initial_state(&self.pair, self.settings.initial_state),
            first_step: None,
        }
    }

    /// The output grid of a run started at `t0`.
    pub fn grid(&self, t0: f64) -> OutputGrid {
        let n = self.settings.samples_per_mesh_period as f64;
        let tm = self.pair.mesh_period();
        let count = (self.settings.duration * n / tm).round() as usize;
        OutputGrid {
            first: t0 + self.settings.transient,
            interval: tm / n,
            count,
        }
    }

    /// Integrator options of these settings.
    pub fn options(&self, first_step: Option<f64>) -> Options {
        let tm = self.pair.mesh_period();
        let method = match self.settings.method {
            crate::dynamics::Method::Dopri5 => integrator::Method::Dopri5 {
                rtol: self.settings.rtol,
                atol: self.settings.atol,
            },
            crate::dynamics::Method::Rk4 {
                steps_per_mesh_period,
            } => integrator::Method::Rk4 {
                h: tm / steps_per_mesh_period as f64,
            },
        };
        Options {
            method,
            max_steps: self.settings.max_steps,
            first_step,
            max_step: 0.25 * tm,
        }
    }

    /// Runs from the settings' initial state.
    pub fn run<K: SampleSink>(&self, sink: &mut K) -> Result<RunEnd, IntegrationError> {
        self.run_from(self.default_start(), sink)
    }

    /// Runs from `start`, delivering the kept window to `sink`.
    pub fn run_from<K: SampleSink>(
        &self,
        start: Start,
        sink: &mut K,
    ) -> Result<RunEnd, IntegrationError> {
        self.run_with_options(start, &self.options(start.first_step), sink)
    }

    /// Runs from `start` with explicit integrator options.
    pub fn run_with_options<K: SampleSink>(
        &self,
        start: Start,
        options: &Options,
        sink: &mut K,
    ) -> Result<RunEnd, IntegrationError> {
        let grid = self.grid(start.time);
        let mode = self.equations.mode_at(start.time, &start.state);
        let mut adaptor = Adaptor {
            equations: &self.equations,
            grid,
            next: 0,
            sink,
        };
        let mut statistics = Statistics::default();
        let end = integrator::integrate(
            &self.equations,
            options,
            start.time,
            start.state,
            mode,
            grid.end(),
            &mut adaptor,
            &mut statistics,
        )?;
        Ok(RunEnd {
            end,
            statistics,
            samples: adaptor.next,
        })
    }
}

struct Adaptor<'a, K> {
    equations: &'a Equations,
    grid: OutputGrid,
    next: usize,
    sink: &'a mut K,
}

impl<K: SampleSink> Observer<12, Mode> for Adaptor<'_, K> {
    #[inline]
    fn next_sample_time(&self) -> f64 {
        if self.next < self.grid.count {
            self.grid.time(self.next)
        } else {
            f64::INFINITY
        }
    }

    fn sample(&mut self, t: f64, y: &State, mode: &Mode) {
        let mesh = self.equations.mesh_state(t, y, mode);
        self.sink.sample(self.next, t, y, &mesh, mode.contact);
        self.next += 1;
    }

    fn event(&mut self, event: &Event<12>, before: &Mode, after: &Mode) {
        if before.contact != after.contact {
            self.sink.contact_event(
                event.time,
                self.equations.dte(&event.state),
                before.contact,
                after.contact,
            );
        }
    }
}

/// One recorded sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// State.
    pub state: State,
    /// Mesh quantities (δ, δ̇, k, c, F_m).
    pub mesh: MeshState,
    /// Contact state.
    pub contact: Contact,
}

/// A located contact change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Time [s].
    pub t: f64,
    /// DTE there [m] (±b0 up to the root-finding resolution).
    pub dte: f64,
    /// Contact before.
    pub before: Contact,
    /// Contact after.
    pub after: Contact,
}

/// A sink that keeps every sample and event.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// Samples of the kept window.
    pub samples: Vec<Sample>,
    /// Located contact changes.
    pub events: Vec<ContactEvent>,
}

impl Recorder {
    /// The DTE samples [m].
    pub fn dte(&self) -> Vec<f64> {
        self.samples.iter().map(|s| s.mesh.dte).collect()
    }
}

impl SampleSink for Recorder {
    fn sample(&mut self, _index: usize, t: f64, state: &State, mesh: &MeshState, contact: Contact) {
        self.samples.push(Sample {
            t,
            state: *state,
            mesh: *mesh,
            contact,
        });
    }
    fn contact_event(&mut self, t: f64, dte: f64, before: Contact, after: Contact) {
        self.events.push(ContactEvent {
            t,
            dte,
            before,
            after,
        });
    }
}
