//! The assembled drivetrain: degrees of freedom numbered once, every element resolved into a
//! concrete, precomputed type, and the discrete mode (contact and stiffness segment of every
//! mesh).
//!
//! # State vector
//! `y = [q, q̇, z, padding]`: the `n_dof` coordinates q (for each gear with bearings x [m],
//! y [m], θ [rad]; for a gear without them and for each rotor θ), their rates, then the extra
//! states z (one per PI motor: the integral of its speed error [rad]), then zeros up to the
//! integrator's array size. The angle coordinate of body i is θ_i = ψ_i − r_i(t), its total
//! angle less the nominal rotation r_i(t) = ratio_i·R(t) of the drivetrain (R: the driving
//! body's reference, a constant speed or a ramp; see [`Reference`]). For the paper's pair at
//! constant speed this is docs/model.md's θ_i, and it keeps the coordinates small, so the relative
//! tolerance applies to the vibration and not to the revolutions turned.
//!
//! The mechanics itself — forces, the closed-form solution of each body's mass block — is in
//! [`super::rhs`]; the linearisation in [`super::linear`], the static state in
//! [`super::statics`], the energy in [`super::energy`]. All read the elements built here. The
//! bodies are kept twice: as `Body` (every property, for the linearisation, the statics, the
//! energy and the output) and in the form the right-hand side solves them (`LateralBlock` for
//! a gear with bearings, split into plain and other gears, `SpinBlock` for a body that only
//! turns), with every constant precomputed in the association order the equations use.

use super::drive::Reference;
use super::kinematics::{Kinematics, TopologyError};
use super::model::{BodyRef, Drivetrain, LoadLaw, MeshKind, MotorLaw};
use crate::mesh::{Contact, MeshForceLaw, MeshPhase, Segment, StiffnessModel};
use std::f64::consts::TAU;

/// Most meshes an assembly can hold.
pub const MAX_MESHES: usize = 16;

/// Most first-order states an assembly can have (the largest integrator size).
pub const MAX_STATES: usize = 128;

/// The discrete state of one mesh, held fixed inside an integrator step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshMode {
    /// Which flanks touch.
    pub contact: Contact,
    /// Smooth piece of the stiffness curve the mesh is in.
    pub segment: Segment,
    /// Mesh damping c_m at the segment's constant stiffness [N·s/m] (NaN for a model whose
    /// stiffness varies inside a segment), set with the segment by the assembly (every mode
    /// transition goes through [`MeshElement::mode`]) so the right-hand side only reads it.
    pub(super) damping: f64,
    /// Which tooth pairs of a tooth-pair mesh are in the path and touch (zero otherwise).
    pub(super) pairs: super::pairs::PairBits,
}

/// The discrete state of the whole drivetrain: one [`MeshMode`] per mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modes {
    len: u8,
    pub(super) meshes: [MeshMode; MAX_MESHES],
}

impl Modes {
    /// The mesh modes, one per mesh in order.
    #[inline(always)]
    pub fn meshes(&self) -> &[MeshMode] {
        &self.meshes[..self.len as usize]
    }

    /// Mutable access to the mesh modes.
    #[inline(always)]
    pub fn meshes_mut(&mut self) -> &mut [MeshMode] {
        &mut self.meshes[..self.len as usize]
    }

    /// Mode of mesh `k` without a bounds check, for the right-hand side and the guards.
    #[inline(always)]
    pub(super) fn mode(&self, k: usize) -> &MeshMode {
        debug_assert!(k < MAX_MESHES);
        // SAFETY: `k` is the index of one of the assembly's meshes, and `Assembly::new` rejects
        // more than MAX_MESHES meshes: k < MAX_MESHES = self.meshes.len().
        unsafe { self.meshes.get_unchecked(k) }
    }

    pub(super) fn from_slice(modes: &[MeshMode]) -> Modes {
        let filler = MeshMode {
            contact: Contact::Separated,
            segment: Segment {
                index: 0,
                start: 0.0,
                end: f64::INFINITY,
                constant_stiffness: f64::NAN,
                slot: 0,
                base: 0.0,
                offset: 0.0,
            },
            damping: f64::NAN,
            pairs: Default::default(),
        };
        let mut out = Modes {
            len: modes.len() as u8,
            meshes: [filler; MAX_MESHES],
        };
        out.meshes[..modes.len()].copy_from_slice(modes);
        out
    }
}

/// Mesh quantities at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshState {
    /// Dynamic transmission error δ [m] (deflection along the line of action).
    pub dte: f64,
    /// Its rate δ̇ [m/s].
    pub dte_rate: f64,
    /// Mesh stiffness k_m [N/m].
    pub stiffness: f64,
    /// Mesh damping c_m [N·s/m] (applied only in contact).
    pub damping: f64,
    /// Mesh force along the line of action F_m [N].
    pub force: f64,
    /// Which flanks touch.
    pub contact: Contact,
}

impl Default for MeshState {
    /// All quantities zero, the teeth apart.
    fn default() -> Self {
        Self {
            dte: 0.0,
            dte_rate: 0.0,
            stiffness: 0.0,
            damping: 0.0,
            force: 0.0,
            contact: Contact::Separated,
        }
    }
}

/// Lateral coordinates of a gear centre and its bearing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Lateral {
    pub x: usize,
    pub y: usize,
    pub vx: usize,
    pub vy: usize,
    pub kx: f64,
    pub ky: f64,
    pub cx: f64,
    pub cy: f64,
}

