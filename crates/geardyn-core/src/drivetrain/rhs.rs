//! The right-hand side of the assembled drivetrain: element forces, then each body's mass block
//! solved in closed form (docs/drivetrain.md §1–2, docs/model.md §2).
//!
//! Forces are gathered into the generalised-force vector Q in a fixed order — motors, loads,
//! meshes, shafts; the constant motor and load torques are summed once, when the assembly is
//! built, and Q starts from them — and each body then solves its own block. A gear with bearings and mass
//! eccentricity ρ has the symmetric 3×3 block of docs/model.md §2 with the signs its sense s gives:
//! with F̃x, F̃y the forces on its centre (bearings, weight, meshes, centripetal term
//! m·ρ·φ̇²·(cos φ, s·sin φ) moved to the right) and Q its torque (less the gravity torque
//! s·m·g·ρ·cos φ), `I·ψ̈ = Q + ρ(sin φ·F̃x − s·cos φ·F̃y)`, `ẍ = F̃x/m + ρ·sin φ·ψ̈`,
//! `ÿ = F̃y/m − s·ρ·cos φ·ψ̈` (I about the mass centre). A gear without bearings turns about its
//! fixed centre, `(I + mρ²)·ψ̈ = Q − s·m·g·ρ·cos φ`; a rotor `I·ψ̈ = Q`.
//!
//! # The hot path
//! Nothing is allocated, and the equations above are written once, in `solve_lateral`,
//! `solve_spin` and the mesh methods; what is specialised is only what they are compiled for:
//! * plain gears (with bearings, ρ = 0, not prescribed) are kept apart from the other gears with
//!   bearings and solved by `solve_lateral::<false>`, which checks no flag; eccentric or
//!   prescribed gears go through `solve_lateral::<true>`;
//! * one flag, `extras`, tells whether there is anything besides meshes and gears with bearings
//!   (bodies that only turn, shafts, speed-dependent motors or loads), so a pair-like drivetrain
//!   skips those loops with one test;
//! * a mesh's stiffness and damping are read from its mode for piecewise-constant models (the
//!   damping is set with the segment, `MeshElement::mode`); other models evaluate them out of
//!   line;
//! * the element loops run over counts (`count`): the assembly's lengths, or constants in
//!   [`Unrolled`], which the simulation uses for a one-mesh drivetrain of two gears with
//!   bearings (the paper's pair, concentric or eccentric) so that its loops are unrolled.
//!
//! Element indices are read without bounds checks (`at`, `add`, `set`, `split`): they
//! were numbered below n_states by [`Assembly::new`], and the state arrays have the integrator's
//! size N ≥ n_states.

use super::assembly::{Assembly, LateralBlock, MeshElement, MeshMode, MeshState, Modes, SpinBlock};
use super::drive::pi_torque;
use super::model::MotorLaw;
use crate::integrator::{HybridSystem, MAX_GUARDS};
use crate::mesh::{Contact, MeshPhase, Segment};

/// `y[i]` without a bounds check. Every index an element holds was numbered by
/// [`Assembly::new`] below `n_states`, and the right-hand side is only called with state arrays of
/// the integrator's size N ≥ n_states (or slices of length n_states): the index is in range.
#[inline(always)]
fn at(y: &[f64], i: usize) -> f64 {
    debug_assert!(i < y.len());
    // SAFETY: i < n_states ≤ y.len(), see above.
    unsafe { *y.get_unchecked(i) }
}

/// `q[i] += v` without a bounds check (same invariant as [`at`]; `q` has length ≥ n_dof).
#[inline(always)]
fn add(q: &mut [f64], i: usize, v: f64) {
    debug_assert!(i < q.len());
    // SAFETY: i < n_dof ≤ q.len().
    unsafe { *q.get_unchecked_mut(i) += v }
}

/// `y[i] = v` without a bounds check (same invariant as [`at`]).
#[inline(always)]
fn set(y: &mut [f64], i: usize, v: f64) {
    debug_assert!(i < y.len());
    // SAFETY: i < n_states ≤ y.len().
    unsafe { *y.get_unchecked_mut(i) = v }
}

/// `y` split into the coordinates `y[..n]` and the rest `y[n..]` (the rates first), without a
/// bounds check: `n` is n_dof ≤ n_states ≤ y.len(). A coordinate index i < n_dof then reads
/// its rate at `rest[i]` (i < n_dof ≤ n_states − n_dof ≤ rest.len()).
#[inline(always)]
fn split(y: &[f64], n: usize) -> (&[f64], &[f64]) {
    debug_assert!(n <= y.len());
    // SAFETY: n ≤ y.len(), see above.
    unsafe { y.split_at_unchecked(n) }
}

/// [`split`] of a mutable state.
#[inline(always)]
fn split_mut(y: &mut [f64], n: usize) -> (&mut [f64], &mut [f64]) {
    debug_assert!(n <= y.len());
    // SAFETY: n ≤ y.len(), see [`split`].
    unsafe { y.split_at_mut_unchecked(n) }
}

/// The nominal rotation R(t) of the drivetrain at one instant, evaluated once per call:
/// body i turns nominally by r_i = ratio_i·R(t) (ramped reference) or Ω_i·t (constant).
#[derive(Clone, Copy)]
struct Nominal {
    t: f64,
    ramped: bool,
    angle: f64,
    speed: f64,
    acceleration: f64,
}

impl Nominal {
    /// Nominal angle r_i(t) of a body of speed ratio `ratio` and nominal speed `speed` [rad].
    #[inline(always)]
    fn angle(&self, ratio: f64, speed: f64) -> f64 {
        if self.ramped {
            ratio * self.angle
        } else {
            speed * self.t
        }
    }

    /// Nominal speed ṙ_i(t) [rad/s].
    #[inline(always)]
    fn speed(&self, ratio: f64, speed: f64) -> f64 {
        if self.ramped {
            ratio * self.speed
        } else {
            speed
        }
    }

    /// Nominal acceleration r̈_i(t) [rad/s²]: ratio·R̈(t), +0 for a constant reference (the
    /// ratio is positive; subtracting +0 changes no value).
    #[inline(always)]
    fn acceleration(&self, ratio: f64) -> f64 {
        ratio * self.acceleration
    }
}

