//! The 12 first-order equations of motion of the eccentric gear pair (docs/model.md §2–3).
//!
//! State vector `y` (SI units, [`State`]):
//!
//! | index | 0  | 1  | 2  | 3  | 4  | 5  | 6  | 7  | 8  | 9  | 10 | 11 |
//! |-------|----|----|----|----|----|----|----|----|----|----|----|----|
//! | state | x1 | y1 | θ1 | x2 | y2 | θ2 | ẋ1 | ẏ1 | θ̇1 | ẋ2 | ẏ2 | θ̇2 |
//!
//! x, y [m] are the rotation-centre displacements, θ [rad] the torsional vibration angles
//! superimposed on the nominal rotation, each positive in its own gear's sense of rotation.
//!
//! The mass matrix is block diagonal with one 3×3 block per gear (determinant m²·I > 0); each
//! block is solved in closed form: with F̃x, F̃y the forces on the mass centre's x, y equations
//! (centripetal terms moved to the right) and Q the torque,
//! pinion `I1·θ̈1 = Q1 + ρ1(sin φ1·F̃x − cos φ1·F̃y)`, `ẍ1 = F̃x/m1 + ρ1 sin φ1·θ̈1`,
//! `ÿ1 = F̃y/m1 − ρ1 cos φ1·θ̈1`; gear `I2·θ̈2 = Q2 + ρ2(sin φ2·F̃x + cos φ2·F̃y)`,
//! `ẍ2 = F̃x/m2 + ρ2 sin φ2·θ̈2`, `ÿ2 = F̃y/m2 + ρ2 cos φ2·θ̈2` (derived from the gear's rows of
//! docs/model.md §2, whose mass centre sits at O2 + ρ2(cos φ2, −sin φ2)). Torsion and translation are
//! solved together at every evaluation; nothing is staggered and nothing is allocated.

use super::pair::GearPair;
use crate::mesh::{Contact, MeshForceLaw, MeshPhase, Segment, StiffnessModel};
use std::f64::consts::TAU;

/// Number of first-order states.
pub const N_STATES: usize = 12;

/// The state vector `[x1, y1, θ1, x2, y2, θ2, ẋ1, ẏ1, θ̇1, ẋ2, ẏ2, θ̇2]` (SI units).
pub type State = [f64; N_STATES];

/// Names of the 12 states as written in CSV headers.
pub const STATE_NAMES: [&str; N_STATES] = [
    "x1", "y1", "theta1", "x2", "y2", "theta2", "vx1", "vy1", "omega_t1", "vx2", "vy2", "omega_t2",
];

/// Discrete state of the piecewise-smooth system, held fixed inside an integrator step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// Which flanks touch.
    pub contact: Contact,
    /// Smooth piece of the stiffness curve the mesh is in.
    pub segment: Segment,
}

/// Mesh quantities at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshState {
    /// Dynamic transmission error δ [m].
    pub dte: f64,
    /// Its rate δ̇ [m/s].
    pub dte_rate: f64,
    /// Mesh stiffness k_m [N/m].
    pub stiffness: f64,
    /// Mesh damping c_m [N·s/m] (applied only in contact).
    pub damping: f64,
    /// Mesh force along the line of action F_m [N].
    pub force: f64,
}

/// Right-hand side of the gear pair, with every constant precomputed.
#[derive(Debug, Clone)]
pub struct Equations {
    sin_a: f64,
    cos_a: f64,
    r1: f64,
    r2: f64,
    m1: f64,
    m2: f64,
    inertia1: f64,
    inertia2: f64,
    rho1: f64,
    rho2: f64,
    beta1: f64,
    beta2: f64,
    /// Nominal pinion speed ω1 [rad/s].
    pub omega1: f64,
    /// Nominal gear speed ω2 [rad/s].
    pub omega2: f64,
    k1x: f64,
    k1y: f64,
    c1x: f64,
    c1y: f64,
    k2x: f64,
    k2y: f64,
    c2x: f64,
    c2y: f64,
    torque1: f64,
    torque2: f64,
    gravity: f64,
    /// Teeth of the pinion over 2π: mesh cycles per radian of pinion rotation [1/rad].
    cycles_per_radian: f64,
    /// Backlash and mesh damping law.
    pub law: MeshForceLaw,
    /// Mesh stiffness model.
    pub stiffness: StiffnessModel,
    /// What drives the mesh cycle.
    pub phase: MeshPhase,
    /// Precomputed for the hot path: 1/m1, 1/m2 [1/kg], 1/I1, 1/I2 [1/(kg·m²)], m1·g, m2·g [N].
    inv_m1: f64,
    inv_m2: f64,
    inv_inertia1: f64,
    inv_inertia2: f64,
    weight1: f64,
    weight2: f64,
    /// Mesh damping of the (at most two) constant stiffness levels of the model, computed once:
    /// (law it was computed with, [(k [N/m], c_m [N·s/m]); 2]). `law` is a public field, so the
    /// cache is used only while `law` still equals the law it was computed with.
    damping_cache: (MeshForceLaw, [(f64, f64); 2]),
}