/// A body (gear or rotor) with its coordinates and precomputed constants.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Body {
    /// Index of θ and of θ̇ in the state.
    pub psi: usize,
    pub vpsi: usize,
    pub lateral: Option<Lateral>,
    pub mass: f64,
    pub inertia: f64,
    pub inv_mass: f64,
    pub inv_inertia: f64,
    /// 1/(I + m·ρ²): a gear whose centre is fixed turns about it.
    pub inv_inertia_about_centre: f64,
    /// m·g [N].
    pub weight: f64,
    pub rho: f64,
    pub beta: f64,
    /// Sense of rotation, +1 or −1.
    pub sense: i8,
    /// Speed per unit speed of the driving body [-].
    pub ratio: f64,
    /// Nominal speed Ω_i = ratio·(reference speed) [rad/s] (constant reference).
    pub speed: f64,
    /// The angle is prescribed by a constant-speed motor (its equation is dropped).
    pub prescribed: bool,
    /// Base radius [m] (0 for a rotor), for the angle tolerance.
    pub radius: f64,
}

/// A gear with bearings as the right-hand side reads it: its coordinates x, y, θ are numbered
/// consecutively from `x` by [`Assembly::new`], their rates n_dof further on. Every constant of
/// its mass block is precomputed, in the association order the equations use.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct LateralBlock {
    /// Index of x (y at x + 1, θ at x + 2).
    pub x: usize,
    pub kx: f64,
    pub ky: f64,
    pub cx: f64,
    pub cy: f64,
    pub inv_mass: f64,
    pub inv_inertia: f64,
    /// m·g [N].
    pub weight: f64,
    /// m·g·ρ [N·m].
    pub weight_rho: f64,
    /// m·ρ [kg·m].
    pub mass_rho: f64,
    pub rho: f64,
    pub beta: f64,
    /// Sense of rotation s = ±1.
    pub sense: f64,
    pub ratio: f64,
    pub speed: f64,
    /// ρ ≠ 0: the eccentric terms are evaluated (for ρ = 0 they are exactly zero).
    pub eccentric: bool,
    pub prescribed: bool,
}

/// A body that only turns (a rotor, or a gear without bearings, which turns about its fixed
/// centre): `(I + mρ²)·ψ̈ = Q − s·m·g·ρ·cos φ`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct SpinBlock {
    /// Index of θ.
    pub psi: usize,
    /// 1/(I + m·ρ²) (= 1/I for ρ = 0, exactly).
    pub inv_inertia: f64,
    /// s·m·g·ρ [N·m].
    pub weight_torque: f64,
    pub beta: f64,
    pub ratio: f64,
    pub speed: f64,
    pub eccentric: bool,
    pub prescribed: bool,
}

/// A mesh with its coordinates and precomputed constants.
#[derive(Debug, Clone)]
pub(super) struct MeshElement {
    /// δ = Σ_j coef_j·y[index_j] over (x_a, y_a, θ_a, x_b, y_b, θ_b): coefficients
    /// (n_x, n_y, R_a, −n_x, −n_y, −R_b); a gear without bearings has zero lateral
    /// coefficients (and its angle's index in their place). δ̇ is the same sum over the rates,
    /// at `index_j + n_dof`.
    pub index: [usize; 6],
    pub coef: [f64; 6],
    /// The stiffness is the segment's constant (constant and rectangular models): the mesh
    /// position is not needed for the force.
    pub piecewise_constant: bool,
    /// The stiffness wave follows the driver's actual angle ([`MeshPhase::Angle`]).
    pub angle_phased: bool,
    /// Nominal speed and speed ratio of the driver (for its nominal angle).
    pub driver_speed: f64,
    pub driver_ratio: f64,
    /// State index of the driver's angle.
    pub psi_a: usize,
    pub law: MeshForceLaw,
    pub stiffness: StiffnessModel,
    pub phase: MeshPhase,
    pub phase_offset: f64,
    /// z_driver/2π [cycles/rad].
    pub cycles_per_radian: f64,
    /// Driver speed that drives a time-phased mesh [rad/s].
    pub time_speed: f64,
    /// Mesh damping of the (at most two) constant stiffness levels, computed once.
    pub damping_levels: [(f64, f64); 2],
    /// The kinematic error of the gears' runout along the line of action (`None`: neither
    /// gear has runout).
    pub runout: Option<MeshRunout>,
    /// The tooth pairs of a tooth-pair mesh (super::pairs); `None`: one combined spring.
    pub pairs: Option<std::sync::Arc<crate::mesh::ToothPairs>>,
    /// Whether the runout moves the centre distance (`runout.centre` is set).
    pub moving_centre: bool,
}

/// The runout of both gears of a mesh: the kinematic error e_k(t) = Σ n·e_g(φ_g(t)) that the
/// offset pitch centres add to the mesh deflection, φ_g = r_g(t) + γ_g the gear's nominal angle
/// plus its runout phase (docs/model.md, "Runout").
#[derive(Debug, Clone, Copy)]
pub(super) struct MeshRunout {
    /// Driver (sign +1) and driven gear (sign −1).
    pub sides: [RunoutSide; 2],
    /// The operating centre distance that the runout moves (`mesh.centre_distance_variation`),
    /// `None`: the backlash stays b0.
    pub centre: Option<CentreDistance>,
}