impl MeshElement {
    /// δ = n·(u_a − u_b) + R_a·θ_a − R_b·θ_b [m].
    #[inline(always)]
    pub(super) fn dte(&self, y: &[f64]) -> f64 {
        let (i, c) = (&self.index, &self.coef);
        c[0] * at(y, i[0])
            + c[1] * at(y, i[1])
            + c[3] * at(y, i[3])
            + c[4] * at(y, i[4])
            + (c[2] * at(y, i[2]) + c[5] * at(y, i[5]))
    }

    /// δ̇ [m/s], from `rates` = `y[n_dof..]` (the rate of coordinate i is `rates[i]`).
    #[inline(always)]
    pub(super) fn dte_rate(&self, rates: &[f64]) -> f64 {
        self.dte(rates)
    }

    /// Adds the generalised forces −F·∂δ/∂q of a mesh force `f` [N] to `q`: −F·n and −F·R_a on
    /// the driver, +F·n and +F·R_b on the driven gear.
    #[inline(always)]
    fn apply(&self, f: f64, q: &mut [f64]) {
        for j in 0..6 {
            add(q, self.index[j], -f * self.coef[j]);
        }
    }

    /// Mesh force F_m [N] in contact `contact` (not separated) from δ, δ̇, k_m, c_m:
    /// k_m·(δ ∓ b0) + c_m·δ̇, the sign of b0 that of the flank in contact.
    #[inline(always)]
    fn contact_force(&self, contact: Contact, dte: f64, dte_rate: f64, k: f64, c: f64) -> f64 {
        debug_assert!(contact != Contact::Separated);
        let b0 = if contact == Contact::Drive {
            self.law.backlash
        } else {
            -self.law.backlash
        };
        // δ − (−b0) is δ + b0 exactly: this is MeshForceLaw::force in contact.
        k * (dte - b0) + c * dte_rate
    }

    /// [`Self::contact_force`] with the half-clearance `b` [m] and its rate `b_rate` [m/s] of a
    /// centre distance that the runout moves: k_m·(δ ∓ b) + c_m·(δ̇ ∓ ḃ), the damping on the
    /// flanks' approach rate.
    #[inline(always)]
    fn contact_force_with(
        &self,
        contact: Contact,
        dte: [f64; 2],
        k: f64,
        c: f64,
        b: [f64; 2],
    ) -> f64 {
        debug_assert!(contact != Contact::Separated);
        let s = if contact == Contact::Drive { 1.0 } else { -1.0 };
        k * (dte[0] - s * b[0]) + c * (dte[1] - s * b[1])
    }

    /// The mode of this mesh with contact `contact` in segment `segment`.
    #[inline]
    pub(super) fn mode(&self, contact: Contact, segment: Segment) -> MeshMode {
        MeshMode {
            contact,
            damping: if self.piecewise_constant {
                self.damping(segment.constant_stiffness)
            } else {
                f64::NAN
            },
            segment,
            pairs: Default::default(),
        }
    }

    /// Mesh damping c_m = 2ξ_m·√(k_m·m_e) [N·s/m], looked up for the model's constant levels.
    #[inline(always)]
    fn damping(&self, k: f64) -> f64 {
        let [(ka, ca), (kb, cb)] = self.damping_levels;
        if k == ka {
            ca
        } else if k == kb {
            cb
        } else {
            self.law.damping(k)
        }
    }
}

impl Assembly {
    /// Mesh quantities of mesh `k` in mode `mode`.
    #[inline(always)]
    pub fn mesh_state(&self, k: usize, t: f64, y: &[f64], mode: &MeshMode) -> MeshState {
        let m = &self.meshes[k];
        assert!(y.len() >= self.n_states, "state of the wrong length");
        self.mesh_state_of(m, t, y, mode)
    }

    /// The elastic mesh deflection δ [m] and its rate [m/s]: δ(y) of the coordinates plus, for
    /// gears with runout, the kinematic error e_k(t) and its rate. `RUNOUT` false: the caller
    /// knows there is no runout (the unrolled systems, [`Unrolled::new`]), and nothing is
    /// checked.
    #[inline(always)]
    pub(super) fn deflection<const RUNOUT: bool>(
        &self,
        m: &MeshElement,
        t: f64,
        y: &[f64],
        rates: &[f64],
    ) -> (f64, f64) {
        let (dte, dte_rate) = (m.dte(y), m.dte_rate(rates));
        match &m.runout {
            Some(r) if RUNOUT => {
                let (e, rate) = self.runout_error(r, t);
                if m.moving_centre {
                    let (d, d_rate) = self.turned_line(m, r, t, y, Some(rates));
                    return (dte + e + d, dte_rate + rate + d_rate);
                }
                (dte + e, dte_rate + rate)
            }
            _ => (dte, dte_rate),
        }
    }

    /// The elastic mesh deflection δ [m] alone (see [`Self::deflection`]).
    #[inline(always)]
    pub(super) fn deflection_at(&self, m: &MeshElement, t: f64, y: &[f64]) -> f64 {
        match &m.runout {
            None => m.dte(y),
            Some(r) if m.moving_centre => {
                m.dte(y) + self.runout_error(r, t).0 + self.turned_line(m, r, t, y, None).0
            }
            Some(r) => m.dte(y) + self.runout_error(r, t).0,
        }
    }

    /// The kinematic error e_k(t) of runout [m] and its rate [m/s]: Σ_g c_g·cos φ_g + s_g·sin φ_g
    /// over both gears, φ_g = r_g(t) + γ_g their nominal angles (kept out of line: a mesh
    /// without runout never calls it).
    #[inline(never)]
    fn runout_error(&self, r: &super::assembly::MeshRunout, t: f64) -> (f64, f64) {
        let (mut e, mut rate) = (0.0, 0.0);
        for s in &r.sides {
            let (sn, cs, speed) = self.runout_angle(s, t);
            e += s.cos * cs + s.sin * sn;
            rate += (s.sin * cs - s.cos * sn) * speed;
        }
        (e, rate)
    }

