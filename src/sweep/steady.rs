//! Steady-state analysis of one run, computed while it runs: DTE and mesh-force statistics,
//! the Poincaré section, the period of the response, the impact regime and the dynamic factor.
//!
//! [`SteadySink`] is a [`SampleSink`] whose memory does not grow with the record except for
//! the Poincaré points (one per section period): a sweep of thousands of points keeps no time
//! history. `geardyn run` replays its recorded samples through the same sink, so the single run
//! and every sweep point are analysed by the same code.
//!
//! # Poincaré section
//! The section is taken once per forcing period P of the nominal rotation: every mesh period
//! ([`Section::Mesh`]), every pinion revolution (z1 mesh periods) or every gear revolution
//! (z2 mesh periods). The nominal mesh position `u = t/T_m` (in mesh cycles, t = 0 at mesh
//! phase 0) is known at every sample; the section point of a crossing `u/P ∈ ℤ` is the output
//! sample nearest to it. A sweep that uses whole mesh periods for transient and window puts the
//! mesh section exactly at the start of a double-tooth zone.
//!
//! # Period and tolerance
//! [`classify_periodicity`] tests n = 1 … `max_period` with relative tolerance `rel_tol` on the
//! spread of each coordinate (δ, δ̇): defaults 16 and 1e-3, comfortably above the integrator's
//! error (rtol 1e-8) and the residue of a decayed transient, far below a genuine 2T splitting.

use crate::analysis::{
    classify_periodicity, ContactCounts, ContactStatistics, Periodicity, SignalStats,
};
use crate::mesh::Contact;
use crate::simulation::{SampleRef, SampleSink, Simulation};
use serde::{Deserialize, Serialize};

/// When the Poincaré section samples the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Section {
    /// Once per mesh period T_m.
    Mesh,
    /// Once per pinion revolution (z1 mesh periods).
    Pinion,
    /// Once per gear revolution (z2 mesh periods).
    Gear,
}

impl Section {
    /// Section period in mesh periods for a pair with `z1`, `z2` teeth.
    pub fn mesh_periods(self, z1: u32, z2: u32) -> u32 {
        match self {
            Section::Mesh => 1,
            Section::Pinion => z1,
            Section::Gear => z2,
        }
    }
    /// Name used in files.
    pub fn name(self) -> &'static str {
        match self {
            Section::Mesh => "mesh",
            Section::Pinion => "pinion",
            Section::Gear => "gear",
        }
    }
}

/// How the period of the response is detected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeriodTest {
    /// Section.
    pub section: Section,
    /// Largest period tested, in section periods [-].
    pub max_period: usize,
    /// Relative tolerance on each coordinate's spread [-].
    pub rel_tol: f64,
}

impl Default for PeriodTest {
    fn default() -> Self {
        Self {
            section: Section::Mesh,
            max_period: 16,
            rel_tol: 1e-3,
        }
    }
}

/// The steady-state statistics of one run over its kept window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyState {
    /// DTE δ [m].
    pub dte: SignalStats,
    /// Largest mesh force [N].
    pub mesh_force_max: f64,
    /// Dynamic factor max(F_m)/F_static [-] (F_static = T1/R1); NaN without load.
    pub dynamic_factor: f64,
    /// Contact and impacts.
    pub contact: ContactStatistics,
    /// How the period was detected.
    pub period_test: PeriodTest,
    /// Period of the response on the section.
    pub periodicity: Periodicity,
    /// `"1T"`, `"2T"`, …, `"aperiodic"`.
    pub period_label: String,
    /// Number of Poincaré points.
    pub poincare_points: usize,
    /// Poincaré points (δ [m], δ̇ [m/s]).
    #[serde(skip)]
    pub poincare: Vec<[f64; 2]>,
}

/// Streaming analysis of the kept window; see the [module docs](self).
#[derive(Debug, Clone)]
pub struct SteadySink {
    window_start: f64,
    mesh_period: f64,
    samples_per_section: f64,
    section_periods: f64,
    static_force: f64,
    test: PeriodTest,
    n: usize,
    mean: f64,
    m2: f64,
    sum_sq: f64,
    min: f64,
    max: f64,
    grid_mesh: usize,
    force_max: f64,
    separated: usize,
    back: usize,
    drive: usize,
    drive_impacts: usize,
    back_impacts: usize,
    poincare: Vec<[f64; 2]>,
}

