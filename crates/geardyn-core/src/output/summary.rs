//! `summary.json`: statistics of a run over its kept window, the derived quantities, the solver's
//! statistics and the resolved case.

use crate::analysis::{AnalysisError, SignalStats};
use crate::case::Case;
use crate::dynamics::DerivedQuantities;
use crate::integrator::Statistics;
use crate::simulation::{Recorder, RunEnd, Simulation};
use crate::sweep::per_mesh::MeshSteadyState;
use serde::Serialize;

/// Statistics of the four bearing forces [N].
#[derive(Debug, Clone, Serialize)]
pub struct BearingForceStats {
    /// Pinion bearing, x.
    pub fx1: SignalStats,
    /// Pinion bearing, y.
    pub fy1: SignalStats,
    /// Gear bearing, x.
    pub fx2: SignalStats,
    /// Gear bearing, y.
    pub fy2: SignalStats,
}

/// The kept window.
#[derive(Debug, Clone, Serialize)]
pub struct Window {
    /// First sample time [s].
    pub start: f64,
    /// End of the window (one interval past the last sample) [s].
    pub end: f64,
    /// Sample interval [s].
    pub interval: f64,
    /// Number of samples.
    pub samples: usize,
}

/// Integrator work and settings.
#[derive(Debug, Clone, Serialize)]
pub struct Solver {
    /// Method name.
    pub method: String,
    /// Relative tolerance [-].
    pub rtol: f64,
    /// Absolute tolerance [m].
    pub atol: f64,
    /// Step and evaluation counts.
    pub statistics: Statistics,
    /// Share of attempted steps that were rejected [-].
    pub rejected_fraction: f64,
    /// Wall time of the integration [s].
    pub wall_time_s: f64,
}

/// Everything in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// geardyn version.
    pub geardyn_version: &'static str,
    /// Case name.
    pub case: String,
    /// Case file.
    pub source: String,
    /// DTE δ [m].
    pub dte: SignalStats,
    /// Mesh force F_m [N].
    pub mesh_force: SignalStats,
    /// Dynamic factor max(F_m)/(T1/R1) [-].
    pub dynamic_factor: f64,
    /// Bearing forces [N] (pair-format pair).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bearing_force: Option<BearingForceStats>,
    /// Located crossings of |δ| = b0 over the whole run, transient included (the kept
    /// window's impact statistics are in `steady_state.contact`).
    pub located_crossings: usize,
    /// Kept window.
    pub window: Window,
    /// Derived quantities (pair-format pair).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub derived: Option<DerivedQuantities>,
    /// Per-mesh and per-body statistics (`meshes.<mesh>`, `bodies.<body>`; drivetrain format).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub elements: Option<ElementStats>,
    /// Solver statistics.
    pub solver: Solver,
    /// The resolved case (every key, defaults filled in).
    pub resolved_case: toml::Table,
    /// Steady-state analysis: spectrum orders, Poincaré period, impact regime (set by
    /// `geardyn run` through [`RunSummary::with_steady_state`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steady_state: Option<crate::sweep::single::RunSteadyState>,
}

/// The sampled signals whose statistics `summary.json` holds: the grid mesh's DTE and force
/// and, for a pair-format pair, its four bearing forces, each at every kept sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Signals {
    /// DTE δ [m].
    pub dte: Vec<f64>,
    /// Mesh force F_m [N].
    pub mesh_force: Vec<f64>,
    /// Bearing forces fx1, fy1, fx2, fy2 [N] (pair-format pair).
    pub bearing: Option<[Vec<f64>; 4]>,
}

impl Signals {
    /// The time-series columns ([`crate::output::timeseries::Columns::pair`]) that hold the
    /// signals of a pair, in the order [`Signals::from_pair_columns`] takes them.
    pub const PAIR_COLUMNS: [&'static str; 6] = [
        "dte",
        "mesh_force",
        "bearing_fx1",
        "bearing_fy1",
        "bearing_fx2",
        "bearing_fy2",
    ];

    /// The signals evaluated on the samples of `rec` (with the bearing forces if `pair`).
    pub fn of(sim: &Simulation, rec: &Recorder, pair: bool) -> Self {
        let column = |f: &dyn Fn(&crate::simulation::SampleRef) -> f64| -> Vec<f64> {
            rec.samples().map(|s| f(&s)).collect()
        };
        let bearing = |i: usize| {
            column(&|s| {
                let (fx, fy) = sim.assembly.bearing_force(i / 2, s.state);
                if i % 2 == 0 {
                    fx
                } else {
                    fy
                }
            })
        };
        Self {
            dte: rec.dte(),
            mesh_force: column(&|s| s.mesh.force),
            bearing: pair.then(|| [bearing(0), bearing(1), bearing(2), bearing(3)]),
        }
    }