    /// sin φ_g, cos φ_g and φ̇_g of one side of a mesh's runout at `t`.
    #[inline(always)]
    fn runout_angle(&self, s: &super::assembly::RunoutSide, t: f64) -> (f64, f64, f64) {
        let (angle, speed) = if self.ramped {
            (
                s.ratio * self.reference.angle(t),
                s.ratio * self.reference.speed_at(t),
            )
        } else {
            (s.speed * t, s.speed)
        };
        let (sn, cs) = (angle + s.phase).sin_cos();
        (sn, cs, speed)
    }

    /// The backlash half-clearance b(t) [m] of mesh `m` and its rate [m/s]: b0 and 0 unless
    /// the runout moves the centre distance (`centre_distance_variation`,
    /// [`super::assembly::CentreDistance`]).
    #[inline(always)]
    pub(super) fn clearance(&self, m: &MeshElement, t: f64) -> [f64; 2] {
        match &m.runout {
            Some(r) if r.centre.is_some() => self.moved_clearance(r, m.law.backlash, t),
            _ => [m.law.backlash, 0.0],
        }
    }

    /// The mesh force in `contact` of a mesh whose runout moves the centre distance, from
    /// δ and δ̇ (`dte`), k_m and c_m (kept out of line: the other meshes never call it).
    #[inline(never)]
    fn moved_contact_force(
        &self,
        m: &MeshElement,
        t: f64,
        contact: Contact,
        dte: [f64; 2],
        k: f64,
        c: f64,
    ) -> f64 {
        m.contact_force_with(contact, dte, k, c, self.clearance(m, t))
    }

    /// b(a(t)) and its rate for a mesh whose runout moves the centre distance.
    #[inline(never)]
    fn moved_clearance(&self, r: &super::assembly::MeshRunout, b0: f64, t: f64) -> [f64; 2] {
        let c = r.centre.as_ref().expect("a moving centre distance");
        let (da, rate) = self.centre_offset(r, t);
        let (db, db_rate) = c.clearance_change(da, rate);
        [b0 + db, db_rate]
    }

    /// a(t) − a0 [m] and its rate [m/s] of a mesh whose runout moves the centre distance.
    #[inline]
    pub(super) fn centre_offset(&self, r: &super::assembly::MeshRunout, t: f64) -> (f64, f64) {
        let [along, _] = self.centre_motion(r, t, false);
        (along[0], along[1])
    }

    /// The pitch centres' relative offset ĉ·(e_b − e_a) along the centre line and, with
    /// `across`, ĉ⊥·(e_b − e_a) across it [m], each with its rate [m/s].
    #[inline]
    pub(super) fn centre_motion(
        &self,
        r: &super::assembly::MeshRunout,
        t: f64,
        across: bool,
    ) -> [[f64; 2]; 2] {
        let c = r.centre.as_ref().expect("a moving centre distance");
        let mut out = [[0.0; 2]; 2];
        for (g, s) in r.sides.iter().enumerate() {
            let (sn, cs, speed) = self.runout_angle(s, t);
            let rows = if across { 2 } else { 1 };
            for (o, [kc, ks]) in out.iter_mut().zip([c.sides[g], c.across[g]]).take(rows) {
                o[0] += kc * cs + ks * sn;
                o[1] += (ks * cs - kc * sn) * speed;
            }
        }
        out
    }

    #[inline(always)]
    fn mesh_state_of(&self, m: &MeshElement, t: f64, y: &[f64], mode: &MeshMode) -> MeshState {
        let rates = split(y, self.n_dof).1;
        let (dte, dte_rate) = self.deflection::<true>(m, t, y, rates);
        if m.pairs.is_some() {
            let (force, stiffness) = self.pair_force(m, t, y, rates, mode);
            return MeshState {
                dte,
                dte_rate,
                stiffness,
                damping: m.law.damping(stiffness),
                force,
                contact: mode.contact,
            };
        }
        let (stiffness, damping) = self.stiffness_of(m, t, y, mode);
        let force = match mode.contact {
            Contact::Separated => 0.0,
            contact if m.moving_centre => {
                self.moved_contact_force(m, t, contact, [dte, dte_rate], stiffness, damping)
            }
            contact => m.contact_force(contact, dte, dte_rate, stiffness, damping),
        };
        MeshState {
            dte,
            dte_rate,
            stiffness,
            damping,
            force,
            contact: mode.contact,
        }
    }

    /// Mesh stiffness k_m [N/m] and damping c_m [N·s/m] of mesh `m` in `mode`: the segment's
    /// constants, or for a model whose stiffness varies inside a segment, evaluated at the mesh
    /// position.
    #[inline(always)]
    fn stiffness_of(&self, m: &MeshElement, t: f64, y: &[f64], mode: &MeshMode) -> (f64, f64) {
        if m.piecewise_constant {
            (mode.segment.constant_stiffness, mode.damping)
        } else {
            self.varying_stiffness(m, t, y, mode)
        }
    }

    /// [`Self::stiffness_of`] for a model whose stiffness varies inside a segment: kept out of
    /// line, so that nothing of it is evaluated on the piecewise-constant path.
    #[inline(never)]
    fn varying_stiffness(&self, m: &MeshElement, t: f64, y: &[f64], mode: &MeshMode) -> (f64, f64) {
        let k = m
            .stiffness
            .stiffness_in(self.mesh_position(m, t, y), &mode.segment);
        (k, m.damping(k))
    }

    /// Mesh force F_m of mesh `m` in contact mode `mode` (not separated) [N].
    #[inline(always)]
    fn contact_force_of<const RUNOUT: bool>(
        &self,
        m: &MeshElement,
        t: f64,
        y: &[f64],
        rates: &[f64],
        mode: &MeshMode,
    ) -> f64 {
        let (stiffness, damping) = self.stiffness_of(m, t, y, mode);
        let (dte, dte_rate) = self.deflection::<RUNOUT>(m, t, y, rates);
        if RUNOUT && m.moving_centre {
            let d = [dte, dte_rate];
            return self.moved_contact_force(m, t, mode.contact, d, stiffness, damping);
        }
        m.contact_force(mode.contact, dte, dte_rate, stiffness, damping)
    }

