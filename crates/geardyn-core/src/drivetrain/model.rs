//! The resolved description of a drivetrain: its elements with every value validated, in SI
//! units and radians (docs/drivetrain.md).
//!
//! These are plain data. A case file in either format resolves to a [`Drivetrain`]
//! ([`crate::case`]); [`Drivetrain::from_pair`] turns the pair-format pair into one.
//! [`crate::drivetrain::Assembly`] numbers the degrees of freedom and builds the right-hand side,
//! the linearisation, the static state and the energy from it — the mechanics is written once,
//! there.
//!
//! Element references are indices into the element lists, checked when the drivetrain is built
//! ([`Drivetrain::validate`]); names are kept for messages and output columns.

use crate::geometry::PairGeometry;
use crate::mesh::{MeshForceLaw, MeshPhase, StiffnessModel};
use serde::Serialize;

/// A body of the drivetrain: a gear or a rotor (by index into its list).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum BodyRef {
    /// `gears[i]`.
    Gear(usize),
    /// `rotors[i]`.
    Rotor(usize),
}

/// Linear bearing of a gear centre: a spring–damper along x and along y (the pair format's
/// bearing type, shared).
pub use crate::dynamics::Bearing;

/// A gear body: rotation ψ and, when it has bearings, the lateral motion (x, y) of its centre.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gear {
    /// Element name (`[gears.NAME]`; `pinion` / `gear` for a pair-format case).
    pub name: String,
    /// Number of teeth z [-].
    pub teeth: u32,
    /// Mass m [kg].
    pub mass: f64,
    /// Moment of inertia about the mass centre I [kg·m²].
    pub inertia: f64,
    /// Mass eccentricity ρ [m].
    pub eccentricity: f64,
    /// Initial angle of the eccentricity β [rad], in the gear's own sense.
    pub eccentricity_phase: f64,
    /// Geometric eccentricity (runout) e [m] of the pitch circle's centre.
    pub runout: f64,
    /// Initial angle of the runout γ [rad], in the gear's own sense.
    pub runout_phase: f64,
    /// Base radius r_b [m]: the lever arm of its meshes.
    pub base_radius: f64,
    /// Pitch radius r [m].
    pub pitch_radius: f64,
    /// Bearings of the centre; `None` for `lateral = false` (ψ only, centre fixed).
    pub bearing: Option<Bearing>,
}

/// A rotor: a rigid inertia with rotation only (motor rotor, load, flywheel).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rotor {
    /// Element name.
    pub name: String,
    /// Moment of inertia I [kg·m²].
    pub inertia: f64,
}

/// A torsional shaft between two bodies of the same sense.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Shaft {
    /// Element name.
    pub name: String,
    /// First body a.
    pub a: BodyRef,
    /// Second body b.
    pub b: BodyRef,
    /// Torsional stiffness k_t [N·m/rad].
    pub stiffness: f64,
    /// Torsional damping c_t [N·m·s/rad].
    pub damping: f64,
}

/// An external spur mesh between a driver gear and a driven gear.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mesh {
    /// Element name.
    pub name: String,
    /// Driver gear (index into `gears`).
    pub driver: usize,
    /// Driven gear (index into `gears`).
    pub driven: usize,
    /// Angle γ of the centre line from the driver's centre to the driven's, from +X
    /// counter-clockwise [rad].
    pub centre_line: f64,
    /// Involute geometry of the pair (driver = `pinion`, driven = `gear`); its operating
    /// pressure angle is the angle between the line of action and the normal of the centre line.
    pub geometry: PairGeometry,
    /// Stiffness model k_m(u).
    pub stiffness: StiffnessModel,
    /// Backlash and mesh damping (m_e of this pair).
    pub law: MeshForceLaw,
    /// What drives the stiffness wave: the driver's nominal rotation (time) or its actual angle.
    pub phase: MeshPhase,
    /// Mesh position at zero driver angle [mesh cycles] (`phase_offset`).
    pub phase_offset: f64,
}