impl Equations {
    /// Precomputes the right-hand side of `pair`.
    pub fn new(pair: &GearPair) -> Self {
        let (sin_a, cos_a) = pair.line_of_action_angle().sin_cos();
        Self {
            sin_a,
            cos_a,
            r1: pair.pinion.base_radius,
            r2: pair.gear.base_radius,
            m1: pair.pinion.mass,
            m2: pair.gear.mass,
            inertia1: pair.pinion.inertia,
            inertia2: pair.gear.inertia,
            rho1: pair.pinion.eccentricity,
            rho2: pair.gear.eccentricity,
            beta1: pair.pinion.eccentricity_phase,
            beta2: pair.gear.eccentricity_phase,
            omega1: pair.input_speed,
            omega2: pair.output_speed(),
            k1x: pair.pinion_bearing.stiffness_x,
            k1y: pair.pinion_bearing.stiffness_y,
            c1x: pair.pinion_bearing.damping_x,
            c1y: pair.pinion_bearing.damping_y,
            k2x: pair.gear_bearing.stiffness_x,
            k2y: pair.gear_bearing.stiffness_y,
            c2x: pair.gear_bearing.damping_x,
            c2y: pair.gear_bearing.damping_y,
            torque1: pair.input_torque,
            torque2: pair.output_torque,
            gravity: pair.gravity,
            cycles_per_radian: pair.pinion.teeth as f64 / TAU,
            law: pair.mesh,
            stiffness: pair.stiffness.clone(),
            phase: pair.mesh_phase,
            inv_m1: 1.0 / pair.pinion.mass,
            inv_m2: 1.0 / pair.gear.mass,
            inv_inertia1: 1.0 / pair.pinion.inertia,
            inv_inertia2: 1.0 / pair.gear.inertia,
            weight1: pair.pinion.mass * pair.gravity,
            weight2: pair.gear.mass * pair.gravity,
            damping_cache: Self::damping_levels(&pair.mesh, &pair.stiffness),
        }
    }

    /// The constant stiffness levels of piecewise-constant models with their mesh damping.
    fn damping_levels(
        law: &MeshForceLaw,
        model: &StiffnessModel,
    ) -> (MeshForceLaw, [(f64, f64); 2]) {
        let levels = match model {
            StiffnessModel::Rectangular { single, double, .. } => [*double, *single],
            StiffnessModel::Constant { stiffness } => [*stiffness, *stiffness],
            _ => [f64::NAN, f64::NAN],
        };
        (*law, levels.map(|k| (k, law.damping(k))))
    }

    /// Mesh damping c_m = 2ξ_m·√(k_m·m_e) [N·s/m] at stiffness `k` [N/m]; the square root is
    /// looked up for the model's constant stiffness levels (bit-identical to computing it).
    #[inline(always)]
    fn mesh_damping(&self, k: f64) -> f64 {
        let (law, [(ka, ca), (kb, cb)]) = &self.damping_cache;
        if k == *ka && self.law == *law {
            *ca
        } else if k == *kb && self.law == *law {
            *cb
        } else {
            self.law.damping(k)
        }
    }

    /// Mesh circular frequency 2π·f_m = z1·ω1 [rad/s].
    pub fn mesh_circular_frequency(&self) -> f64 {
        self.cycles_per_radian * TAU * self.omega1
    }

    /// Base radii (R1, R2) [m].
    pub fn base_radii(&self) -> (f64, f64) {
        (self.r1, self.r2)
    }