    /// Every mesh's quantities, into `out` (length ≥ number of meshes).
    #[inline]
    pub fn mesh_states(&self, t: f64, y: &[f64], modes: &Modes, out: &mut [MeshState]) {
        assert!(
            y.len() >= self.n_states && out.len() >= self.meshes.len(),
            "state or output of the wrong length"
        );
        for (k, m) in self.meshes.iter().enumerate() {
            // SAFETY: k < meshes.len() ≤ out.len(), asserted above.
            let out = unsafe { out.get_unchecked_mut(k) };
            *out = self.mesh_state_of(m, t, y, modes.mode(k));
        }
    }

    /// Torque of motor `k` [N·m] at `t`, `y` (for a constant-speed motor: the torque it takes
    /// to hold its body on the prescribed angle, from the body's equation).
    pub fn motor_torque(&self, k: usize, t: f64, y: &[f64], meshes: &[MeshState]) -> f64 {
        let m = &self.motors[k];
        match m.law {
            MotorLaw::ConstantSpeed { .. } => self.holding_torque(m.body, t, y, meshes),
            _ => self.motor_law_torque(m, t, y).0,
        }
    }

    /// Torque of load `k` [N·m] (braking, in its body's sense).
    pub fn load_torque(&self, k: usize, t: f64, y: &[f64]) -> f64 {
        let l = &self.loads[k];
        l.law.torque_at(self.body_speed(l.body, t, y))
    }

    /// Torque transmitted by shaft `k` [N·m]: k_t(θ_a − θ_b) + c_t(θ̇_a − θ̇_b).
    pub fn shaft_torque(&self, k: usize, y: &[f64]) -> f64 {
        let s = &self.shafts[k];
        let n = self.n_dof;
        s.stiffness * (y[s.a] - y[s.b]) + s.damping * (y[s.a + n] - y[s.b + n])
    }

    /// Bearing force of gear body `i` on its shaft (F_x, F_y) [N]: spring plus damper; zero
    /// for a body without bearings. For a planet of a planetary set, whose bearing sits on the
    /// carrier's pin, the force of that bearing, k_p·D + c_p·Ḋ with D the planet's deflection
    /// from its pin (super::planetary), in the carrier's turning axes.
    pub fn bearing_force(&self, i: usize, y: &[f64]) -> (f64, f64) {
        match self.bodies[i].lateral {
            Some(l) if l.kx == 0.0 && l.ky == 0.0 && !self.couplings.is_empty() => {
                let n = self.n_dof;
                let force = |coordinate: usize| {
                    self.couplings
                        .iter()
                        .find(|c| c.index[0] == coordinate && c.coef[1] == -1.0)
                        .map_or(0.0, |c| {
                            c.stiffness * c.deflection(&y[..n], c.offset)
                                + c.damping * c.deflection(&y[n..2 * n], 0.0)
                        })
                };
                (force(l.x), force(l.y))
            }
            Some(l) => (
                l.kx * y[l.x] + l.cx * y[l.vx],
                l.ky * y[l.y] + l.cy * y[l.vy],
            ),
            None => (0.0, 0.0),
        }
    }

    /// Motor torque and the rate of its PI integral (0 for other laws).
    #[inline(always)]
    fn motor_law_torque(&self, m: &super::assembly::MotorElement, t: f64, y: &[f64]) -> (f64, f64) {
        match m.law {
            MotorLaw::ConstantTorque { torque } => (torque, 0.0),
            MotorLaw::Pi {
                kp,
                ki,
                torque_limit,
                ..
            } => {
                let error = m.set_speed.speed_at(t) - self.body_speed(m.body, t, y);
                let z = m.integral.map_or(0.0, |i| y[i]);
                pi_torque(kp, ki, torque_limit, error, z)
            }
            MotorLaw::ConstantSpeed { .. } => (0.0, 0.0),
            ref law => (
                law.torque_at(self.body_speed(m.body, t, y)).unwrap_or(0.0),
                0.0,
            ),
        }
    }

    /// The torque a constant-speed motor applies to hold body `i` on its prescribed rotation:
    /// what the body's free equation lacks to give the prescribed acceleration.
    fn holding_torque(&self, i: usize, t: f64, y: &[f64], meshes: &[MeshState]) -> f64 {
        assert!(y.len() >= self.n_states, "state of the wrong length");
        let mut q = self.constant_forces[..self.n_dof].to_vec();
        self.apply_drives(t, y, &mut q, |_, _| {});
        for (m, s) in self.meshes.iter().zip(meshes) {
            m.apply(s.force, &mut q);
            if m.moving_centre {
                self.apply_turned_line(m, t, s.force, &mut q);
            }
        }
        self.apply_shafts(y, &mut q);
        let b = &self.bodies[i];
        let accel = if self.ramped {
            b.ratio * self.reference.acceleration(t)
        } else {
            0.0
        };
        let (fx, fy) = match b.lateral {
            Some(l) => (
                q[l.x] - l.cx * y[l.vx] - l.kx * y[l.x],
                q[l.y] - b.weight - l.cy * y[l.vy] - l.ky * y[l.y],
            ),
            None => (0.0, 0.0),
        };
        let torque = q[b.psi];
        if b.rho == 0.0 {
            return b.inertia * accel - torque;
        }
        let s = b.sense as f64;
        let phi = self.reference_angle(b, t) + y[b.psi] + b.beta;
        let (sp, cp) = phi.sin_cos();
        let phid = self.reference_speed(b, t) + y[b.vpsi];
        let cent = b.mass * b.rho * phid * phid;
        let (fx, fy) = (fx + cent * cp, fy + s * cent * sp);
        let q_total = torque - s * b.weight * b.rho * cp;
        match b.lateral {
            Some(_) => b.inertia * accel - (q_total + b.rho * (sp * fx - s * cp * fy)),
            None => (b.inertia + b.mass * b.rho * b.rho) * accel - q_total,
        }
    }

    /// The nominal rotation at `t`.
    #[inline(always)]
    fn nominal(&self, t: f64, ramped: bool) -> Nominal {
        if ramped {
            Nominal {
                t,
                ramped: true,
                angle: self.reference.angle(t),
                speed: self.reference.speed_at(t),
                acceleration: self.reference.acceleration(t),
            }
        } else {
            Nominal {
                t,
                ramped: false,
                angle: 0.0,
                speed: 0.0,
                acceleration: 0.0,
            }
        }
    }