/// The centre distance a(t) = a0 + Σ_g (`cos`_g·cos φ_g + `sin`_g·sin φ_g) of a mesh with
/// runout, φ_g the angles of [`MeshRunout::sides`]: the pitch centres' offsets projected on the
/// centre line, Δa = ĉ·(e_b − e_a). The backlash follows it (docs/model.md, "Runout"):
///
/// ```text
/// cos α_w(a) = (r_b1 + r_b2)/a,   b(a) = b0 + (r_b1 + r_b2)·(inv α_w(a) − inv α_w0),
/// db/da = sin α_w(a)   (d inv α/dα = tan²α, dα/da = cot α/a)
/// ```
#[derive(Debug, Clone, Copy)]
pub(super) struct CentreDistance {
    /// Per side: the coefficients of cos φ_g and sin φ_g [m].
    pub sides: [[f64; 2]; 2],
    /// a0 = (r_b1 + r_b2)/cos α_w0 [m].
    pub a0: f64,
    /// r_b1 + r_b2 [m].
    pub base_sum: f64,
    /// inv α_w0 [rad].
    pub inv0: f64,
    /// √(a0² − R²) = a0·sin α_w0 [m].
    pub root0: f64,
    /// 1/p_b where a pair's entry moves with the centre distance, else 0 (super::centre).
    pub entries_per_metre: f64,
    /// Per side: the coefficients of cos φ_g and sin φ_g in ĉ⊥·(e_b − e_a) [m], the pitch
    /// centres' offsets across the centre line, which turn it by ĉ⊥·(e_b − e_a)/a.
    pub across: [[f64; 2]; 2],
    /// (cos γ, sin γ) of the nominal centre line, the driver's sense, the nominal line of
    /// action n0 and whether each gear has lateral coordinates (super::centre).
    pub centre_line: [f64; 2],
    pub sense: f64,
    pub n0: [f64; 2],
    pub lateral: [bool; 2],
}

impl CentreDistance {
    /// The half-clearance b − b0 [m] and its rate db/da·ȧ [m/s] at centre distance
    /// a0 + `da` moving at `da_rate`.
    #[inline]
    pub fn clearance_change(&self, da: f64, da_rate: f64) -> (f64, f64) {
        let (a, r) = (self.a0 + da, self.base_sum);
        let inv = crate::geometry::operating_involute(r, a);
        // db/da = sin α_w = √(a² − R²)/a.
        (r * (inv - self.inv0), (a * a - r * r).sqrt() / a * da_rate)
    }
}

/// One gear's part of [`MeshRunout`]: `cos`·cos φ + `sin`·sin φ [m].
#[derive(Debug, Clone, Copy)]
pub(super) struct RunoutSide {
    pub cos: f64,
    pub sin: f64,
    /// Nominal speed Ω_g [rad/s] and speed ratio of the gear (for a ramped reference).
    pub speed: f64,
    pub ratio: f64,
    /// γ_g [rad].
    pub phase: f64,
}

/// A shaft between two bodies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ShaftElement {
    pub a: usize,
    pub b: usize,
    pub stiffness: f64,
    pub damping: f64,
}

/// A motor with its body and, for a PI motor, its integral state.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct MotorElement {
    pub body: usize,
    pub law: MotorLaw,
    /// Set-speed profile (constant-speed and PI motors).
    pub set_speed: Reference,
    /// State index of the PI integral.
    pub integral: Option<usize>,
}

/// A load with its body.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct LoadElement {
    pub body: usize,
    pub law: LoadLaw,
}

/// The drivetrain as the integrator sees it.
#[derive(Debug, Clone)]
pub struct Assembly {
    /// The description it was built from.
    pub drivetrain: Drivetrain,
    /// Senses and ratios.
    pub kinematics: Kinematics,
    /// Number of coordinates.
    pub n_dof: usize,
    /// Number of first-order states (2·n_dof + extra states).
    pub n_states: usize,
    /// The nominal rotation R(t) of the driving body.
    pub reference: Reference,
    /// True when the reference is ramped (else r_i(t) = Ω_i·t).
    pub(super) ramped: bool,
    /// The guards are affine in the state: no ramped reference, no runout (which adds a function
    /// of time to δ).
    pub(super) affine_guards: bool,
    pub(super) bodies: Vec<Body>,
    /// The bodies as the right-hand side solves them: gears with bearings, concentric and
    /// free (the common case, solved without any flag checked)…
    pub(super) plain: Vec<LateralBlock>,
    /// …the other gears with bearings (eccentric or prescribed)…
    pub(super) lateral: Vec<LateralBlock>,
    /// …and bodies that only turn.
    pub(super) spinning: Vec<SpinBlock>,
    /// True when the right-hand side has more than meshes and gears with bearings: varying
    /// motors or loads, shafts, bodies that only turn (one flag for the hot path to check).
    pub(super) extras: bool,
    /// Generalised forces that do not change: the constant motor and load torques, by
    /// coordinate (the starting value of Q in the right-hand side).
    pub(super) constant_forces: [f64; MAX_STATES],
    /// Motors whose torque depends on time or state (indices into `motors`).
    pub(super) varying_motors: Vec<usize>,
    /// Loads whose torque depends on the speed (indices into `loads`).
    pub(super) varying_loads: Vec<usize>,
    pub(super) meshes: Vec<MeshElement>,
    pub(super) shafts: Vec<ShaftElement>,
    pub(super) motors: Vec<MotorElement>,
    pub(super) loads: Vec<LoadElement>,
    /// Planet bearings and torsional supports of planetary sets.
    pub(super) couplings: Vec<super::planetary::Coupling>,
    /// Turning-frame terms of planetary members (carrier speed ≠ 0).
    pub(super) frames: Vec<super::planetary::Frame>,
    /// Nominal mesh circular frequency of the grid mesh 2π·f_m [rad/s].
    pub(super) grid_mesh_circular_frequency: f64,
}