    /// Dynamic transmission error δ = (x1−x2) sin α + (y1−y2) cos α + R1θ1 − R2θ2 [m].
    #[inline(always)]
    pub fn dte(&self, y: &State) -> f64 {
        (y[0] - y[3]) * self.sin_a + (y[1] - y[4]) * self.cos_a + self.r1 * y[2] - self.r2 * y[5]
    }

    /// DTE rate δ̇ [m/s].
    #[inline(always)]
    pub fn dte_rate(&self, y: &State) -> f64 {
        (y[6] - y[9]) * self.sin_a + (y[7] - y[10]) * self.cos_a + self.r1 * y[8] - self.r2 * y[11]
    }

    /// Nominal pinion rotation angle ω1·t [rad]; a continuation keeps it continuous by restarting
    /// at t0 = Φ/ω1 (docs/model.md §8).
    #[inline(always)]
    pub fn nominal_pinion_angle(&self, t: f64) -> f64 {
        self.omega1 * t
    }

    /// Mesh position u [mesh cycles] at time `t` and state `y`.
    #[inline(always)]
    pub fn mesh_position(&self, t: f64, y: &State) -> f64 {
        let angle = match self.phase {
            MeshPhase::Time => self.nominal_pinion_angle(t),
            MeshPhase::Angle => self.nominal_pinion_angle(t) + y[2],
        };
        angle * self.cycles_per_radian
    }

    /// Time [s] at which a time-driven mesh reaches mesh position `u`.
    pub fn time_of_mesh_position(&self, u: f64) -> f64 {
        u / (self.cycles_per_radian * self.omega1)
    }

    /// Rotation angles φ1, φ2 of the eccentric mass centres [rad].
    #[inline(always)]
    pub fn eccentric_angles(&self, t: f64, y: &State) -> (f64, f64) {
        (
            self.omega1 * t + y[2] + self.beta1,
            self.omega2 * t + y[5] + self.beta2,
        )
    }

    /// The discrete mode that the state `y` at time `t` is in.
    pub fn mode_at(&self, t: f64, y: &State) -> Mode {
        Mode {
            contact: Contact::of(self.dte(y), self.law.backlash),
            segment: self.stiffness.segment_at(self.mesh_position(t, y)),
        }
    }

    /// Mesh quantities in mode `mode`.
    #[inline(always)]
    pub fn mesh_state(&self, t: f64, y: &State, mode: &Mode) -> MeshState {
        let dte = self.dte(y);
        let dte_rate = self.dte_rate(y);
        let stiffness = self
            .stiffness
            .stiffness_in(self.mesh_position(t, y), &mode.segment);
        let damping = self.mesh_damping(stiffness);
        let force = self
            .law
            .force(mode.contact, dte, dte_rate, stiffness, damping);
        MeshState {
            dte,
            dte_rate,
            stiffness,
            damping,
            force,
        }
    }

    /// Mesh force F_m [N] along the line of action in mode `mode`.
    #[inline(always)]
    fn mesh_force(&self, t: f64, y: &State, mode: &Mode) -> f64 {
        if mode.contact == Contact::Separated {
            return 0.0;
        }
        self.mesh_state(t, y, mode).force
    }