    /// Adds the torques of the motors and loads whose torque varies to `q` (which starts from
    /// `constant_forces`: the constant ones), motors first; `integral_rate(i, ż)` receives the
    /// rate of each PI integral state i.
    #[inline(always)]
    fn apply_drives(
        &self,
        t: f64,
        y: &[f64],
        q: &mut [f64],
        mut integral_rate: impl FnMut(usize, f64),
    ) {
        for &k in &self.varying_motors {
            let m = &self.motors[k];
            let (torque, rate) = self.motor_law_torque(m, t, y);
            add(q, self.bodies[m.body].psi, torque);
            if let Some(i) = m.integral {
                integral_rate(i, rate);
            }
        }
        for &k in &self.varying_loads {
            let l = &self.loads[k];
            let b = &self.bodies[l.body];
            add(
                q,
                b.psi,
                -l.law.torque_at(self.reference_speed(b, t) + at(y, b.vpsi)),
            );
        }
    }

    /// Shaft torques into `q`.
    #[inline(always)]
    fn apply_shafts(&self, y: &[f64], q: &mut [f64]) {
        for s in &self.shafts {
            let n = self.n_dof;
            let torque = s.stiffness * (at(y, s.a) - at(y, s.b))
                + s.damping * (at(y, s.a + n) - at(y, s.b + n));
            add(q, s.a, -torque);
            add(q, s.b, torque);
        }
    }

    /// The planet bearings, torsional supports and turning-frame terms of planetary sets into
    /// `q` (super::planetary).
    #[inline(always)]
    fn apply_planetary(&self, y: &[f64], q: &mut [f64]) {
        let (pos, rates) = y.split_at(self.n_dof);
        for c in &self.couplings {
            let f =
                c.stiffness * c.deflection(pos, c.offset) + c.damping * c.deflection(rates, 0.0);
            c.apply(f, q);
        }
        for f in &self.frames {
            f.apply(pos, rates, q);
        }
    }

    /// Time derivative `dy = f(t, y)` in modes `modes` (arrays of the integrator's size
    /// N ≥ n_states).
    ///
    /// The generalised forces Q start from the constant torques; the varying motors and loads,
    /// the meshes in contact and the shafts add theirs, in that order. Each body then solves its
    /// own mass block and writes its own rows: dq/dt = q̇ and its accelerations.
    #[inline(always)]
    pub fn derivatives_into<const N: usize>(
        &self,
        t: f64,
        y: &[f64; N],
        modes: &Modes,
        dy: &mut [f64; N],
    ) {
        self.derivatives_counted::<N, DYNAMIC, DYNAMIC, DYNAMIC, true>(t, y, modes, dy)
    }

    /// [`Self::derivatives_into`] over `M` meshes, `P` plain gears and `L` other gears with
    /// bearings ([`DYNAMIC`]: as many as the assembly holds; a fixed count is the assembly's,
    /// checked by [`Unrolled::new`]). `GENERAL` false: the assembly has nothing else (no
    /// extras) and no ramp.
    #[inline(always)]
    fn derivatives_counted<
        const N: usize,
        const M: usize,
        const P: usize,
        const L: usize,
        const GENERAL: bool,
    >(
        &self,
        t: f64,
        y: &[f64; N],
        modes: &Modes,
        dy: &mut [f64; N],
    ) {
        debug_assert!(self.n_states <= N);
        debug_assert!(GENERAL || !(self.extras || self.ramped || self.has_runout()));
        let n = self.n_dof;
        let extras = GENERAL && self.extras;
        let nominal = self.nominal(t, GENERAL && self.ramped);
        let mut q: [f64; N] = self.constant_forces[..N]
            .try_into()
            .expect("N ≤ MAX_STATES");
        if extras {
            self.apply_drives(t, y, &mut q, |i, rate| set(dy, i, rate));
        }
        let rates = split(y, n).1;
        for k in 0..count::<M>(self.meshes.len()) {
            // SAFETY: k < count ≤ meshes.len() (see `count`).
            let m = unsafe { self.meshes.get_unchecked(k) };
            let mode = modes.mode(k);
            if mode.contact != Contact::Separated {
                let f = if extras && m.pairs.is_some() {
                    self.pair_force(m, t, y, rates, mode).0
                } else {
                    self.contact_force_of::<GENERAL>(m, t, y, rates, mode)
                };
                m.apply(f, &mut q);
                if GENERAL && m.moving_centre {
                    self.apply_turned_line(m, t, f, &mut q);
                }
            }
        }
        if extras {
            self.apply_shafts(y, &mut q);
            self.apply_planetary(y, &mut q);
        }
        let (dq, dv) = split_mut(dy, n);
        for i in 0..count::<P>(self.plain.len()) {
            // SAFETY: i < count ≤ plain.len() (see `count`).
            let b = unsafe { self.plain.get_unchecked(i) };
            solve_lateral::<false>(b, &nominal, y, rates, &q, dq, dv);
        }
        for i in 0..count::<L>(self.lateral.len()) {
            // SAFETY: i < count ≤ lateral.len() (see `count`).
            let b = unsafe { self.lateral.get_unchecked(i) };
            solve_lateral::<true>(b, &nominal, y, rates, &q, dq, dv);
        }
        if extras {
            for b in &self.spinning {
                solve_spin(b, &nominal, y, rates, &q, dq, dv);
            }
        }
    }
}

/// An element count of the right-hand side's loops meaning "as many as the assembly holds".
const DYNAMIC: usize = usize::MAX;

/// The trip count of a loop over `len` elements counted by `C`: `len` for [`DYNAMIC`], else the
/// constant `C` (the loop is unrolled). A fixed count is used only by [`Unrolled`], whose only
/// constructor checked that it equals `len` (the assembly is borrowed immutably meanwhile).
/// Either way the count is ≤ len, so the elements below it may be read without a bounds check.
#[inline(always)]
fn count<const C: usize>(len: usize) -> usize {
    if C == DYNAMIC {
        len
    } else {
        debug_assert_eq!(C, len);
        C
    }
}

