//! Resolved physical parameters of the gear pair and of a simulation run, in SI units.
//!
//! These are what the equations of motion read. They are produced from a case file by
//! [`crate::case`], which validates every value first; code that builds them by hand (tests,
//! benchmarks) should start from [`crate::case::Case::paper`] and change fields.

use crate::geometry::PairGeometry;
use crate::mesh::{MeshForceLaw, MeshPhase, StiffnessModel};
use serde::Serialize;

/// One gear body (docs/model.md §1).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GearBody {
    /// Number of teeth z [-].
    pub teeth: u32,
    /// Mass m [kg].
    pub mass: f64,
    /// Moment of inertia about the mass centre I [kg·m²].
    pub inertia: f64,
    /// Mass eccentricity ρ: distance from rotation centre to mass centre [m].
    pub eccentricity: f64,
    /// Initial angle of the mass eccentricity β [rad], in the gear's own sense of rotation.
    pub eccentricity_phase: f64,
    /// Geometric eccentricity (runout) e [m]: offset of the pitch circle's centre from the
    /// rotation centre.
    pub runout: f64,
    /// Initial angle of the runout γ [rad], in the gear's own sense of rotation.
    pub runout_phase: f64,
    /// Base radius R = r_b [m]: the lever arm of the mesh force.
    pub base_radius: f64,
}

/// Bearing support of one gear: a linear spring–damper on each axis.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Bearing {
    /// Stiffness along x [N/m].
    pub stiffness_x: f64,
    /// Stiffness along y [N/m].
    pub stiffness_y: f64,
    /// Damping along x [N·s/m].
    pub damping_x: f64,
    /// Damping along y [N·s/m].
    pub damping_y: f64,
}

impl Bearing {
    /// The same stiffness `k` [N/m] and damping `c` [N·s/m] along x and y.
    pub fn isotropic(k: f64, c: f64) -> Bearing {
        Bearing {
            stiffness_x: k,
            stiffness_y: k,
            damping_x: c,
            damping_y: c,
        }
    }
}

/// The gear pair: bodies, mesh, supports and load.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GearPair {
    /// Driving gear (index 1).
    pub pinion: GearBody,
    /// Driven gear (index 2).
    pub gear: GearBody,
    /// Involute geometry of the pair.
    pub geometry: PairGeometry,
    /// Mesh stiffness model k_m(u).
    pub stiffness: StiffnessModel,
    /// What drives the mesh cycle: time (the paper) or the pinion's actual angle.
    pub mesh_phase: MeshPhase,
    /// Backlash and mesh damping.
    pub mesh: MeshForceLaw,
    /// Pinion bearings.
    pub pinion_bearing: Bearing,
    /// Gear bearings.
    pub gear_bearing: Bearing,
    /// Input torque on the pinion T1 [N·m].
    pub input_torque: f64,
    /// Braking torque on the gear T2 [N·m] (T1·R2/R1 by default).
    pub output_torque: f64,
    /// Nominal input speed ω1 [rad/s].
    pub input_speed: f64,
    /// Gravitational acceleration g [m/s²], acting along −y.
    pub gravity: f64,
}

impl GearPair {
    /// Angle of the line of action: the operating pressure angle α′ [rad] (α for standard gears
    /// at the standard centre distance).
    pub fn line_of_action_angle(&self) -> f64 {
        self.geometry.operating_pressure_angle
    }

    /// Nominal gear speed ω2 = ω1·z1/z2 [rad/s].
    pub fn output_speed(&self) -> f64 {
        self.input_speed * self.pinion.teeth as f64 / self.gear.teeth as f64
    }

    /// Mesh frequency f_m = z1·ω1/(2π) [Hz].
    pub fn mesh_frequency(&self) -> f64 {
        self.pinion.teeth as f64 * self.input_speed / std::f64::consts::TAU
    }

    /// Mesh period T_m = 2π/(z1·ω1) [s].
    pub fn mesh_period(&self) -> f64 {
        1.0 / self.mesh_frequency()
    }

    /// Static mesh force T1/R1 [N].
    pub fn static_mesh_force(&self) -> f64 {
        self.input_torque / self.pinion.base_radius
    }

    /// Equivalent torsional mass m_e = I1·I2/(I2·R1² + I1·R2²) [kg] (centroidal inertias).
    pub fn equivalent_mass(pinion: &GearBody, gear: &GearBody) -> f64 {
        let (i1, i2) = (pinion.inertia, gear.inertia);
        let (r1, r2) = (pinion.base_radius, gear.base_radius);
        i1 * i2 / (i2 * r1 * r1 + i1 * r2 * r2)
    }
}

/// How the run starts (`[simulation] initial_state`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum InitialState {
    /// Static equilibrium at the mean stiffness with ρ = 0, gravity on, drive flank in contact,
    /// θ2 = 0, all velocities zero (docs/model.md §6).
    Static,
    /// All 12 states zero.
    Rest,
}

/// Time integration method (`[simulation] method`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "lowercase", tag = "method")]
pub enum Method {
    /// Adaptive Dormand–Prince 5(4) with dense output and PI step control.
    Dopri5,
    /// Classical fixed-step Runge–Kutta 4 with `steps_per_mesh_period` steps per mesh period.
    Rk4 {
        /// Steps per mesh period [-].
        steps_per_mesh_period: u32,
    },
    /// Exact propagation between stops by each mode's matrix exponential, for cases linear
    /// between switches (docs/model.md §7).
    Exact,
    /// [`Method::Exact`] where the case is linear between switches, else [`Method::Dopri5`]
    /// (decided when the simulation is prepared, [`crate::simulation::Simulation::of`]).
    Auto,
}

/// Settings of one run (`[simulation]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationSettings {
    /// Start-up time discarded before the kept window [s].
    pub transient: f64,
    /// Length of the kept window [s].
    pub duration: f64,
    /// Output samples per mesh period N [-].
    pub samples_per_mesh_period: u32,
    /// Initial state.
    pub initial_state: InitialState,
    /// Relative tolerance of the adaptive integrator [-].
    pub rtol: f64,
    /// Absolute tolerance [m] on displacements and arc lengths R·θ; velocities use atol·2π·f_mesh.
    pub atol: f64,
    /// Integration method.
    pub method: Method,
    /// Upper bound on the number of integrator steps before the run is abandoned.
    pub max_steps: u64,
    /// Write every gear centre's acceleration (`ax`, `ay` columns) into the time series.
    pub accelerations: bool,
    /// The measured-signal keys: sample rate, housing path, noise, indicators.
    pub signal: crate::output::signal::SignalSettings,
}