/// A drivetrain that cannot be assembled.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum AssemblyError {
    /// Senses or ratios contradict, or a body is not connected.
    #[error(transparent)]
    Topology(#[from] TopologyError),
    /// More meshes or states than the integrator sizes allow.
    #[error("the drivetrain has {what} = {value}, more than the {limit} geardyn can integrate")]
    TooLarge {
        /// What is too large.
        what: &'static str,
        /// Its value.
        value: usize,
        /// The limit.
        limit: usize,
    },
}

impl Assembly {
    /// Numbers the coordinates and resolves the elements. `reference` is the driving body's
    /// nominal rotation; `time_speed` the driving body's speed that time-phased meshes follow.
    pub fn new(
        dt: &Drivetrain,
        reference: Reference,
        time_speed: f64,
    ) -> Result<Assembly, AssemblyError> {
        let kin = Kinematics::of(dt)?;
        if dt.meshes.len() > MAX_MESHES {
            return Err(AssemblyError::TooLarge {
                what: "meshes",
                value: dt.meshes.len(),
                limit: MAX_MESHES,
            });
        }
        let (bodies, n_dof, n_states) = coordinates(dt, &kin, &reference)?;
        let index = |r: BodyRef| dt.bodies().position(|b| b == r).expect("body exists");
        let meshes: Vec<MeshElement> = dt
            .meshes
            .iter()
            .map(|m| {
                let (a, b) = (
                    index(BodyRef::Gear(m.driver)),
                    index(BodyRef::Gear(m.driven)),
                );
                let runouts =
                    [&dt.gears[m.driver], &dt.gears[m.driven]].map(|g| (g.runout, g.runout_phase));
                mesh_element(
                    m,
                    &bodies[a],
                    &bodies[b],
                    kin.gear_sense[m.driver],
                    time_speed * mesh_ratio(dt, &kin, m),
                    runouts,
                )
            })
            .collect();
        let (couplings, frames) = super::planetary::elements(dt, &bodies, |set| {
            if dt.motors.is_empty() {
                set.carrier_speed
            } else {
                let c = &bodies[set.carrier];
                c.sense as f64 * c.speed
            }
        });
        let shafts: Vec<ShaftElement> = dt
            .shafts
            .iter()
            .map(|s| ShaftElement {
                a: bodies[index(s.a)].psi,
                b: bodies[index(s.b)].psi,
                stiffness: s.stiffness,
                damping: s.damping,
            })
            .collect();
        let (motors, loads) = drive_elements(dt, 2 * n_dof);
        let grid = &dt.meshes[dt.grid_mesh.min(dt.meshes.len().saturating_sub(1))];
        let grid_speed = mesh_ratio(dt, &kin, grid) * grid_reference_speed(dt, &reference);
        let (plain, lateral, spinning) = blocks(&bodies);
        let (constant_forces, varying_motors, varying_loads) =
            split_drives(&bodies, &motors, &loads);
        let extras = !(varying_motors.is_empty()
            && varying_loads.is_empty()
            && shafts.is_empty()
            && spinning.is_empty()
            && couplings.is_empty()
            && frames.is_empty()
            && meshes.iter().all(|m| m.pairs.is_none()));
        Ok(Assembly {
            drivetrain: dt.clone(),
            kinematics: kin,
            n_dof,
            n_states,
            ramped: reference.varies(),
            // A tooth pair's separation varies with the mesh position: not affine in t.
            affine_guards: !reference.varies()
                && meshes.iter().all(|m| {
                    m.runout.is_none() && m.pairs.as_ref().is_none_or(|p| !p.has_errors())
                }),
            reference,
            bodies,
            plain,
            lateral,
            spinning,
            extras,
            constant_forces,
            varying_motors,
            varying_loads,
            meshes,
            shafts,
            motors,
            loads,
            couplings,
            frames,
            grid_mesh_circular_frequency: dt.gears[grid.driver].teeth as f64 * grid_speed,
        })
    }

    /// State indices of body `i`'s angle and, when it has bearings, of its x and y.
    pub fn body_coordinates(&self, i: usize) -> (usize, Option<(usize, usize)>) {
        let b = &self.bodies[i];
        (b.psi, b.lateral.map(|l| (l.x, l.y)))
    }

    /// Mesh cycles of mesh `k` per radian of the driving body's nominal rotation: z_driver times
    /// the speed ratio that drives its stiffness wave (for a planet mesh the driver's speed
    /// relative to the carrier), |·|. f_m = order·Ω_ref/2π.
    pub fn mesh_order(&self, k: usize) -> f64 {
        let m = &self.drivetrain.meshes[k];
        self.drivetrain.gears[m.driver].teeth as f64
            * mesh_ratio(&self.drivetrain, &self.kinematics, m).abs()
    }

    /// Number of meshes.
    pub fn n_meshes(&self) -> usize {
        self.meshes.len()
    }