    /// The signals of a pair from its time-series columns [`Signals::PAIR_COLUMNS`], in that
    /// order (the same numbers as [`Signals::of`]: the columns are the same functions of the
    /// same samples).
    pub fn from_pair_columns(columns: Vec<Vec<f64>>) -> Self {
        let [dte, mesh_force, fx1, fy1, fx2, fy2]: [Vec<f64>; 6] = columns
            .try_into()
            .expect("the six columns of Signals::PAIR_COLUMNS");
        Self {
            dte,
            mesh_force,
            bearing: Some([fx1, fy1, fx2, fy2]),
        }
    }
}

impl Solver {
    /// The solver section of a run of `sim` that ended with `end` after `wall_time_s`; the
    /// method is the one used (`"auto"` resolved).
    pub fn of(sim: &Simulation, end: &RunEnd, wall_time_s: f64) -> Self {
        let st = &end.statistics;
        Self {
            method: match sim.settings.method {
                crate::dynamics::Method::Dopri5 => "dopri5".into(),
                crate::dynamics::Method::Rk4 { .. } => "rk4".into(),
                crate::dynamics::Method::Exact => "exact".into(),
                crate::dynamics::Method::Auto => "auto".into(),
            },
            rtol: sim.settings.rtol,
            atol: sim.settings.atol,
            statistics: *st,
            rejected_fraction: st.rejected_steps as f64
                / (st.accepted_steps + st.rejected_steps).max(1) as f64,
            wall_time_s,
        }
    }
}

impl RunSummary {
    /// Builds the summary of a recorded run from its `signals` and `solver` section.
    pub fn new(
        case: &Case,
        source: &str,
        resolved: &toml::Table,
        sim: &Simulation,
        rec: &Recorder,
        signals: &Signals,
        solver: Solver,
    ) -> Result<Self, AnalysisError> {
        let grid = sim.grid(0.0);
        let mesh_force = SignalStats::of(&signals.mesh_force)?;
        let pair = case.pair.as_ref();
        let static_force = match pair {
            Some(p) => p.static_mesh_force(),
            None => sim.static_mesh_force(),
        };
        let bearing_force = match &signals.bearing {
            Some([fx1, fy1, fx2, fy2]) => Some(BearingForceStats {
                fx1: SignalStats::of(fx1)?,
                fy1: SignalStats::of(fy1)?,
                fx2: SignalStats::of(fx2)?,
                fy2: SignalStats::of(fy2)?,
            }),
            None => None,
        };
        let elements = match pair {
            Some(_) => None,
            None => Some(ElementStats::of(sim, rec)?),
        };
        Ok(Self {
            geardyn_version: env!("CARGO_PKG_VERSION"),
            case: case.name.clone(),
            source: source.to_string(),
            dte: SignalStats::of(&signals.dte)?,
            dynamic_factor: if static_force > 0.0 {
                mesh_force.max / static_force
            } else {
                f64::NAN
            },
            mesh_force,
            bearing_force,
            located_crossings: rec.events.len(),
            window: Window {
                start: grid.first,
                end: grid.end(),
                interval: grid.interval,
                samples: rec.len(),
            },
            derived: pair.map(DerivedQuantities::of),
            elements,
            solver,
            resolved_case: resolved.clone(),
            steady_state: None,
        })
    }

    /// The summary with the steady-state analysis added.
    /// Each mesh's period is the grid mesh's, counted in that mesh's periods.
    pub fn with_steady_state(mut self, s: crate::sweep::single::RunSteadyState) -> Self {
        if let Some(e) = self.elements.as_mut() {
            let p = s.stats.period.period_mesh_periods;
            for m in e.meshes.values_mut() {
                let fm = m.mesh_frequency_hz;
                m.steady_state.set_period(p, s.mesh_frequency_hz, fm);
            }
        }
        self.steady_state = Some(s);
        self
    }
}

/// Statistics of one mesh over the kept window.
#[derive(Debug, Clone, Serialize)]
pub struct MeshStats {
    /// DTE δ [m].
    pub dte: SignalStats,
    /// Mesh force F_m [N].
    pub mesh_force: SignalStats,
    /// Nominal mesh frequency f_m = z_driver·Ω_driver/2π [Hz] at the speed that sets the output
    /// grid (the grid mesh's `mesh_frequency_hz`, scaled by the speed ratio and teeth).
    pub mesh_frequency_hz: f64,
    /// Regime, dynamic factor, period and spectrum orders of this mesh.
    pub steady_state: MeshSteadyState,
}

