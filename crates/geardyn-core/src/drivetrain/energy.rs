//! Total mechanical energy of the drivetrain, for conservation and balance checks.

use super::assembly::{Assembly, Modes};

impl Assembly {
    /// Kinetic energy (mass-centre translation plus rotation about it at the total speed ψ̇),
    /// bearing, shaft and mesh springs (mesh at the stiffness of its mode) and gravity of the
    /// mass centres [J]. Conserved when the drivetrain is undamped, unloaded, its motors give no
    /// torque and its stiffness is constant.
    pub fn total_energy(&self, t: f64, y: &[f64], modes: &Modes) -> f64 {
        assert!(y.len() >= self.n_states, "state of the wrong length");
        let mut energy = 0.0;
        for b in &self.bodies {
            let psid = self.reference_speed(b, t) + y[b.vpsi];
            let phi = self.reference_angle(b, t) + y[b.psi] + b.beta;
            let (sp, cp) = phi.sin_cos();
            let s = b.sense as f64;
            // Mass centre G = O + u + ρ(cos φ, s·sin φ).
            let (mut vx, mut vy, mut gy) =
                (-b.rho * psid * sp, s * b.rho * psid * cp, s * b.rho * sp);
            if let Some(l) = b.lateral {
                vx += y[l.vx];
                vy += y[l.vy];
                gy += y[l.y];
                energy += 0.5 * (l.kx * y[l.x] * y[l.x] + l.ky * y[l.y] * y[l.y]);
            }
            energy += 0.5 * b.mass * (vx * vx + vy * vy) + 0.5 * b.inertia * psid * psid;
            energy += b.weight * gy;
        }
        for s in &self.shafts {
            let twist = y[s.a] - y[s.b];
            energy += 0.5 * s.stiffness * twist * twist;
        }
        // Planet bearings and supports; in a turning frame the centrifugal potential of the
        // Jacobi integral, −½·m·Ω²·|r|² − f·r (f the planets' constant centripetal force).
        let pos = &y[..self.n_dof];
        for c in &self.couplings {
            let d = c.deflection(pos, c.offset);
            energy += 0.5 * c.stiffness * d * d;
        }
        for f in &self.frames {
            let (x, yy) = (pos[f.x], pos[f.x + 1]);
            energy -= 0.5 * f.mass * f.omega * f.omega * (x * x + yy * yy)
                + f.force.0 * x
                + f.force.1 * yy;
        }
        for (m, mode) in self.meshes.iter().zip(modes.meshes()) {
            if m.pairs.is_some() {
                energy += self.pair_energy(m, mode, t, y);
                continue;
            }
            let k = m
                .stiffness
                .stiffness_in(self.mesh_position(m, t, y), &mode.segment);
            let law = crate::mesh::MeshForceLaw {
                backlash: self.clearance(m, t)[0],
                ..m.law
            };
            energy += law.elastic_energy(self.deflection_at(m, t, y), k);
        }
        energy
    }
}
