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
    /// An external mesh of two gears, or a planet mesh of a planetary set.
    pub kind: MeshKind,
    /// The mesh as separate tooth pairs with their own separations (tip relief, pitch
    /// deviations; [`crate::mesh::pairs`]); `None`: one combined spring.
    #[serde(skip)]
    pub pairs: Option<std::sync::Arc<crate::mesh::ToothPairs>>,
    /// Whether the gears' runout moves the operating centre distance, and with it the
    /// backlash (`centre_distance_variation`; docs/model.md, "Runout").
    pub centre_distance_variation: bool,
}

/// Where a mesh is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshKind {
    /// Two gears turning in opposite senses (`[meshes.NAME]`).
    External,
    /// A sun–planet mesh of planetary set `set` (external; driver the sun, driven the planet).
    Sun {
        /// Index into [`Drivetrain::planetary`].
        set: usize,
    },
    /// A ring–planet mesh of planetary set `set` (internal; driver the ring, driven the planet).
    Ring {
        /// Index into [`Drivetrain::planetary`].
        set: usize,
    },
}

/// A torsional support of a planetary member to the frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Support {
    /// Torsional stiffness k_t [N·m/rad].
    pub stiffness: f64,
    /// Torsional damping c_t [N·m·s/rad].
    pub damping: f64,
}

/// A planetary set (docs/drivetrain.md §5, after Lin & Parker 1999): its sun, ring, carrier and
/// planets are gears of [`Drivetrain::gears`] (named `SET.sun`, `SET.ring`, `SET.carrier`,
/// `SET.p1` …), its 2N planet meshes are meshes of [`Drivetrain::meshes`] (`SET.sp1`, `SET.rp1`,
/// …). The lateral coordinates of every member are taken in axes turning with the carrier at
/// its nominal speed Ω_c (fixed when the carrier does not turn).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanetarySet {
    /// Element name.
    pub name: String,
    /// The sun, ring and carrier (indices into `gears`).
    pub sun: usize,
    /// The ring gear.
    pub ring: usize,
    /// The carrier.
    pub carrier: usize,
    /// The planets, in the order of their angles.
    pub planets: Vec<usize>,
    /// The sun–planet meshes, one per planet (indices into `meshes`).
    pub sun_meshes: Vec<usize>,
    /// The ring–planet meshes.
    pub ring_meshes: Vec<usize>,
    /// Planet position angles ψ_n from +X counter-clockwise [rad].
    pub planet_angles: Vec<f64>,
    /// Tangential position errors of the planet pins e_n [m], positive in the sun's sense.
    pub position_errors: Vec<f64>,
    /// Carrier radius r_c [m] (the carrier's u = r_c·θ).
    pub carrier_radius: f64,
    /// Operating pressure angle α of both meshes [rad].
    pub pressure_angle: f64,
    /// Planet bearing (planet to carrier pin) stiffness k_p [N/m] and damping [N·s/m].
    pub planet_bearing: (f64, f64),
    /// Torsional supports of the sun, ring and carrier.
    pub supports: [Support; 3],
    /// Tooth counts (or, without them, base radii: both only enter as ratios) of the sun, ring
    /// and planet, for the speed ratios [-].
    pub ratio_teeth: [f64; 3],
    /// The member held by its torsional support for the nominal kinematics: 0 sun, 1 ring,
    /// 2 carrier (the first of ring, carrier, sun with a support; the ring when none has).
    pub held: usize,
    /// Carrier speed of a set without a motor (`carrier_speed_rpm`) [rad/s].
    pub carrier_speed: f64,
}

impl PlanetarySet {
    /// The sun, ring and carrier gear indices.
    pub fn members(&self) -> [usize; 3] {
        [self.sun, self.ring, self.carrier]
    }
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
    /// Planetary sets (their members and meshes are in `gears` and `meshes`).
    pub planetary: Vec<PlanetarySet>,
}
