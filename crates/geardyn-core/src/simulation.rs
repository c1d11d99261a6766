//! One run of a drivetrain: initial state, transient, and the kept window sampled on the
//! output grid (docs/model.md §7, docs/drivetrain.md §3).
//!
//! The output grid is `t_k = t_window + k·T_m/N` for `k = 0 … round(duration·N/T_m) − 1`,
//! where `t_window = t0 + transient` and T_m is the nominal mesh period of the grid mesh; with
//! `simulation.signal_sample_rate` f_s it is `t_k = t_window + k/f_s`, `k < round(duration·f_s)`
//! (the integrator's dense output gives every sample either way). The
//! run integrates once, straight through the transient and the window, to
//! `t_window + count·T_m/N`: a whole number of sample intervals, so that a continuation can
//! start exactly where the run ended.
//!
//! The integrator works on fixed-size state arrays. A drivetrain's state is padded with zeros to
//! the next of a few sizes (12, 16, 24, 32, 48, 64, 96, 128; the paper's pair is exactly 12), so
//! the stepping loop is compiled for a handful of sizes only; padding does not enter the error
//! norm. Everything outside the integrator sees the state as a slice of its real length.
//!
//! Samples and located contact events go to a [`SampleSink`]; [`Recorder`] keeps them all (for
//! `geardyn run`), a sweep uses a sink that keeps only statistics, so memory stays flat.

use crate::drivetrain::{Assembly, MeshState, Modes, StartKind, StaticError, Unrolled, MAX_MESHES};
use crate::dynamics::{GearPair, InitialState, SimulationSettings};
use crate::integrator::{
    self, Event, HybridSystem, IntegrationError, Observer, Options, Statistics,
};
use crate::mesh::Contact;

/// One sample as a sink sees it.
#[derive(Debug, Clone, Copy)]
pub struct SampleRef<'a> {
    /// Time [s].
    pub t: f64,
    /// State (length n_states; see [`crate::drivetrain::assembly`]).
    pub state: &'a [f64],
    /// Every mesh's quantities, in mesh order.
    pub meshes: &'a [MeshState],
    /// The grid mesh's quantities (the pair's only mesh).
    pub mesh: &'a MeshState,
    /// The grid mesh's contact state.
    pub contact: Contact,
    /// Index of the grid mesh in `meshes`.
    pub grid_mesh: usize,
}

/// Receives the kept window's samples and the located contact events.
pub trait SampleSink {
    /// Sample `index` of the output grid.
    fn sample(&mut self, index: usize, sample: &SampleRef<'_>);
    /// A located backlash crossing of mesh `mesh` at `t` [s] with DTE `dte` [m] (any time,
    /// transient included).
    fn contact_event(
        &mut self,
        _mesh: usize,
        _t: f64,
        _dte: f64,
        _before: Contact,
        _after: Contact,
    ) {
    }
}

/// Where a run starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    /// Start time [s].
    pub time: f64,
    /// Start state (length n_states).
    pub state: Vec<f64>,
    /// First step to try [s].
    pub first_step: Option<f64>,
}

/// Where a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct EndState {
    /// Final time [s].
    pub time: f64,
    /// Final state (length n_states).
    pub state: Vec<f64>,
    /// Final modes.
    pub modes: Modes,
    /// Last step size proposed by the controller [s] (a good first step for a continuation).
    pub next_step: f64,
}

/// What a run returns besides its samples.
#[derive(Debug, Clone)]
pub struct RunEnd {
    /// Final time, state and modes.
    pub end: EndState,
    /// Integrator statistics.
    pub statistics: Statistics,
    /// Number of samples delivered.
    pub samples: usize,
}