    /// Names of the coordinates (`x.<gear>`, `y.<gear>`, `theta.<body>`) in state order.
    pub fn dof_names(&self) -> Vec<String> {
        let mut names = vec![String::new(); self.n_dof];
        for (body, b) in self.drivetrain.bodies().zip(&self.bodies) {
            let label = self.drivetrain.body_label(body);
            names[b.psi] = format!("theta.{label}");
            if let Some(l) = b.lateral {
                names[l.x] = format!("x.{label}");
                names[l.y] = format!("y.{label}");
            }
        }
        names
    }

    /// The output-grid mesh period T_m [s] at the nominal speed.
    pub fn grid_mesh_period(&self) -> f64 {
        TAU / self.grid_mesh_circular_frequency
    }

    /// Nominal rotation r_i(t) of body `i` [rad].
    #[inline(always)]
    pub(super) fn reference_angle(&self, b: &Body, t: f64) -> f64 {
        if self.ramped {
            b.ratio * self.reference.angle(t)
        } else {
            b.speed * t
        }
    }

    /// Nominal speed ṙ_i(t) of body `i` [rad/s].
    #[inline(always)]
    pub(super) fn reference_speed(&self, b: &Body, t: f64) -> f64 {
        if self.ramped {
            b.ratio * self.reference.speed_at(t)
        } else {
            b.speed
        }
    }

    /// Total speed ψ̇ of body index `i` in state `y` at `t` [rad/s].
    #[inline(always)]
    pub fn body_speed(&self, i: usize, t: f64, y: &[f64]) -> f64 {
        let b = &self.bodies[i];
        self.reference_speed(b, t) + y[b.vpsi]
    }

    /// Mesh position u [cycles] of mesh `m` at `t`, state `y`.
    #[inline(always)]
    pub(super) fn mesh_position(&self, m: &MeshElement, t: f64, y: &[f64]) -> f64 {
        let angle = if m.angle_phased {
            let nominal = if self.ramped {
                m.driver_ratio * self.reference.angle(t)
            } else {
                m.driver_speed * t
            };
            nominal + y[m.psi_a]
        } else if self.ramped {
            m.time_speed * self.reference.phase_time(t)
        } else {
            m.time_speed * t
        };
        angle * m.cycles_per_radian + m.phase_offset
    }

    /// The accelerations of every coordinate at `(t, y)` [m/s², rad/s²], in the contact modes
    /// the state is in: ẍ, ÿ of a gear centre; for an angle, the acceleration of its deviation
    /// from the nominal rotation. One evaluation of the right-hand side.
    pub fn accelerations(&self, t: f64, y: &[f64]) -> Vec<f64> {
        self.state_rate(t, y)[self.n_dof..2 * self.n_dof].to_vec()
    }

    /// The rate of the whole state at `(t, y)` (velocities, accelerations, PI integral rates),
    /// in the contact modes the state is in: one evaluation of the right-hand side.
    pub fn state_rate(&self, t: f64, y: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n_states];
        self.state_rate_into(t, y, &mut out);
        out
    }

    /// [`Self::state_rate`] into `out` (length n_states), for a caller that evaluates it at
    /// every sample and keeps the buffer. The right-hand side runs on state arrays of the
    /// smallest of 16, 32 and [`MAX_STATES`] entries that holds the state (it reads and writes
    /// only the first n_states, so the values are the same at any size), which spares the
    /// zeroing and copying of 128-entry arrays at each call.
    pub fn state_rate_into(&self, t: f64, y: &[f64], out: &mut [f64]) {
        assert_eq!(out.len(), self.n_states, "rate buffer of the wrong length");
        let modes = self.modes_at(t, y);
        match self.n_states {
            0..=16 => self.rate_in::<16>(t, y, &modes, out),
            17..=32 => self.rate_in::<32>(t, y, &modes, out),
            _ => self.rate_in::<MAX_STATES>(t, y, &modes, out),
        }
    }

    /// One evaluation of the right-hand side on state arrays of `N` ≥ n_states entries.
    fn rate_in<const N: usize>(&self, t: f64, y: &[f64], modes: &Modes, out: &mut [f64]) {
        let n = self.n_states;
        let mut state = [0.0; N];
        state[..n].copy_from_slice(&y[..n]);
        let mut dy = [0.0; N];
        self.derivatives_into::<N>(t, &state, modes, &mut dy);
        out.copy_from_slice(&dy[..n]);
    }

    /// Acceleration (ẍ, ÿ) of the centre of gear body `i` [m/s²]; zero without bearings.
    pub fn centre_acceleration(&self, i: usize, t: f64, y: &[f64]) -> (f64, f64) {
        match self.bodies[i].lateral {
            Some(l) => {
                let a = self.accelerations(t, y);
                (a[l.x], a[l.y])
            }
            None => (0.0, 0.0),
        }
    }

    /// Whether any gear of a mesh has runout (the time series then has `te` columns).
    pub fn has_runout(&self) -> bool {
        self.meshes.iter().any(|m| m.runout.is_some())
    }

    /// Transmission error of mesh `k` as encoders on the two shafts see it [m]:
    /// R_a·θ_a − R_b·θ_b, without the lateral motion and the runout that the elastic deflection
    /// δ (`dte`) also holds.
    pub fn transmission_error(&self, k: usize, y: &[f64]) -> f64 {
        let m = &self.meshes[k];
        m.coef[2] * y[m.index[2]] + m.coef[5] * y[m.index[5]]
    }

    /// Time at which a time-phased mesh reaches mesh position `u` [s] (inlined: the constant
    /// speed's division stays on the stepping path, the fluctuation's inverse out of line).
    #[inline(always)]
    pub(super) fn time_of_mesh_position(&self, m: &MeshElement, u: f64) -> f64 {
        let tau = (u - m.phase_offset) / (m.cycles_per_radian * m.time_speed);
        if self.ramped {
            self.reference.time_at_phase(tau)
        } else {
            tau
        }
    }

    /// The discrete modes that state `y` at `t` is in.
    pub fn modes_at(&self, t: f64, y: &[f64]) -> Modes {
        assert!(y.len() >= self.n_states, "state of the wrong length");
        let mut modes = Modes::from_slice(&[]);
        modes.len = self.meshes.len() as u8;
        for (mode, m) in modes.meshes.iter_mut().zip(&self.meshes) {
            let segment = self.segment_at_position(m, self.mesh_position(m, t, y));
            *mode = if m.pairs.is_some() {
                self.pair_mode(m, None, segment, t, y)
            } else {
                m.mode(
                    Contact::of(self.deflection_at(m, t, y), self.clearance(m, t)[0]),
                    segment,
                )
            };
        }
        modes
    }
}