impl SteadySink {
    /// A sink for a run of `sim` started at `t0` [s].
    pub fn new(sim: &Simulation, t0: f64, test: PeriodTest) -> Self {
        let grid = sim.grid(t0);
        let (za, zb) = sim.grid_mesh_teeth();
        let p = test.section.mesh_periods(za, zb) as f64;
        Self {
            window_start: grid.first,
            mesh_period: sim.mesh_period(),
            grid_mesh: sim.assembly.drivetrain.grid_mesh,
            samples_per_section: p * sim.settings.samples_per_mesh_period as f64,
            section_periods: p,
            static_force: sim.static_mesh_force(),
            test,
            n: 0,
            mean: 0.0,
            m2: 0.0,
            sum_sq: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            force_max: f64::NEG_INFINITY,
            separated: 0,
            back: 0,
            drive: 0,
            drive_impacts: 0,
            back_impacts: 0,
            poincare: Vec::new(),
        }
    }

    /// Whether a sample at `t` [s] is the one nearest a section crossing.
    #[inline]
    fn on_section(&self, t: f64) -> bool {
        let v = t / (self.mesh_period * self.section_periods);
        let d = (v - v.round()) * self.samples_per_section;
        (-0.5..0.5).contains(&d)
    }

    /// The statistics of the window.
    ///
    /// # Errors
    /// A message if the window holds no sample or a non-finite one.
    pub fn finish(self) -> Result<SteadyState, String> {
        if self.n == 0 {
            return Err("the kept window holds no sample".into());
        }
        if !(self.min.is_finite() && self.max.is_finite() && self.mean.is_finite()) {
            return Err("the DTE is not finite in the kept window".into());
        }
        let n = self.n as f64;
        let dte = SignalStats {
            min: self.min,
            max: self.max,
            mean: self.mean.clamp(self.min, self.max),
            p2p: self.max - self.min,
            rms: (self.sum_sq / n).sqrt(),
            std: (self.m2 / n).max(0.0).sqrt(),
        };
        let duration = n * self.mesh_period / (self.samples_per_section / self.section_periods);
        let contact = ContactStatistics::from_counts(
            ContactCounts {
                drive: self.drive,
                separated: self.separated,
                back: self.back,
                drive_impacts: self.drive_impacts,
                back_impacts: self.back_impacts,
            },
            duration,
            self.mesh_period,
        )
        .map_err(|e| format!("contact statistics: {e}"))?;
        let periodicity = if self.poincare.len() >= 2 {
            classify_periodicity(&self.poincare, self.test.max_period, self.test.rel_tol)
                .map_err(|e| format!("period detection: {e}"))?
        } else {
            Periodicity::QuasiPeriodicOrChaotic
        };
        let period_label = if self.poincare.len() >= 2 {
            periodicity.label()
        } else {
            "too_short".into()
        };
        Ok(SteadyState {
            dte,
            mesh_force_max: self.force_max,
            dynamic_factor: if self.static_force != 0.0 {
                self.force_max / self.static_force
            } else {
                f64::NAN
            },
            contact,
            period_test: self.test,
            periodicity,
            period_label,
            poincare_points: self.poincare.len(),
            poincare: self.poincare,
        })
    }
}

impl SampleSink for SteadySink {
    #[inline]
    fn sample(&mut self, _index: usize, s: &SampleRef<'_>) {
        let (t, mesh, contact) = (s.t, s.mesh, s.contact);
        let x = mesh.dte;
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.sum_sq += x * x;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        self.force_max = self.force_max.max(mesh.force);
        match contact {
            Contact::Drive => self.drive += 1,
            Contact::Separated => self.separated += 1,
            Contact::Back => self.back += 1,
        }
        if self.on_section(t) {
            self.poincare.push([mesh.dte, mesh.dte_rate]);
        }
    }

    fn contact_event(&mut self, mesh: usize, t: f64, _dte: f64, before: Contact, after: Contact) {
        if mesh != self.grid_mesh || t < self.window_start || before != Contact::Separated {
            return;
        }
        match after {
            Contact::Drive => self.drive_impacts += 1,
            Contact::Back => self.back_impacts += 1,
            Contact::Separated => {}
        }
    }
}