/// Why a run could not be done.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum RunError {
    /// The integration failed.
    #[error(transparent)]
    Integration(#[from] IntegrationError),
    /// The initial state does not exist.
    #[error(transparent)]
    Static(#[from] StaticError),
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

/// A prepared run of one drivetrain with one set of settings.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The assembled drivetrain.
    pub assembly: Assembly,
    /// Run settings.
    pub settings: SimulationSettings,
    /// How the run starts.
    pub start: StartKind,
}

impl Simulation {
    /// Prepares a run of the pair-format pair (its `"rest"` is the nominal rotation,
    /// undeflected).
    pub fn new(pair: &GearPair, settings: &SimulationSettings) -> Self {
        let start = match settings.initial_state {
            InitialState::Static => StartKind::Static,
            InitialState::Rest => StartKind::Nominal,
        };
        Self::of(Assembly::of_pair(pair), settings, start)
    }

    /// Prepares a run of an assembled drivetrain. [`Method::Auto`](crate::dynamics::Method::Auto)
    /// becomes the exact method when the drivetrain is linear between switches
    /// ([`Assembly::linear_between_switches`]), else Dormand–Prince.
    pub fn of(assembly: Assembly, settings: &SimulationSettings, start: StartKind) -> Self {
        let mut settings = settings.clone();
        if settings.method == crate::dynamics::Method::Auto {
            settings.method = if assembly.linear_between_switches() {
                crate::dynamics::Method::Exact
            } else {
                crate::dynamics::Method::Dopri5
            };
        }
        Self {
            assembly,
            settings,
            start,
        }
    }

    /// Number of first-order states.
    pub fn n_states(&self) -> usize {
        self.assembly.n_states
    }

    /// Nominal mesh period of the grid mesh T_m [s].
    pub fn mesh_period(&self) -> f64 {
        self.assembly.grid_mesh_period()
    }

    /// Nominal mesh frequency of the grid mesh f_m [Hz].
    pub fn mesh_frequency(&self) -> f64 {
        1.0 / self.mesh_period()
    }

    /// Teeth of the grid mesh's driver and driven gear (the pair's z1, z2).
    pub fn grid_mesh_teeth(&self) -> (u32, u32) {
        let dt = &self.assembly.drivetrain;
        let m = &dt.meshes[dt.grid_mesh];
        (dt.gears[m.driver].teeth, dt.gears[m.driven].teeth)
    }

    /// Static force of the grid mesh k̄·(δ − b0) [N] in the static state (the pair's T1/R1);
    /// NaN when there is no static state.
    pub fn static_mesh_force(&self) -> f64 {
        self.static_mesh_forces()[self.assembly.drivetrain.grid_mesh]
    }

    /// Static force k̄·(δ − b0) [N] of every mesh in the static state; NaN when there is none.
    pub fn static_mesh_forces(&self) -> Vec<f64> {
        let meshes = &self.assembly.drivetrain.meshes;
        let Ok(y) = self.assembly.static_state() else {
            return vec![f64::NAN; meshes.len()];
        };
        let modes = self.assembly.modes_at(0.0, &y);
        meshes
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let dte = self.assembly.mesh_state(k, 0.0, &y, &modes.meshes()[k]).dte;
                m.stiffness.mean() * (dte - m.law.backlash)
            })
            .collect()
    }

    /// Nominal speed of the driving body at t = 0 [rad/s] (the pair's ω1).
    pub fn reference_speed(&self) -> f64 {
        self.assembly.reference.speed
    }

    /// The initial state chosen by the settings, at t = 0.
    pub fn default_start(&self) -> Result<Start, StaticError> {
        Ok(Start {
            time: 0.0,
            state: self.assembly.initial_state(self.start)?,
            first_step: None,
        })
    }

    /// The output grid of a run started at `t0`: N = `samples_per_mesh_period` samples per
    /// mesh period, or with `signal_sample_rate` f_s the data-acquisition grid of interval
    /// 1/f_s and round(duration·f_s) samples.
    pub fn grid(&self, t0: f64) -> OutputGrid {
        let (interval, count) = match self.settings.signal.sample_rate {
            Some(fs) => (1.0 / fs, (self.settings.duration * fs).round() as usize),
            None => {
                let n = self.settings.samples_per_mesh_period as f64;
                let tm = self.mesh_period();
                (tm / n, (self.settings.duration * n / tm).round() as usize)
            }
        };
        OutputGrid {
            first: t0 + self.settings.transient,
            interval,
            count,
        }
    }

    /// True when the output grid is the mesh grid (N samples per mesh period), on which the
    /// Poincaré sections lie; false with `signal_sample_rate`.
    pub fn on_mesh_grid(&self) -> bool {
        self.settings.signal.sample_rate.is_none()
    }

    /// Integrator options of these settings.
    pub fn options(&self, first_step: Option<f64>) -> Options {
        let tm = self.mesh_period();
        let method = match self.settings.method {
            crate::dynamics::Method::Dopri5 | crate::dynamics::Method::Auto => {
                integrator::Method::Dopri5 {
                    rtol: self.settings.rtol,
                    atol: self.settings.atol,
                }
            }
            crate::dynamics::Method::Rk4 {
                steps_per_mesh_period,
            } => integrator::Method::Rk4 {
                h: tm / steps_per_mesh_period as f64,
            },
            crate::dynamics::Method::Exact => integrator::Method::Exact,
        };
        Options {
            method,
            max_steps: self.settings.max_steps,
            first_step,
            max_step: 0.25 * tm,
        }
    }

    /// Runs from the settings' initial state.
    pub fn run<K: SampleSink>(&self, sink: &mut K) -> Result<RunEnd, RunError> {
        let start = self.default_start()?;
        self.run_from(start, sink)
    }

    /// Runs from `start`, delivering the kept window to `sink`.
    pub fn run_from<K: SampleSink>(&self, start: Start, sink: &mut K) -> Result<RunEnd, RunError> {
        let options = self.options(start.first_step);
        self.run_with_options(start, &options, sink)
    }

    /// Runs from `start` with explicit integrator options.
    pub fn run_with_options<K: SampleSink>(
        &self,
        start: Start,
        options: &Options,
        sink: &mut K,
    ) -> Result<RunEnd, RunError> {
        assert_eq!(
            start.state.len(),
            self.n_states(),
            "start state of the wrong length"
        );
        let a = &self.assembly;
        // One mesh between two gears on bearings and nothing else (the paper's pair, 12 states;
        // concentric, one or both gears eccentric): the same right-hand side with its element
        // loops unrolled.
        if let Some(pair) = Unrolled::<1, 2, 0>::new(a) {
            return self.run_sized::<12, _, K>(&pair, start, options, sink);
        }
        if let Some(pair) = Unrolled::<1, 1, 1>::new(a) {
            return self.run_sized::<12, _, K>(&pair, start, options, sink);
        }
        if let Some(pair) = Unrolled::<1, 0, 2>::new(a) {
            return self.run_sized::<12, _, K>(&pair, start, options, sink);
        }
        self.run_general(start, options, sink)
    }

    /// Any other assembly, by its number of states, with the sink behind a `dyn` reference:
    /// the integrator (its largest function, ~100 kB of code each) is compiled once per size
    /// rather than once per size and sink type — 8 copies instead of 8 per sink in the library,
    /// again in its unit-test build and in each test crate with a sink of its own — for one
    /// indirect call per output sample. The unrolled pair above keeps its sink inlined.
    fn run_general(
        &self,
        start: Start,
        options: &Options,
        sink: &mut dyn SampleSink,
    ) -> Result<RunEnd, RunError> {
        let a = &self.assembly;
        match self.n_states() {
            0..=12 => self.run_sized::<12, _, _>(a, start, options, sink),
            13..=16 => self.run_sized::<16, _, _>(a, start, options, sink),
            17..=24 => self.run_sized::<24, _, _>(a, start, options, sink),
            25..=32 => self.run_sized::<32, _, _>(a, start, options, sink),
            33..=48 => self.run_sized::<48, _, _>(a, start, options, sink),
            49..=64 => self.run_sized::<64, _, _>(a, start, options, sink),
            65..=96 => self.run_sized::<96, _, _>(a, start, options, sink),
            _ => self.run_sized::<128, _, _>(a, start, options, sink),
        }
    }

    fn run_sized<const N: usize, S: HybridSystem<N, Mode = Modes>, K: SampleSink + ?Sized>(
        &self,
        system: &S,
        start: Start,
        options: &Options,
        sink: &mut K,
    ) -> Result<RunEnd, RunError> {
        let n = self.n_states();
        let mut y0 = [0.0; N];
        y0[..n].copy_from_slice(&start.state);
        let grid = self.grid(start.time);
        let modes = self.assembly.modes_at(start.time, &start.state);
        let placeholder = MeshState::default();
        let mut adaptor = Adaptor {
            assembly: &self.assembly,
            grid,
            next: 0,
            sink,
            meshes: [placeholder; MAX_MESHES],
            grid_mesh: self.assembly.drivetrain.grid_mesh,
        };
        let mut statistics = Statistics::default();
        let end = integrator::integrate(
            system,
            options,
            start.time,
            y0,
            modes,
            grid.end(),
            &mut adaptor,
            &mut statistics,
        )?;
        Ok(RunEnd {
            end: EndState {
                time: end.time,
                state: end.state[..n].to_vec(),
                modes: end.mode,
                next_step: end.next_step,
            },
            statistics,
            samples: adaptor.next,
        })
    }
}