/// Solves the mass block of gear `b` (with bearings) for its accelerations, see the module
/// docs; writes its rows of `dq` (= `dy[..n_dof]`) and `dv` (= `dy[n_dof..]`). `GENERAL` is
/// false for a plain gear (concentric and free): its flags are then known and not checked.
#[inline(always)]
fn solve_lateral<const GENERAL: bool>(
    b: &LateralBlock,
    nominal: &Nominal,
    y: &[f64],
    rates: &[f64],
    q: &[f64],
    dq: &mut [f64],
    dv: &mut [f64],
) {
    let (x, yi, psi) = (b.x, b.x + 1, b.x + 2);
    let mut fx = at(q, x) - b.cx * at(rates, x) - b.kx * at(y, x);
    let mut fy = at(q, yi) - b.weight - b.cy * at(rates, yi) - b.ky * at(y, yi);
    let torque = at(q, psi);
    let accel_ref = if nominal.ramped {
        nominal.acceleration(b.ratio)
    } else {
        0.0
    };
    let (ax, ay, psidd) = if GENERAL && b.eccentric {
        let phi = nominal.angle(b.ratio, b.speed) + at(y, psi) + b.beta;
        let (sp, cp) = phi.sin_cos();
        // s·cos φ: the sense enters the block only through it (exact, s = ±1).
        let scp = b.sense * cp;
        let phid = nominal.speed(b.ratio, b.speed) + at(rates, psi);
        let cent = b.mass_rho * phid * phid;
        fx += cent * cp;
        fy += b.sense * (cent * sp);
        let psidd = if b.prescribed {
            accel_ref
        } else {
            (torque - b.weight_rho * scp + b.rho * (sp * fx - scp * fy)) * b.inv_inertia
        };
        (
            fx * b.inv_mass + b.rho * sp * psidd,
            fy * b.inv_mass - b.rho * scp * psidd,
            psidd,
        )
    } else {
        let psidd = if GENERAL && b.prescribed {
            accel_ref
        } else {
            torque * b.inv_inertia
        };
        (fx * b.inv_mass, fy * b.inv_mass, psidd)
    };
    set(dq, x, at(rates, x));
    set(dq, yi, at(rates, yi));
    set(dq, psi, at(rates, psi));
    set(dv, x, ax);
    set(dv, yi, ay);
    set(dv, psi, psidd - accel_ref);
}

/// Solves the equation of body `b` that only turns; writes its rows of `dq` and `dv`.
#[inline(always)]
fn solve_spin(
    b: &SpinBlock,
    nominal: &Nominal,
    y: &[f64],
    rates: &[f64],
    q: &[f64],
    dq: &mut [f64],
    dv: &mut [f64],
) {
    let psi = b.psi;
    let accel_ref = nominal.acceleration(b.ratio);
    let psidd = if b.prescribed {
        accel_ref
    } else if b.eccentric {
        let phi = nominal.angle(b.ratio, b.speed) + at(y, psi) + b.beta;
        (at(q, psi) - b.weight_torque * phi.cos()) * b.inv_inertia
    } else {
        at(q, psi) * b.inv_inertia
    };
    set(dq, psi, at(rates, psi));
    set(dv, psi, psidd - accel_ref);
}

/// One guard of the assembled system, decoded from the integrator's guard index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Guard {
    /// The contact of mesh `mesh` changes (drive or back flank separates, or a flank engages).
    Contact {
        /// Mesh index.
        mesh: usize,
        /// For a separated mesh: true when the drive flank engages (δ rises to b0), false for
        /// the back flank; for a mesh in contact: unused (false).
        drive: bool,
    },
    /// A tooth pair of a tooth-pair mesh touches or leaves its mating flank.
    Pair {
        /// Mesh index.
        mesh: usize,
        /// Slot of the pair (super::pairs).
        slot: usize,
        /// The back flank (else the drive flank).
        back: bool,
    },
    /// An angle-phased mesh reaches the end of its stiffness segment.
    SegmentEnd {
        /// Mesh index.
        mesh: usize,
    },
    /// An angle-phased mesh turns back out of its segment.
    SegmentStart {
        /// Mesh index.
        mesh: usize,
    },
}

impl Assembly {
    /// The guards of `modes` in integrator order, and how many.
    #[inline(always)]
    fn write_guards<const M: usize>(
        &self,
        t: f64,
        y: &[f64],
        modes: &Modes,
        out: &mut [f64; MAX_GUARDS],
    ) -> usize {
        let mut n = 0;
        for k in 0..count::<M>(self.meshes.len()) {
            // SAFETY: k < count ≤ meshes.len() (see `count`).
            let m = unsafe { self.meshes.get_unchecked(k) };
            let mode = modes.mode(k);
            // An unrolled system (M fixed) has no runout (`Unrolled::new`).
            let dte = if M == DYNAMIC {
                self.deflection_at(m, t, y)
            } else {
                m.dte(y)
            };
            let b0 = if M == DYNAMIC {
                self.clearance(m, t)[0]
            } else {
                m.law.backlash
            };
            if M == DYNAMIC && m.pairs.is_some() {
                n = self.write_pair_guards(m, mode, t, y, out, n);
            } else {
                match mode.contact {
                    Contact::Drive => {
                        out[n] = dte - b0;
                        n += 1;
                    }
                    Contact::Separated => {
                        out[n] = b0 - dte;
                        out[n + 1] = dte + b0;
                        n += 2;
                    }
                    Contact::Back => {
                        out[n] = -b0 - dte;
                        n += 1;
                    }
                }
            }
            if m.angle_phased && mode.segment.end.is_finite() {
                let u = self.mesh_position(m, t, y);
                out[n] = mode.segment.end - u;
                out[n + 1] = u - mode.segment.start;
                n += 2;
            }
        }
        n
    }

    /// The earliest known end of a time-phased mesh's segment in `modes` (∞ if none).
    #[inline(always)]
    fn mode_end<const M: usize>(&self, modes: &Modes) -> f64 {
        let mut end = f64::INFINITY;
        for k in 0..count::<M>(self.meshes.len()) {
            // SAFETY: k < count ≤ meshes.len() (see `count`).
            let m = unsafe { self.meshes.get_unchecked(k) };
            let mode = modes.mode(k);
            if !m.angle_phased && mode.segment.end.is_finite() {
                end = end.min(self.time_of_mesh_position(m, mode.segment.end));
            }
        }
        end
    }