    /// Time derivative `dy = f(t, y)` in mode `mode`.
    ///
    /// The eccentric terms (sin/cos of φ, centripetal and coupling terms) are evaluated only for
    /// a gear with ρ ≠ 0; for ρ = 0 they are exactly zero and the result is the same.
    #[inline]
    pub fn derivatives(&self, t: f64, y: &State, mode: &Mode, dy: &mut State) {
        let fm = self.mesh_force(t, y, mode);

        // Pinion block.
        let mut fx1 = -fm * self.sin_a - self.c1x * y[6] - self.k1x * y[0];
        let mut fy1 = -fm * self.cos_a - self.weight1 - self.c1y * y[7] - self.k1y * y[1];
        let q1 = self.torque1 - fm * self.r1;
        let (ax1, ay1, thdd1) = if self.rho1 != 0.0 {
            let (s1, c1) = (self.omega1 * t + y[2] + self.beta1).sin_cos();
            let phid1 = self.omega1 + y[8];
            let centripetal1 = self.m1 * self.rho1 * phid1 * phid1;
            fx1 += centripetal1 * c1;
            fy1 += centripetal1 * s1;
            let q1 = q1 - self.weight1 * self.rho1 * c1;
            let thdd1 = (q1 + self.rho1 * (s1 * fx1 - c1 * fy1)) * self.inv_inertia1;
            (
                fx1 * self.inv_m1 + self.rho1 * s1 * thdd1,
                fy1 * self.inv_m1 - self.rho1 * c1 * thdd1,
                thdd1,
            )
        } else {
            (fx1 * self.inv_m1, fy1 * self.inv_m1, q1 * self.inv_inertia1)
        };

        // Gear block.
        let mut fx2 = fm * self.sin_a - self.c2x * y[9] - self.k2x * y[3];
        let mut fy2 = fm * self.cos_a - self.weight2 - self.c2y * y[10] - self.k2y * y[4];
        let q2 = -self.torque2 + fm * self.r2;
        let (ax2, ay2, thdd2) = if self.rho2 != 0.0 {
            let (s2, c2) = (self.omega2 * t + y[5] + self.beta2).sin_cos();
            let phid2 = self.omega2 + y[11];
            let centripetal2 = self.m2 * self.rho2 * phid2 * phid2;
            fx2 += centripetal2 * c2;
            fy2 -= centripetal2 * s2;
            let q2 = q2 + self.weight2 * self.rho2 * c2;
            let thdd2 = (q2 + self.rho2 * (s2 * fx2 + c2 * fy2)) * self.inv_inertia2;
            (
                fx2 * self.inv_m2 + self.rho2 * s2 * thdd2,
                fy2 * self.inv_m2 + self.rho2 * c2 * thdd2,
                thdd2,
            )
        } else {
            (fx2 * self.inv_m2, fy2 * self.inv_m2, q2 * self.inv_inertia2)
        };

        dy[..6].copy_from_slice(&y[6..]);
        dy[6] = ax1;
        dy[7] = ay1;
        dy[8] = thdd1;
        dy[9] = ax2;
        dy[10] = ay2;
        dy[11] = thdd2;
    }

    /// Bearing forces on the shafts (F1x, F1y, F2x, F2y) [N]: spring plus damper.
    pub fn bearing_forces(&self, y: &State) -> [f64; 4] {
        [
            self.k1x * y[0] + self.c1x * y[6],
            self.k1y * y[1] + self.c1y * y[7],
            self.k2x * y[3] + self.c2x * y[9],
            self.k2y * y[4] + self.c2y * y[10],
        ]
    }

    /// Total mechanical energy [J]: kinetic energy of both bodies (translation of the mass
    /// centre plus rotation about it at φ̇ = ω + θ̇), bearing springs, mesh spring (at the
    /// stiffness of mode `mode`) and gravity of the mass centres. Conserved when the system is
    /// undamped, unloaded and the stiffness constant.
    pub fn total_energy(&self, t: f64, y: &State, mode: &Mode) -> f64 {
        let (phi1, phi2) = self.eccentric_angles(t, y);
        let (s1, c1) = phi1.sin_cos();
        let (s2, c2) = phi2.sin_cos();
        let phid1 = self.omega1 + y[8];
        let phid2 = self.omega2 + y[11];
        let vg1 = (y[6] - self.rho1 * phid1 * s1, y[7] + self.rho1 * phid1 * c1);
        let vg2 = (
            y[9] - self.rho2 * phid2 * s2,
            y[10] - self.rho2 * phid2 * c2,
        );
        let kinetic = 0.5 * self.m1 * (vg1.0 * vg1.0 + vg1.1 * vg1.1)
            + 0.5 * self.inertia1 * phid1 * phid1
            + 0.5 * self.m2 * (vg2.0 * vg2.0 + vg2.1 * vg2.1)
            + 0.5 * self.inertia2 * phid2 * phid2;
        let bearings = 0.5
            * (self.k1x * y[0] * y[0]
                + self.k1y * y[1] * y[1]
                + self.k2x * y[3] * y[3]
                + self.k2y * y[4] * y[4]);
        let k = self
            .stiffness
            .stiffness_in(self.mesh_position(t, y), &mode.segment);
        let mesh = self.law.elastic_energy(self.dte(y), k);
        let gravity =
            self.gravity * (self.m1 * (y[1] + self.rho1 * s1) + self.m2 * (y[4] - self.rho2 * s2));
        kinetic + bearings + mesh + gravity
    }
}