struct Adaptor<'a, K: ?Sized> {
    assembly: &'a Assembly,
    grid: OutputGrid,
    next: usize,
    sink: &'a mut K,
    meshes: [MeshState; MAX_MESHES],
    grid_mesh: usize,
}

impl<K: SampleSink + ?Sized, const N: usize> Observer<N, Modes> for Adaptor<'_, K> {
    #[inline]
    fn next_sample_time(&self) -> f64 {
        if self.next < self.grid.count {
            self.grid.time(self.next)
        } else {
            f64::INFINITY
        }
    }

    fn sample(&mut self, t: f64, y: &[f64; N], modes: &Modes) {
        let k = self.assembly.n_meshes();
        self.assembly.mesh_states(t, y, modes, &mut self.meshes);
        let mesh = &self.meshes[self.grid_mesh];
        let sample = SampleRef {
            t,
            state: &y[..self.assembly.n_states],
            meshes: &self.meshes[..k],
            mesh,
            contact: mesh.contact,
            grid_mesh: self.grid_mesh,
        };
        self.sink.sample(self.next, &sample);
        self.next += 1;
    }

    fn event(&mut self, event: &Event<N>, before: &Modes, after: &Modes) {
        for (k, (b, a)) in before.meshes().iter().zip(after.meshes()).enumerate() {
            if b.contact != a.contact {
                let dte = self.assembly.mesh_state(k, event.time, &event.state, a).dte;
                self.sink
                    .contact_event(k, event.time, dte, b.contact, a.contact);
            }
        }
    }
}