    /// Decodes guard index `which` of `modes`.
    pub fn guard(&self, which: usize, modes: &Modes) -> Guard {
        let mut n = 0;
        for (k, (m, mode)) in self.meshes.iter().zip(modes.meshes()).enumerate() {
            let contact_guards = if m.pairs.is_some() {
                mode.pairs.guards()
            } else if mode.contact == Contact::Separated {
                2
            } else {
                1
            };
            if which < n + contact_guards && m.pairs.is_some() {
                let (slot, back) = mode.pairs.guard(which - n);
                return Guard::Pair {
                    mesh: k,
                    slot,
                    back,
                };
            }
            if which < n + contact_guards {
                return Guard::Contact {
                    mesh: k,
                    drive: mode.contact == Contact::Separated && which == n,
                };
            }
            n += contact_guards;
            if m.phase == MeshPhase::Angle && mode.segment.end.is_finite() {
                if which == n {
                    return Guard::SegmentEnd { mesh: k };
                }
                if which == n + 1 {
                    return Guard::SegmentStart { mesh: k };
                }
                n += 2;
            }
        }
        unreachable!("guard index {which} beyond the {n} guards of the modes")
    }
}

impl Assembly {
    /// True when the right-hand side is linear with constant coefficients in every mode, so
    /// that [`crate::integrator::Method::Exact`] applies: every mesh's stiffness is a constant
    /// or rectangular wave driven by time, without runout or tooth pairs; no gear is eccentric
    /// or held at a prescribed speed; the reference is not ramped; every motor and load torque
    /// is constant; no planetary member turns a frame. Shafts, rotors and planet bearings are
    /// linear springs and masses and may be there.
    pub fn linear_between_switches(&self) -> bool {
        self.linearity().is_ok()
    }

    /// [`Self::linear_between_switches`], or the first reason why not (a phrase naming the
    /// keys that make it so).
    pub fn linearity(&self) -> Result<(), &'static str> {
        let why = if self.bodies.iter().any(|b| b.rho != 0.0) {
            "a gear has mass eccentricity (eccentricity ≠ 0: the inertia terms turn with the gear)"
        } else if self.bodies.iter().any(|b| b.prescribed) || !self.lateral.is_empty() {
            "a gear is held at a prescribed speed"
        } else if self.meshes.iter().any(|m| !m.piecewise_constant) {
            "a mesh's stiffness varies inside a segment (mesh.model is not \"constant\" or \"rectangular\", or a tooth fault or error makes it vary)"
        } else if self.meshes.iter().any(|m| m.angle_phased) {
            "a mesh's stiffness follows the pinion's actual angle (mesh.phase = \"angle\")"
        } else if self.meshes.iter().any(|m| m.runout.is_some()) {
            "a gear has runout (its kinematic error is a function of time)"
        } else if self.meshes.iter().any(|m| m.pairs.is_some()) {
            "a mesh has tooth-pair contact"
        } else if self.ramped {
            "the speed is ramped or fluctuates"
        } else if !(self.varying_motors.is_empty() && self.varying_loads.is_empty()) {
            "a motor or load torque depends on time or speed"
        } else if !self.frames.is_empty() {
            "a planetary carrier turns (turning-frame terms)"
        } else {
            return Ok(());
        };
        Err(why)
    }

    /// The name of the linear field of `modes` (each mesh's contact and stiffness level, hashed
    /// FNV-1a), when the assembly is [`Self::linear_between_switches`].
    fn linear_mode_key(&self, modes: &Modes) -> Option<u64> {
        if !self.linear_between_switches() {
            return None;
        }
        let mut key: u64 = 0xcbf2_9ce4_8422_2325;
        let mut mix = |v: u64| {
            key ^= v;
            key = key.wrapping_mul(0x0000_0100_0000_01b3);
        };
        for mode in modes.meshes() {
            mix(mode.contact.code() as u64);
            mix(mode.segment.constant_stiffness.to_bits());
        }
        Some(key)
    }
}

impl<const N: usize> HybridSystem<N> for Assembly {
    type Mode = Modes;

    #[inline(always)]
    fn derivatives(&self, t: f64, y: &[f64; N], mode: &Modes, dy: &mut [f64; N]) {
        self.derivatives_into(t, y, mode, dy)
    }

    fn mode_end_time(&self, modes: &Modes) -> f64 {
        self.mode_end::<DYNAMIC>(modes)
    }

    fn mode_after_end(&self, t: f64, y: &[f64; N], modes: &Modes) -> Modes {
        let mut next = *modes;
        for (m, mode) in self.meshes.iter().zip(next.meshes_mut()) {
            if m.phase == MeshPhase::Time
                && mode.segment.end.is_finite()
                && self.time_of_mesh_position(m, mode.segment.end) <= t
            {
                let segment = self.next_segment(m, &mode.segment);
                *mode = self.mode_in_segment(m, mode, segment, t, y);
            }
        }
        next
    }

    #[inline(always)]
    fn guards(&self, t: f64, y: &[f64; N], modes: &Modes, out: &mut [f64; MAX_GUARDS]) -> usize {
        debug_assert!(self.n_states <= N);
        self.write_guards::<DYNAMIC>(t, y, modes, out)
    }

    /// δ ∓ b0 is linear in the state; the angle-driven mesh position is affine in t and θ for
    /// a constant reference speed (with a ramp it is quadratic in t, so the bound is not used).
    #[inline(always)]
    fn guards_are_affine(&self, _modes: &Modes) -> bool {
        self.affine_guards
    }

    fn linear_key(&self, modes: &Modes) -> Option<u64> {
        self.linear_mode_key(modes)
    }

