//! The linearised drivetrain (docs/drivetrain.md §3): mass, damping and stiffness matrices
//! about the static state with every mesh in drive-flank contact at its mean stiffness and
//! ρ = 0, and its natural modes (`geardyn modes`).
//!
//! Each element adds its own part: a gear its mass block diag(m, m, I) (or I), a rotor I, a
//! bearing k and c on x and y, a shaft k_t and c_t on (θ_a, θ_b), a mesh k̄·g·gᵀ and c̄·g·gᵀ with
//! g = ∂δ/∂q its deflection gradient, a speed-dependent motor −dT_M/dψ̇ and a load +dT_L/dψ̇ as
//! damping on its body's angle. A constant-speed motor holds its body's angle: that coordinate
//! is removed. The PI integral is left out. A free rigid-body rotation is reported at 0 Hz.

use super::assembly::Assembly;
use super::model::MotorLaw;
use nalgebra::{DMatrix, SymmetricEigen};
use serde::Serialize;

/// The linearised system over the free coordinates.
#[derive(Debug, Clone)]
pub struct LinearSystem {
    /// Mass matrix M.
    pub mass: DMatrix<f64>,
    /// Damping matrix C.
    pub damping: DMatrix<f64>,
    /// Stiffness matrix K.
    pub stiffness: DMatrix<f64>,
    /// State index of each free coordinate (rows of the matrices).
    pub coordinates: Vec<usize>,
    /// Deflection gradient g_k = ∂δ_k/∂q of every mesh, over the free coordinates.
    pub mesh_gradients: Vec<Vec<f64>>,
}

/// One natural mode of the linearised drivetrain.
#[derive(Debug, Clone, Serialize)]
pub struct NaturalMode {
    /// Natural frequency [Hz] (0 for a rigid-body mode).
    pub frequency: f64,
    /// True for a free rigid-body rotation.
    pub rigid_body: bool,
    /// Mass-normalised shape over the free coordinates [m or rad per √kg].
    pub shape: Vec<f64>,
    /// δ of each mesh per unit modal coordinate, gᵀφ [m/√kg].
    pub dte_participation: Vec<f64>,
    /// Share of the mode's strain energy in each mesh spring [-].
    pub mesh_energy_fraction: Vec<f64>,
}

impl Assembly {
    /// ∂δ/∂q of mesh `k` as (state index, coefficient) pairs.
    pub fn mesh_gradient(&self, k: usize) -> Vec<(usize, f64)> {
        let m = &self.meshes[k];
        m.index
            .iter()
            .zip(&m.coef)
            .filter(|(_, c)| **c != 0.0)
            .map(|(i, c)| (*i, *c))
            .collect()
    }

    /// M, C, K over all n_dof coordinates (before any is removed).
    fn full_matrices(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = self.n_dof;
        let mut mass = DMatrix::zeros(n, n);
        let mut damping = DMatrix::zeros(n, n);
        let mut stiffness = DMatrix::zeros(n, n);
        for b in &self.bodies {
            mass[(b.psi, b.psi)] = b.inertia;
            if let Some(l) = b.lateral {
                mass[(l.x, l.x)] = b.mass;
                mass[(l.y, l.y)] = b.mass;
                stiffness[(l.x, l.x)] += l.kx;
                stiffness[(l.y, l.y)] += l.ky;
                damping[(l.x, l.x)] += l.cx;
                damping[(l.y, l.y)] += l.cy;
            }
        }
        for s in &self.shafts {
            for (i, j, sign) in [
                (s.a, s.a, 1.0),
                (s.b, s.b, 1.0),
                (s.a, s.b, -1.0),
                (s.b, s.a, -1.0),
            ] {
                stiffness[(i, j)] += sign * s.stiffness;
                damping[(i, j)] += sign * s.damping;
            }
        }
        for (k, m) in self.meshes.iter().enumerate() {
            let kbar = m.stiffness.mean();
            let cbar = m.law.damping(kbar);
            let g = self.mesh_gradient(k);
            for &(i, gi) in &g {
                for &(j, gj) in &g {
                    stiffness[(i, j)] += kbar * gi * gj;
                    damping[(i, j)] += cbar * gi * gj;
                }
            }
        }
        for m in &self.motors {
            let b = &self.bodies[m.body];
            damping[(b.psi, b.psi)] -= m.law.torque_slope(b.speed);
        }
        for l in &self.loads {
            let b = &self.bodies[l.body];
            damping[(b.psi, b.psi)] += l.law.torque_slope(b.speed);
        }
        (mass, damping, stiffness)
    }

    /// The linearised system, with the angles held by constant-speed motors removed.
    pub fn linearise(&self) -> LinearSystem {
        let (m, c, k) = self.full_matrices();
        let held: Vec<usize> = self
            .motors
            .iter()
            .filter(|mo| matches!(mo.law, MotorLaw::ConstantSpeed { .. }))
            .map(|mo| self.bodies[mo.body].psi)
            .collect();
        let coordinates: Vec<usize> = (0..self.n_dof).filter(|i| !held.contains(i)).collect();
        let pick = |a: &DMatrix<f64>| {
            DMatrix::from_fn(coordinates.len(), coordinates.len(), |r, s| {
                a[(coordinates[r], coordinates[s])]
            })
        };
        let mesh_gradients = (0..self.meshes.len())
            .map(|k| {
                let g = self.mesh_gradient(k);
                coordinates
                    .iter()
                    .map(|&i| g.iter().filter(|(j, _)| *j == i).map(|(_, v)| v).sum())
                    .collect()
            })
            .collect();
        LinearSystem {
            mass: pick(&m),
            damping: pick(&c),
            stiffness: pick(&k),
            coordinates,
            mesh_gradients,
        }
    }

    /// Undamped natural modes `K·φ = ω²·M·φ`, sorted by frequency, solved as the symmetric
    /// standard problem `M^{-1/2}·K·M^{-1/2}` (M is diagonal).
    pub fn natural_modes(&self) -> Vec<NaturalMode> {
        let lin = self.linearise();
        let n = lin.coordinates.len();
        let inv_sqrt = DMatrix::from_diagonal(&lin.mass.diagonal().map(|m| 1.0 / m.sqrt()));
        let a = &inv_sqrt * &lin.stiffness * &inv_sqrt;
        let a = (&a + a.transpose()) * 0.5;
        let eig = SymmetricEigen::new(a);
        let scale = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut modes: Vec<NaturalMode> = (0..n)
            .map(|j| {
                let lambda = eig.eigenvalues[j];
                let rigid = lambda.abs() <= 1e-10 * scale;
                let phi = &inv_sqrt * eig.eigenvectors.column(j);
                let total = (phi.transpose() * &lin.stiffness * &phi)[(0, 0)];
                let participation: Vec<f64> = lin
                    .mesh_gradients
                    .iter()
                    .map(|g| g.iter().zip(phi.iter()).map(|(a, b)| a * b).sum())
                    .collect();
                let fractions = participation
                    .iter()
                    .zip(&self.meshes)
                    .map(|(p, m)| {
                        if total > 0.0 {
                            m.stiffness.mean() * p * p / total
                        } else {
                            0.0
                        }
                    })
                    .collect();
                NaturalMode {
                    frequency: if rigid {
                        0.0
                    } else {
                        lambda.max(0.0).sqrt() / std::f64::consts::TAU
                    },
                    rigid_body: rigid,
                    shape: phi.iter().copied().collect(),
                    dte_participation: participation,
                    mesh_energy_fraction: fractions,
                }
            })
            .collect();
        modes.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
        modes
    }
}