/// Statistics of one body over the kept window.
#[derive(Debug, Clone, Serialize)]
pub struct BodyStats {
    /// Total speed ψ̇ [rad/s].
    pub speed: SignalStats,
}

/// Per-element statistics of a drivetrain run (docs/drivetrain.md §3): `meshes.<mesh>`,
/// `bodies.<body>`.
#[derive(Debug, Clone, Serialize)]
pub struct ElementStats {
    /// Each mesh by name.
    pub meshes: std::collections::BTreeMap<String, MeshStats>,
    /// Each body by name.
    pub bodies: std::collections::BTreeMap<String, BodyStats>,
    /// Load sharing of each planetary set by name (absent without sets).
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub planetary: std::collections::BTreeMap<String, LoadSharing>,
}

/// How the planets of a set share the load over the kept window (docs/drivetrain.md §5).
#[derive(Debug, Clone, Serialize)]
pub struct LoadSharing {
    /// Each planet's mean sun–planet mesh force over the mean of all planets' [-] (1 each
    /// for equal sharing).
    pub sun_mesh_force_share: Vec<f64>,
    /// The same for the ring–planet meshes [-].
    pub ring_mesh_force_share: Vec<f64>,
    /// Load-sharing factor: the largest planet's mean sun–planet mesh force over the mean [-].
    pub load_sharing_factor: f64,
    /// The same for the ring–planet meshes [-].
    pub ring_load_sharing_factor: f64,
}

impl LoadSharing {
    /// From the mean mesh forces [N] of the set's sun and ring meshes, planet by planet.
    pub fn of(sun: &[f64], ring: &[f64]) -> LoadSharing {
        let shares = |f: &[f64]| {
            let mean = f.iter().sum::<f64>() / f.len() as f64;
            f.iter().map(|x| x / mean).collect::<Vec<f64>>()
        };
        let (s, r) = (shares(sun), shares(ring));
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        LoadSharing {
            load_sharing_factor: max(&s),
            ring_load_sharing_factor: max(&r),
            sun_mesh_force_share: s,
            ring_mesh_force_share: r,
        }
    }
}

impl ElementStats {
    /// The statistics of every mesh and body of `sim` in the recorded run `rec`.
    pub fn of(sim: &Simulation, rec: &Recorder) -> Result<Self, AnalysisError> {
        let a = &sim.assembly;
        let dt = &a.drivetrain;
        let mut meshes = std::collections::BTreeMap::new();
        let static_forces = sim.static_mesh_forces();
        for (k, m) in dt.meshes.iter().enumerate() {
            let dte: Vec<f64> = rec.samples().map(|s| s.meshes[k].dte).collect();
            let force: Vec<f64> = rec.samples().map(|s| s.meshes[k].force).collect();
            // z·|ratio| of the driver, relative to the grid mesh's: f_m scales with it.
            let fm = sim.mesh_frequency() * a.mesh_order(k) / a.mesh_order(dt.grid_mesh);
            meshes.insert(
                m.name.clone(),
                MeshStats {
                    dte: SignalStats::of(&dte)?,
                    mesh_force: SignalStats::of(&force)?,
                    mesh_frequency_hz: fm,
                    steady_state: MeshSteadyState::of(sim, rec, k, fm, static_forces[k])?,
                },
            );
        }
        let mut bodies = std::collections::BTreeMap::new();
        for (i, body) in dt.bodies().enumerate() {
            let speed: Vec<f64> = rec
                .samples()
                .map(|s| a.body_speed(i, s.t, s.state))
                .collect();
            bodies.insert(
                dt.body_label(body).to_string(),
                BodyStats {
                    speed: SignalStats::of(&speed)?,
                },
            );
        }
        let mean = |k: usize| meshes[&dt.meshes[k].name].mesh_force.mean;
        let planetary = dt
            .planetary
            .iter()
            .map(|set| {
                let sun: Vec<f64> = set.sun_meshes.iter().map(|&k| mean(k)).collect();
                let ring: Vec<f64> = set.ring_meshes.iter().map(|&k| mean(k)).collect();
                (set.name.clone(), LoadSharing::of(&sun, &ring))
            })
            .collect();
        Ok(Self {
            meshes,
            bodies,
            planetary,
        })
    }
}