    fn mode_after_guard(&self, which: usize, t: f64, y: &[f64; N], modes: &Modes) -> Modes {
        let mut next = *modes;
        match self.guard(which, modes) {
            Guard::Contact { mesh, drive } => {
                let mode = &mut next.meshes_mut()[mesh];
                mode.contact = match (mode.contact, drive) {
                    (Contact::Drive | Contact::Back, _) => Contact::Separated,
                    (Contact::Separated, true) => Contact::Drive,
                    (Contact::Separated, false) => Contact::Back,
                };
            }
            Guard::Pair { mesh, slot, back } => {
                let m = &self.meshes[mesh];
                let mode = &mut next.meshes_mut()[mesh];
                *mode = self.pair_mode_after_guard(m, mode, slot, back, t, y);
            }
            Guard::SegmentEnd { mesh } => {
                let m = &self.meshes[mesh];
                let mode = &mut next.meshes_mut()[mesh];
                let segment = self.next_segment(m, &mode.segment);
                *mode = self.mode_in_segment(m, mode, segment, t, y);
            }
            Guard::SegmentStart { mesh } => {
                let m = &self.meshes[mesh];
                let u = self.mesh_position(m, t, y);
                let mode = &mut next.meshes_mut()[mesh];
                *mode = self.mode_in_segment(m, mode, self.segment_at_position(m, u), t, y);
            }
        }
        next
    }

    fn absolute_tolerance(&self, atol: f64) -> [f64; N] {
        // atol is a length [m]: angles are weighed by their arc length on the base circle (for
        // a rotor, the smallest base radius of the drivetrain), velocities by the grid mesh's
        // circular frequency, so every component is judged in metres.
        let r_min = self
            .bodies
            .iter()
            .map(|b| b.radius)
            .filter(|&r| r > 0.0)
            .fold(f64::INFINITY, f64::min);
        let r_min = if r_min.is_finite() { r_min } else { 1.0 };
        let n = self.n_dof;
        let w = self.grid_mesh_circular_frequency;
        let mut tol = [0.0; N];
        for b in &self.bodies {
            if let Some(l) = b.lateral {
                tol[l.x] = atol;
                tol[l.y] = atol;
            }
            let r = if b.radius > 0.0 { b.radius } else { r_min };
            tol[b.psi] = atol / r;
        }
        for i in 0..n {
            tol[i + n] = tol[i] * w;
        }
        for i in 2 * n..self.n_states {
            tol[i] = atol / r_min;
        }
        // Padding beyond n_states stays zero with zero error; any positive weight keeps 0/0 out.
        for t in tol.iter_mut().skip(self.n_states) {
            *t = 1.0;
        }
        tol
    }

    fn active_states(&self) -> usize {
        self.n_states
    }

    fn relative_scale_cap(&self) -> [f64; N] {
        let mut cap = [f64::INFINITY; N];
        for b in &self.bodies {
            cap[b.psi] = std::f64::consts::TAU;
        }
        cap
    }
}

/// The assembly as a system whose element counts are fixed at compile time: `MESHES` meshes,
/// `PLAIN` plain gears (with bearings, concentric, free), `OTHER` other gears with bearings
/// (eccentric or held at a constant speed) and nothing else (no bodies that only turn, no
/// shafts, speed-dependent motors or loads, no ramp). The right-hand side, the guards and the
/// mode end are the assembly's own generic code with these counts as constants, so that the
/// element loops are unrolled; every other method is the assembly's.
#[derive(Debug, Clone, Copy)]
pub struct Unrolled<'a, const MESHES: usize, const PLAIN: usize, const OTHER: usize> {
    assembly: &'a Assembly,
}

impl<'a, const M: usize, const P: usize, const L: usize> Unrolled<'a, M, P, L> {
    /// `assembly` with its counts fixed, if it has exactly `M` meshes, `P` plain and `L` other
    /// gears with bearings and nothing else.
    pub fn new(assembly: &'a Assembly) -> Option<Self> {
        let fits = M != DYNAMIC
            && P != DYNAMIC
            && L != DYNAMIC
            && assembly.meshes.len() == M
            && assembly.plain.len() == P
            && assembly.lateral.len() == L
            && !assembly.extras
            && !assembly.ramped
            && !assembly.has_runout();
        fits.then_some(Unrolled { assembly })
    }

    /// The assembly.
    pub fn assembly(&self) -> &'a Assembly {
        self.assembly
    }
}

impl<const N: usize, const M: usize, const P: usize, const L: usize> HybridSystem<N>
    for Unrolled<'_, M, P, L>
{
    type Mode = Modes;

    #[inline(always)]
    fn derivatives(&self, t: f64, y: &[f64; N], mode: &Modes, dy: &mut [f64; N]) {
        self.assembly
            .derivatives_counted::<N, M, P, L, false>(t, y, mode, dy)
    }

    #[inline(always)]
    fn mode_end_time(&self, modes: &Modes) -> f64 {
        self.assembly.mode_end::<M>(modes)
    }

    fn mode_after_end(&self, t: f64, y: &[f64; N], modes: &Modes) -> Modes {
        HybridSystem::<N>::mode_after_end(self.assembly, t, y, modes)
    }

    #[inline(always)]
    fn guards(&self, t: f64, y: &[f64; N], modes: &Modes, out: &mut [f64; MAX_GUARDS]) -> usize {
        debug_assert!(self.assembly.n_states <= N);
        self.assembly.write_guards::<M>(t, y, modes, out)
    }

    #[inline(always)]
    fn guards_are_affine(&self, modes: &Modes) -> bool {
        HybridSystem::<N>::guards_are_affine(self.assembly, modes)
    }

    fn mode_after_guard(&self, which: usize, t: f64, y: &[f64; N], modes: &Modes) -> Modes {
        HybridSystem::<N>::mode_after_guard(self.assembly, which, t, y, modes)
    }

    fn linear_key(&self, modes: &Modes) -> Option<u64> {
        self.assembly.linear_mode_key(modes)
    }

    fn absolute_tolerance(&self, atol: f64) -> [f64; N] {
        HybridSystem::<N>::absolute_tolerance(self.assembly, atol)
    }

    fn active_states(&self) -> usize {
        HybridSystem::<N>::active_states(self.assembly)
    }

    fn relative_scale_cap(&self) -> [f64; N] {
        HybridSystem::<N>::relative_scale_cap(self.assembly)
    }
}
