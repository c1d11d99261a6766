//! The right-hand side of the assembled drivetrain: element forces, then each body's mass block
//! solved in closed form (docs/drivetrain.md §1–2, docs/model.md §2).
//!
//! Forces are gathered into the generalised-force vector Q in a fixed order — motors, loads,
//! meshes, shafts — and each body then solves its own block. A gear with bearings and mass
//! eccentricity ρ has the symmetric 3×3 block of MODEL.md §2 with the signs its sense s gives:
//! with F̃x, F̃y the forces on its centre (bearings, weight, meshes, centripetal term
//! m·ρ·φ̇²·(cos φ, s·sin φ) moved to the right) and Q its torque (less the gravity torque
//! s·m·g·ρ·cos φ), `I·ψ̈ = Q + ρ(sin φ·F̃x − s·cos φ·F̃y)`, `ẍ = F̃x/m + ρ·sin φ·ψ̈`,
//! `ÿ = F̃y/m − s·ρ·cos φ·ψ̈` (I about the mass centre). A gear without bearings turns about its
//! fixed centre, `(I + mρ²)·ψ̈ = Q − s·m·g·ρ·cos φ`; a rotor `I·ψ̈ = Q`. Nothing is allocated;
//! the element lists are concrete types, so the loops are monomorphised and branch-light.