/// A located contact change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Mesh index.
    pub mesh: usize,
    /// Time [s].
    pub t: f64,
    /// DTE there [m] (±b0 up to the root-finding resolution).
    pub dte: f64,
    /// Contact before.
    pub before: Contact,
    /// Contact after.
    pub after: Contact,
}

/// Empty arrays with room for a record's samples, their pages faulted in already
/// ([`Recorder::adopt`]). A [`Recorder`] that reserves its arrays itself writes each page first
/// as the samples come, and a page fault costs the integrating thread a few microseconds on a
/// virtual machine: ~0.8 ms of the paper case's run for its 1.3 MB. Made on another thread,
/// which is idle while the transient integrates, they cost the run nothing.
#[derive(Debug, Default)]
pub struct RecordRoom {
    times: Vec<f64>,
    states: Vec<f64>,
    meshes: Vec<MeshState>,
}

impl RecordRoom {
    /// Room for `samples` samples of `assembly`'s states and meshes, written once.
    pub fn new(samples: usize, assembly: &Assembly) -> Self {
        Self {
            times: written_room(samples, 0.0),
            states: written_room(samples * assembly.n_states, 0.0),
            meshes: written_room(samples * assembly.n_meshes(), MeshState::default()),
        }
    }
}

/// An empty vector with room for `n` values, every slot of it written with `fill` (so its
/// pages are in memory). `fill` goes through `black_box`: an allocation followed by zeros that
/// the compiler can see is turned into a zeroed allocation (`calloc`), which fresh pages satisfy
/// without touching them.
fn written_room<T: Copy>(n: usize, fill: T) -> Vec<T> {
    let fill = std::hint::black_box(fill);
    let mut v = Vec::with_capacity(n);
    for slot in v.spare_capacity_mut() {
        slot.write(fill);
    }
    v
}

/// A sink that keeps every sample and event, in flat arrays.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    n_states: usize,
    n_meshes: usize,
    grid_mesh: usize,
    times: Vec<f64>,
    states: Vec<f64>,
    meshes: Vec<MeshState>,
    /// Located contact changes.
    pub events: Vec<ContactEvent>,
    /// Samples to reserve room for at the first sample (when the sizes are known).
    expected: usize,
}

impl Recorder {
    /// A recorder that reserves room for `samples` samples at once, instead of growing (and
    /// copying) its arrays as they come.
    pub fn with_capacity(samples: usize) -> Self {
        Self {
            expected: samples,
            ..Self::default()
        }
    }