/// A motor's torque law (torque +T_M in its body's sense).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum MotorLaw {
    /// T_M = `torque` [N·m].
    ConstantTorque {
        /// Torque [N·m].
        torque: f64,
    },
    /// The body's angle is prescribed, ψ = reference angle (its equation is dropped).
    ConstantSpeed {
        /// Set speed Ω [rad/s] (at t = 0 when ramped).
        speed: f64,
    },
    /// Kloss's law T_M = 2·T_b·s_b·σ/(s_b² + σ²), σ = (Ω_s − ψ̇)/Ω_s.
    Induction {
        /// Synchronous speed Ω_s [rad/s].
        synchronous_speed: f64,
        /// Breakdown (pull-out) torque T_b [N·m].
        breakdown_torque: f64,
        /// Breakdown slip s_b [-].
        breakdown_slip: f64,
    },
    /// T_M = T_stall·(1 − ψ̇/Ω_0).
    Dc {
        /// Stall torque [N·m].
        stall_torque: f64,
        /// No-load speed Ω_0 [rad/s].
        no_load_speed: f64,
    },
    /// T_M = clamp(k_p·e + k_i·∫e dt, ±T_max), e = Ω_ref − ψ̇; the integral is frozen while the
    /// torque is at a limit and e pushes further into it (one extra state).
    Pi {
        /// Set speed Ω_ref [rad/s] (at t = 0 when ramped).
        speed: f64,
        /// Proportional gain k_p [N·m·s/rad].
        kp: f64,
        /// Integral gain k_i [N·m/rad].
        ki: f64,
        /// Torque limit T_max [N·m].
        torque_limit: f64,
    },
}

/// A linear ramp of a motor's set speed: from its `speed` at t = 0 to `to_speed` at `time`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ramp {
    /// Speed reached at the end of the ramp [rad/s].
    pub to_speed: f64,
    /// Duration of the ramp [s] (> 0).
    pub time: f64,
}

/// A motor on a body.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Motor {
    /// Element name.
    pub name: String,
    /// The body it drives (sense +1).
    pub on: BodyRef,
    /// Torque law.
    pub law: MotorLaw,
    /// Set-speed ramp (`constant_speed` and `pi` only).
    pub ramp: Option<Ramp>,
    /// Initial speed [rad/s] (`initial_speed_rpm`), where the law has no speed of its own.
    pub initial_speed: Option<f64>,
}

/// A load's braking-torque law (torque −T_L in its body's sense).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum LoadLaw {
    /// T_L = `torque` [N·m].
    Constant {
        /// Torque [N·m].
        torque: f64,
    },
    /// T_L = T_rated·ψ̇·|ψ̇|/Ω_rated².
    Quadratic {
        /// Rated torque [N·m].
        rated_torque: f64,
        /// Rated speed Ω_rated [rad/s].
        rated_speed: f64,
    },
    /// T_L(ψ̇) linear between the points (speed [rad/s] increasing, torque [N·m]), clamped at the
    /// ends.
    Table {
        /// Speeds [rad/s], strictly increasing.
        speeds: Vec<f64>,
        /// Torques [N·m].
        torques: Vec<f64>,
    },
    /// The constant motor torque times the train's ratio to this body (Π R_driven/R_driver);
    /// resolved to that constant [N·m] when the drivetrain is built.
    Balanced {
        /// The resolved torque [N·m].
        torque: f64,
    },
}

/// A load on a body.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Load {
    /// Element name.
    pub name: String,
    /// The body it brakes.
    pub on: BodyRef,
    /// Torque law.
    pub law: LoadLaw,
}

/// A planar, parallel-axis drivetrain assembled from elements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Drivetrain {
    /// Gravitational acceleration g [m/s²] along −y.
    pub gravity: f64,
    /// Gear bodies.
    pub gears: Vec<Gear>,
    /// Rotors.
    pub rotors: Vec<Rotor>,
    /// Shafts.
    pub shafts: Vec<Shaft>,
    /// Meshes.
    pub meshes: Vec<Mesh>,
    /// Motors (at most one drives the reference speed).
    pub motors: Vec<Motor>,
    /// Loads.
    pub loads: Vec<Load>,
    /// The mesh whose period sets the output grid (`simulation.grid_mesh`; index into `meshes`).
    pub grid_mesh: usize,
}