use super::assembly::{Assembly, Body, MeshElement, MeshMode, MeshState, Modes};
use super::drive::pi_torque;
use super::model::MotorLaw;
use crate::integrator::{HybridSystem, MAX_GUARDS};
use crate::mesh::{Contact, MeshPhase};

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

    /// δ̇ [m/s].
    #[inline(always)]
    pub(super) fn dte_rate(&self, y: &[f64]) -> f64 {
        let (i, c) = (&self.rate_index, &self.coef);
        c[0] * at(y, i[0])
            + c[1] * at(y, i[1])
            + c[3] * at(y, i[3])
            + c[4] * at(y, i[4])
            + (c[2] * at(y, i[2]) + c[5] * at(y, i[5]))
    }

    /// Adds the generalised forces −F·∂δ/∂q of a mesh force `f` [N] to `q`: −F·n and −F·R_a on
    /// the driver, +F·n and +F·R_b on the driven gear.
    #[inline(always)]
    fn apply(&self, f: f64, q: &mut [f64]) {
        for j in 0..6 {
            add(q, self.index[j], -f * self.coef[j]);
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
        self.mesh_state_of(m, t, y, mode)
    }

    #[inline(always)]
    fn mesh_state_of(&self, m: &MeshElement, t: f64, y: &[f64], mode: &MeshMode) -> MeshState {
        let dte = m.dte(y);
        let dte_rate = m.dte_rate(y);
        let stiffness = m
            .stiffness
            .stiffness_in(self.mesh_position(m, t, y), &mode.segment);
        let damping = m.damping(stiffness);
        let force = m.law.force(mode.contact, dte, dte_rate, stiffness, damping);
        MeshState {
            dte,
            dte_rate,
            stiffness,
            damping,
            force,
            contact: mode.contact,
        }
    }

    /// Every mesh's quantities, into `out` (length ≥ number of meshes).
    pub fn mesh_states(&self, t: f64, y: &[f64], modes: &Modes, out: &mut [MeshState]) {
        for (k, mode) in modes.meshes().iter().enumerate() {
            out[k] = self.mesh_state(k, t, y, mode);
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
    /// for a body without bearings.
    pub fn bearing_force(&self, i: usize, y: &[f64]) -> (f64, f64) {
        match self.bodies[i].lateral {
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
        let mut q = vec![0.0; self.n_dof];
        self.apply_drives(t, y, &mut q, &mut []);
        for (m, s) in self.meshes.iter().zip(meshes) {
            m.apply(s.force, &mut q);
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

    /// Gathers the generalised forces of motors, loads, meshes and shafts into `q`, in that
    /// order; the PI integral rates go to `z_rates` (one per PI motor, when long enough).
    #[inline(always)]
    fn gather_forces(&self, t: f64, y: &[f64], modes: &Modes, q: &mut [f64], z_rates: &mut [f64]) {
        self.apply_drives(t, y, q, z_rates);
        for (m, mode) in self.meshes.iter().zip(modes.meshes.iter()) {
            if mode.contact != Contact::Separated {
                let f = self.mesh_state_of(m, t, y, mode).force;
                m.apply(f, q);
            }
        }
        self.apply_shafts(y, q);
    }

    /// Motor and load torques into `q`.
    #[inline(always)]
    fn apply_drives(&self, t: f64, y: &[f64], q: &mut [f64], z_rates: &mut [f64]) {
        let mut k_pi = 0;
        for m in &self.motors {
            let (torque, rate) = self.motor_law_torque(m, t, y);
            add(q, self.bodies[m.body].psi, torque);
            if m.integral.is_some() {
                if let Some(z) = z_rates.get_mut(k_pi) {
                    *z = rate;
                }
                k_pi += 1;
            }
        }
        for l in &self.loads {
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

    /// Solves body `b`'s mass block for its accelerations; writes them into `dy`.
    #[inline(always)]
    fn solve_body(&self, b: &Body, t: f64, y: &[f64], q: &[f64], dy: &mut [f64]) {
        let accel_ref = if self.ramped {
            b.ratio * self.reference.acceleration(t)
        } else {
            0.0
        };
        set(dy, b.psi, at(y, b.vpsi));
        let Some(l) = &b.lateral else {
            let psidd = if b.prescribed {
                accel_ref
            } else if b.rho != 0.0 {
                let phi = self.reference_angle(b, t) + at(y, b.psi) + b.beta;
                let torque = at(q, b.psi) - b.sense as f64 * b.weight * b.rho * phi.cos();
                torque * b.inv_inertia_about_centre
            } else {
                at(q, b.psi) * b.inv_inertia
            };
            set(dy, b.vpsi, psidd - accel_ref);
            return;
        };
        let mut fx = at(q, l.x) - l.cx * at(y, l.vx) - l.kx * at(y, l.x);
        let mut fy = at(q, l.y) - b.weight - l.cy * at(y, l.vy) - l.ky * at(y, l.y);
        let torque = at(q, b.psi);
        let (ax, ay, psidd) = if b.rho != 0.0 {
            let (sp, cp) = (self.reference_angle(b, t) + at(y, b.psi) + b.beta).sin_cos();
            let phid = self.reference_speed(b, t) + at(y, b.vpsi);
            let cent = b.mass * b.rho * phid * phid;
            fx += cent * cp;
            let psidd;
            if b.sense > 0 {
                fy += cent * sp;
                let torque = torque - b.weight * b.rho * cp;
                psidd = if b.prescribed {
                    accel_ref
                } else {
                    (torque + b.rho * (sp * fx - cp * fy)) * b.inv_inertia
                };
                (
                    fx * b.inv_mass + b.rho * sp * psidd,
                    fy * b.inv_mass - b.rho * cp * psidd,
                    psidd,
                )
            } else {
                fy -= cent * sp;
                let torque = torque + b.weight * b.rho * cp;
                psidd = if b.prescribed {
                    accel_ref
                } else {
                    (torque + b.rho * (sp * fx + cp * fy)) * b.inv_inertia
                };
                (
                    fx * b.inv_mass + b.rho * sp * psidd,
                    fy * b.inv_mass + b.rho * cp * psidd,
                    psidd,
                )
            }
        } else {
            let psidd = if b.prescribed {
                accel_ref
            } else {
                torque * b.inv_inertia
            };
            (fx * b.inv_mass, fy * b.inv_mass, psidd)
        };
        set(dy, l.x, at(y, l.vx));
        set(dy, l.y, at(y, l.vy));
        set(dy, l.vx, ax);
        set(dy, l.vy, ay);
        set(dy, b.vpsi, psidd - accel_ref);
    }

    /// Time derivative `dy = f(t, y)` in modes `modes` (slices of length ≥ n_states).
    #[inline(always)]
    pub fn derivatives_into<const N: usize>(
        &self,
        t: f64,
        y: &[f64; N],
        modes: &Modes,
        dy: &mut [f64; N],
    ) {
        let n = self.n_dof;
        let mut q = [0.0; N];
        // Each body writes its own rows: dq/dt = q̇ and its accelerations.
        let mut z_rates = [0.0; 4];
        self.gather_forces(t, y, modes, &mut q[..n], &mut z_rates);
        for b in &self.bodies {
            self.solve_body(b, t, y, &q, dy);
        }
        if !self.has_pi {
            return;
        }
        let mut k_pi = 0;
        for m in &self.motors {
            if let Some(i) = m.integral {
                dy[i] = z_rates.get(k_pi).copied().unwrap_or(0.0);
                k_pi += 1;
            }
        }
    }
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
    fn write_guards(&self, t: f64, y: &[f64], modes: &Modes, out: &mut [f64; MAX_GUARDS]) -> usize {
        let mut n = 0;
        for (m, mode) in self.meshes.iter().zip(modes.meshes.iter()) {
            let dte = m.dte(y);
            let b0 = m.law.backlash;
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
            if m.phase == MeshPhase::Angle && mode.segment.end.is_finite() {
                let u = self.mesh_position(m, t, y);
                out[n] = mode.segment.end - u;
                out[n + 1] = u - mode.segment.start;
                n += 2;
            }
        }
        n
    }

    /// Decodes guard index `which` of `modes`.
    pub fn guard(&self, which: usize, modes: &Modes) -> Guard {
        let mut n = 0;
        for (k, (m, mode)) in self.meshes.iter().zip(modes.meshes()).enumerate() {
            let contact_guards = if mode.contact == Contact::Separated {
                2
            } else {
                1
            };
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

impl<const N: usize> HybridSystem<N> for Assembly {
    type Mode = Modes;

    #[inline(always)]
    fn derivatives(&self, t: f64, y: &[f64; N], mode: &Modes, dy: &mut [f64; N]) {
        self.derivatives_into(t, y, mode, dy)
    }

    fn mode_end_time(&self, modes: &Modes) -> f64 {
        let mut end = f64::INFINITY;
        for (m, mode) in self.meshes.iter().zip(modes.meshes.iter()) {
            if m.phase == MeshPhase::Time && mode.segment.end.is_finite() {
                end = end.min(self.time_of_mesh_position(m, mode.segment.end));
            }
        }
        end
    }

    fn mode_after_end(&self, t: f64, _y: &[f64; N], modes: &Modes) -> Modes {
        let mut next = *modes;
        for (m, mode) in self.meshes.iter().zip(next.meshes_mut()) {
            if m.phase == MeshPhase::Time
                && mode.segment.end.is_finite()
                && self.time_of_mesh_position(m, mode.segment.end) <= t
            {
                mode.segment = m.stiffness.next_segment(&mode.segment);
            }
        }
        next
    }

    #[inline]
    fn guards(&self, t: f64, y: &[f64; N], modes: &Modes, out: &mut [f64; MAX_GUARDS]) -> usize {
        self.write_guards(t, y, modes, out)
    }

    /// δ ∓ b0 is linear in the state; the angle-driven mesh position is affine in t and θ for
    /// a constant reference speed (with a ramp it is quadratic in t, so the bound is not used).
    #[inline(always)]
    fn guards_are_affine(&self, _modes: &Modes) -> bool {
        !self.ramped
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
            Guard::SegmentEnd { mesh } => {
                let m = &self.meshes[mesh];
                let mode = &mut next.meshes_mut()[mesh];
                mode.segment = m.stiffness.next_segment(&mode.segment);
            }
            Guard::SegmentStart { mesh } => {
                let m = &self.meshes[mesh];
                let u = self.mesh_position(m, t, y);
                next.meshes_mut()[mesh].segment = m.stiffness.segment_at(u);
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