    /// Takes `room`'s arrays for its own. Before the first sample they are used as they are
    /// where they have the room for the samples expected (else the first sample reserves more,
    /// as it would have without them); later, the samples so far are moved into them if they
    /// have the room for all the samples expected, and they are left unused if not.
    pub fn adopt(&mut self, mut room: RecordRoom) {
        if self.times.is_empty() {
            (self.times, self.states, self.meshes) = (room.times, room.states, room.meshes);
            return;
        }
        let n = self.expected.max(self.times.len());
        let fits = room.times.capacity() >= n
            && room.states.capacity() >= n * self.n_states
            && room.meshes.capacity() >= n * self.n_meshes;
        if fits {
            room.times.extend_from_slice(&self.times);
            room.states.extend_from_slice(&self.states);
            room.meshes.extend_from_slice(&self.meshes);
            (self.times, self.states, self.meshes) = (room.times, room.states, room.meshes);
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Sample `i`.
    pub fn sample(&self, i: usize) -> SampleRef<'_> {
        let meshes = &self.meshes[i * self.n_meshes..(i + 1) * self.n_meshes];
        let mesh = &meshes[self.grid_mesh];
        SampleRef {
            t: self.times[i],
            state: &self.states[i * self.n_states..(i + 1) * self.n_states],
            meshes,
            mesh,
            contact: mesh.contact,
            grid_mesh: self.grid_mesh,
        }
    }

    /// The samples in order.
    pub fn samples(&self) -> impl ExactSizeIterator<Item = SampleRef<'_>> + '_ {
        (0..self.len()).map(|i| self.sample(i))
    }

    /// Sample times [s].
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The grid mesh's DTE samples [m].
    pub fn dte(&self) -> Vec<f64> {
        self.samples().map(|s| s.mesh.dte).collect()
    }
}

impl SampleSink for Recorder {
    fn sample(&mut self, _index: usize, s: &SampleRef<'_>) {
        if self.times.is_empty() {
            self.n_states = s.state.len();
            self.n_meshes = s.meshes.len();
            self.grid_mesh = s.grid_mesh;
            self.times.reserve(self.expected);
            self.states.reserve(self.expected * self.n_states);
            self.meshes.reserve(self.expected * self.n_meshes);
        }
        self.times.push(s.t);
        self.states.extend_from_slice(s.state);
        self.meshes.extend_from_slice(s.meshes);
    }
    fn contact_event(&mut self, mesh: usize, t: f64, dte: f64, before: Contact, after: Contact) {
        self.events.push(ContactEvent {
            mesh,
            t,
            dte,
            before,
            after,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;

    #[test]
    fn an_adopted_room_is_recorded_into_in_place_and_records_the_same() {
        let mut case = Case::paper();
        case.simulation.duration = 0.004;
        let sim = Simulation::new(case.pair.as_ref().unwrap(), &case.simulation);
        let count = sim.grid(0.0).count;
        let mut plain = Recorder::with_capacity(count);
        sim.run(&mut plain).unwrap();
        assert_eq!(plain.len(), count);

        let room = RecordRoom::new(count, &sim.assembly);
        let at = |r: &RecordRoom| (r.times.as_ptr(), r.states.as_ptr(), r.meshes.as_ptr());
        let before = at(&room);
        let mut rec = Recorder::with_capacity(count);
        rec.adopt(room);
        sim.run(&mut rec).unwrap();
        let after = (rec.times.as_ptr(), rec.states.as_ptr(), rec.meshes.as_ptr());
        assert_eq!(after, before, "the record's arrays were reallocated");
        assert_eq!(rec.times, plain.times);
        assert_eq!(rec.states, plain.states);
        assert_eq!(rec.meshes, plain.meshes);
        assert_eq!(rec.events, plain.events);

        // Too small a room is replaced at the first sample, with the same record.
        let mut small = Recorder::with_capacity(count);
        small.adopt(RecordRoom::new(count / 2, &sim.assembly));
        sim.run(&mut small).unwrap();
        assert_eq!(small.states, plain.states);

        // A room that comes after some samples takes them over; too small, it is left unused.
        let mut late = Recorder::with_capacity(count);
        let mut sink = Half {
            rec: &mut late,
            room: Some(RecordRoom::new(count, &sim.assembly)),
            at: count / 3,
        };
        sim.run(&mut sink).unwrap();
        assert_eq!(late.times, plain.times);
        assert_eq!(late.states, plain.states);
        assert_eq!(late.meshes, plain.meshes);
        let mut ignored = Recorder::with_capacity(count);
        let mut sink = Half {
            rec: &mut ignored,
            room: Some(RecordRoom::new(count - 1, &sim.assembly)),
            at: count / 3,
        };
        sim.run(&mut sink).unwrap();
        assert_eq!(ignored.states, plain.states);
    }

    /// Records into `rec`, handing it `room` at sample `at`.
    struct Half<'r> {
        rec: &'r mut Recorder,
        room: Option<RecordRoom>,
        at: usize,
    }

    impl SampleSink for Half<'_> {
        fn sample(&mut self, index: usize, s: &SampleRef<'_>) {
            if index == self.at {
                let room = self.room.take().unwrap();
                let fits = room.times.capacity() >= self.rec.expected;
                let before = self.rec.states.as_ptr();
                self.rec.adopt(room);
                assert_eq!(self.rec.states.as_ptr() != before, fits, "fits: {fits}");
            }
            self.rec.sample(index, s);
        }
        fn contact_event(&mut self, mesh: usize, t: f64, dte: f64, b: Contact, a: Contact) {
            self.rec.contact_event(mesh, t, dte, b, a);
        }
    }
}