/// The bodies in the form the right-hand side solves them: plain gears with bearings (ρ = 0,
/// free), the other gears with bearings, bodies that only turn.
fn blocks(bodies: &[Body]) -> (Vec<LateralBlock>, Vec<LateralBlock>, Vec<SpinBlock>) {
    let mut plain = Vec::new();
    let mut lateral = Vec::new();
    let mut spinning = Vec::new();
    for b in bodies {
        match b.lateral {
            Some(l) => {
                // The right-hand side reads y and θ at x + 1 and x + 2 (`number_bodies`).
                assert!(
                    l.y == l.x + 1 && b.psi == l.x + 2,
                    "x, y, θ numbered together"
                );
                let block = LateralBlock {
                    x: l.x,
                    kx: l.kx,
                    ky: l.ky,
                    cx: l.cx,
                    cy: l.cy,
                    inv_mass: b.inv_mass,
                    inv_inertia: b.inv_inertia,
                    weight: b.weight,
                    weight_rho: b.weight * b.rho,
                    mass_rho: b.mass * b.rho,
                    rho: b.rho,
                    beta: b.beta,
                    sense: b.sense as f64,
                    ratio: b.ratio,
                    speed: b.speed,
                    eccentric: b.rho != 0.0,
                    prescribed: b.prescribed,
                };
                if block.eccentric || block.prescribed {
                    lateral.push(block);
                } else {
                    plain.push(block);
                }
            }
            None => spinning.push(SpinBlock {
                psi: b.psi,
                inv_inertia: b.inv_inertia_about_centre,
                weight_torque: b.sense as f64 * b.weight * b.rho,
                beta: b.beta,
                ratio: b.ratio,
                speed: b.speed,
                eccentric: b.rho != 0.0,
                prescribed: b.prescribed,
            }),
        }
    }
    (plain, lateral, spinning)
}

/// The constant motor and load torques summed by coordinate (motors first, then loads, each in
/// order), and the motors and loads whose torque varies. A constant-speed motor's torque is
/// not part of the right-hand side (its body's equation is dropped).
fn split_drives(
    bodies: &[Body],
    motors: &[MotorElement],
    loads: &[LoadElement],
) -> ([f64; MAX_STATES], Vec<usize>, Vec<usize>) {
    let mut constant = [0.0; MAX_STATES];
    let mut varying_motors = Vec::new();
    let mut varying_loads = Vec::new();
    for (k, m) in motors.iter().enumerate() {
        match m.law {
            MotorLaw::ConstantTorque { torque } => constant[bodies[m.body].psi] += torque,
            MotorLaw::ConstantSpeed { .. } => {}
            _ => varying_motors.push(k),
        }
    }
    for (k, l) in loads.iter().enumerate() {
        match l.law {
            LoadLaw::Constant { torque } | LoadLaw::Balanced { torque } => {
                constant[bodies[l.body].psi] -= torque
            }
            _ => varying_loads.push(k),
        }
    }
    (constant, varying_motors, varying_loads)
}

/// The speed [rad/s] of the driving body that sets the output grid (docs/drivetrain.md §3):
/// the first motor's set or own speed, else its initial speed, else the reference speed.
fn grid_reference_speed(dt: &Drivetrain, reference: &Reference) -> f64 {
    let Some(m) = dt.motors.first() else {
        return reference.speed;
    };
    let own = m.law.own_speed().filter(|&w| w > 0.0);
    let ramp = m.ramp.map(|r| r.to_speed).filter(|&w| w > 0.0);
    own.or(ramp)
        .or(m.initial_speed.filter(|&w| w > 0.0))
        .unwrap_or(reference.speed)
}

/// Numbers every coordinate: the bodies' positions (from [`number_bodies`]), then their
/// velocities, then one PI integral per PI motor. Returns the bodies, the degrees of freedom
/// and the number of first-order states.
fn coordinates(
    dt: &Drivetrain,
    kin: &Kinematics,
    reference: &Reference,
) -> Result<(Vec<Body>, usize, usize), AssemblyError> {
    let prescribed: Vec<BodyRef> = dt
        .motors
        .iter()
        .filter(|m| matches!(m.law, MotorLaw::ConstantSpeed { .. }))
        .map(|m| m.on)
        .collect();
    let (mut bodies, n_dof) = number_bodies(dt, kin, reference, &prescribed);
    let n_pi = dt
        .motors
        .iter()
        .filter(|m| matches!(m.law, MotorLaw::Pi { .. }))
        .count();
    let n_states = 2 * n_dof + n_pi;
    if n_states > MAX_STATES {
        return Err(AssemblyError::TooLarge {
            what: "first-order states",
            value: n_states,
            limit: MAX_STATES,
        });
    }
    for b in &mut bodies {
        b.vpsi = b.psi + n_dof;
        if let Some(l) = b.lateral.as_mut() {
            l.vx = l.x + n_dof;
            l.vy = l.y + n_dof;
        }
    }
    Ok((bodies, n_dof, n_states))
}

/// The motor and load elements; PI integrals are numbered from `first_extra` on.
fn drive_elements(dt: &Drivetrain, first_extra: usize) -> (Vec<MotorElement>, Vec<LoadElement>) {
    let index = |r: BodyRef| dt.bodies().position(|b| b == r).expect("body exists");
    let mut next_extra = first_extra;
    let motors = dt
        .motors
        .iter()
        .map(|m| {
            let integral = matches!(m.law, MotorLaw::Pi { .. }).then(|| {
                next_extra += 1;
                next_extra - 1
            });
            MotorElement {
                body: index(m.on),
                set_speed: Reference {
                    speed: m.law.own_speed().unwrap_or(0.0),
                    ramp: m.ramp,
                    fluctuation: None,
                },
                law: m.law.clone(),
                integral,
            }
        })
        .collect();
    let loads = dt
        .loads
        .iter()
        .map(|l| LoadElement {
            body: index(l.on),
            law: l.law.clone(),
        })
        .collect();
    (motors, loads)
}

/// Numbers the coordinates body by body (gears in order, then rotors): x, y, θ for a gear with
/// bearings, θ otherwise.
fn number_bodies(
    dt: &Drivetrain,
    kin: &Kinematics,
    reference: &Reference,
    prescribed: &[BodyRef],
) -> (Vec<Body>, usize) {
    let mut next = 0;
    let mut bodies = Vec::new();
    let in_set = |body: BodyRef| {
        dt.planetary.iter().any(|s| {
            s.members()
                .iter()
                .chain(&s.planets)
                .any(|&g| body == BodyRef::Gear(g))
        })
    };
    for body in dt.bodies() {
        let ratio = kin.ratio(body);
        let (mass, inertia, rho, beta, radius, bearing) = match body {
            BodyRef::Gear(i) => {
                let g = &dt.gears[i];
                (
                    g.mass,
                    g.inertia,
                    g.eccentricity,
                    g.eccentricity_phase,
                    g.base_radius,
                    g.bearing,
                )
            }
            BodyRef::Rotor(i) => (0.0, dt.rotors[i].inertia, 0.0, 0.0, 0.0, None),
        };
        let lateral = bearing.map(|b| {
            next += 2;
            Lateral {
                x: next - 2,
                y: next - 1,
                vx: 0,
                vy: 0,
                kx: b.stiffness_x,
                ky: b.stiffness_y,
                cx: b.damping_x,
                cy: b.damping_y,
            }
        });
        let psi = next;
        next += 1;
        bodies.push(Body {
            psi,
            vpsi: 0,
            lateral,
            mass,
            inertia,
            inv_mass: if mass > 0.0 { 1.0 / mass } else { 0.0 },
            inv_inertia: 1.0 / inertia,
            inv_inertia_about_centre: 1.0 / (inertia + mass * rho * rho),
            // A planetary set has no gravity (module docs of super::planetary).
            weight: if in_set(body) { 0.0 } else { mass * dt.gravity },
            rho,
            beta,
            sense: kin.sense(body),
            ratio,
            speed: nominal_speed(dt, kin, body, reference.speed),
            prescribed: prescribed.contains(&body),
            radius,
        });
    }
    (bodies, next)
}

/// Ω_i of `body` for driving speed `speed`, propagated along the path the kinematics took, as
/// the pair writes it (Ω_b = Ω_a·z_a/z_b).
fn nominal_speed(dt: &Drivetrain, kin: &Kinematics, body: BodyRef, speed: f64) -> f64 {
    if body == kin.root {
        return speed;
    }
    // The ratio is exact to rounding; for the paper's pair (one mesh from the root) compute
    // ω2 = ω1·z1/z2 in that order.
    if let BodyRef::Gear(g) = body {
        for m in dt.meshes.iter().filter(|m| m.kind == MeshKind::External) {
            if m.driven == g && BodyRef::Gear(m.driver) == kin.root {
                return speed * dt.gears[m.driver].teeth as f64 / dt.gears[g].teeth as f64;
            }
        }
    }
    speed * kin.ratio(body)
}

/// The speed ratio that drives mesh `m`'s stiffness wave: its driver's, or for a planet mesh
/// the driver's speed relative to the carrier, |ω_driver − ω_c| (per unit driving speed).
fn mesh_ratio(dt: &Drivetrain, kin: &Kinematics, m: &super::model::Mesh) -> f64 {
    match m.kind {
        MeshKind::External => kin.gear_ratio[m.driver],
        MeshKind::Sun { set } | MeshKind::Ring { set } => {
            (kin.gear_ratio[m.driver] - kin.gear_ratio[dt.planetary[set].carrier]).abs()
        }
    }
}

fn mesh_element(
    m: &super::model::Mesh,
    a: &Body,
    b: &Body,
    driver_sense: i8,
    time_speed: f64,
    runouts: [(f64, f64); 2],
) -> MeshElement {
    let runout = mesh_runout(m, [a, b], driver_sense, runouts);
    let (nx, ny) = line_of_action(m, driver_sense);
    // The driven gear's angle enters δ with −R_b (external) or +R_b (internal mesh).
    let driven_sign = if matches!(m.kind, MeshKind::Ring { .. }) {
        -1.0
    } else {
        1.0
    };
    let side = |body: &Body, sign: f64, r: f64| match body.lateral {
        Some(l) => ([l.x, l.y, body.psi], [sign * nx, sign * ny, sign * r]),
        None => ([body.psi; 3], [0.0, 0.0, sign * r]),
    };
    let (ia, ca) = side(a, 1.0, m.geometry.pinion.base);
    let (ib, mut cb) = side(b, -1.0, m.geometry.gear.base);
    cb[2] *= driven_sign;
    let cat = |p: [usize; 3], q: [usize; 3]| [p[0], p[1], p[2], q[0], q[1], q[2]];
    let levels = match &m.stiffness {
        StiffnessModel::Rectangular { single, double, .. } => [*double, *single],
        StiffnessModel::Constant { stiffness } => [*stiffness, *stiffness],
        _ => [f64::NAN, f64::NAN],
    };
    MeshElement {
        index: cat(ia, ib),
        coef: [ca[0], ca[1], ca[2], cb[0], cb[1], cb[2]],
        piecewise_constant: matches!(
            m.stiffness,
            StiffnessModel::Constant { .. } | StiffnessModel::Rectangular { .. }
        ),
        angle_phased: m.phase == MeshPhase::Angle,
        driver_speed: a.speed,
        driver_ratio: a.ratio,
        psi_a: a.psi,
        law: m.law,
        stiffness: m.stiffness.clone(),
        phase: m.phase,
        phase_offset: m.phase_offset,
        cycles_per_radian: m.geometry.pinion.teeth as f64 / TAU,
        time_speed,
        damping_levels: levels.map(|k| (k, m.law.damping(k))),
        moving_centre: runout.is_some_and(|r| r.centre.is_some()),
        runout,
        pairs: m.pairs.clone(),
    }
}

/// The runout of mesh `m` between bodies `ab` (`None` when neither gear has runout): the
/// kinematic error's terms along the line of action n and, with
/// `mesh.centre_distance_variation`, the centre distance's along the centre line ĉ.
fn mesh_runout(
    m: &super::model::Mesh,
    ab: [&Body; 2],
    driver_sense: i8,
    runouts: [(f64, f64); 2],
) -> Option<MeshRunout> {
    if runouts.iter().all(|&(e, _)| e == 0.0) {
        return None;
    }
    let n = line_of_action(m, driver_sense);
    let (sg, cg) = m.centre_line.sin_cos();
    let sides = [0, 1].map(|g| {
        let (body, (e, phase)) = (ab[g], runouts[g]);
        let sign = [1.0, -1.0][g];
        // n·e·(cos φ, s·sin φ), the pitch centre turning with the body in its own sense.
        RunoutSide {
            cos: sign * e * n.0,
            sin: sign * e * n.1 * body.sense as f64,
            speed: body.speed,
            ratio: body.ratio,
            phase,
        }
    });
    let centre = m.centre_distance_variation.then(|| {
        let g = &m.geometry;
        let base_sum = g.pinion.base + g.gear.base;
        let alpha = g.operating_pressure_angle;
        CentreDistance {
            // −ĉ·e_a on the driver, +ĉ·e_b on the driven gear.
            sides: [0, 1].map(|k| {
                let (e, s) = (-[1.0, -1.0][k] * runouts[k].0, ab[k].sense as f64);
                [e * cg, e * sg * s]
            }),
            // The same across the centre line, ĉ⊥ = (−sin γ, cos γ).
            across: [0, 1].map(|k| {
                let (e, s) = (-[1.0, -1.0][k] * runouts[k].0, ab[k].sense as f64);
                [-e * sg, e * cg * s]
            }),
            centre_line: [cg, sg],
            sense: driver_sense as f64,
            n0: [n.0, n.1],
            lateral: ab.map(|b| b.lateral.is_some()),
            a0: base_sum / alpha.cos(),
            base_sum,
            inv0: alpha.tan() - alpha,
            root0: base_sum * alpha.tan(),
            entries_per_metre: super::centre::entry_shift_per_pitch(&m.stiffness, g.base_pitch),
        }
    });
    Some(MeshRunout { sides, centre })
}

/// The unit vector n of mesh `m`'s line of action (see [`mesh_element`]).
fn line_of_action(m: &super::model::Mesh, driver_sense: i8) -> (f64, f64) {
    let alpha = m.geometry.operating_pressure_angle;
    let (sa, ca) = alpha.sin_cos();
    let (sg, cg) = m.centre_line.sin_cos();
    let s = driver_sense as f64;
    // n = sin α·e + cos α·s_a·(−sin γ, cos γ), e = (cos γ, sin γ); for a ring–planet mesh
    // n_r = −sin α·e + cos α·s_a·(−sin γ, cos γ) (super::planetary).
    match m.kind {
        MeshKind::Ring { .. } => super::planetary::ring_line(m.centre_line, alpha, s),
        _ => (sa * cg + ca * s * -sg, sa * sg + ca * s * cg),
    }
}
