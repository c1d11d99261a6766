//! Quantities of the assembled drivetrain for outputs and checks (not used by the integrator).

use super::assembly::Assembly;

impl Assembly {
    /// Mesh position u [mesh cycles] of mesh `k` at `t`, state `y` (time- or angle-driven).
    pub fn mesh_position_at(&self, k: usize, t: f64, y: &[f64]) -> f64 {
        self.mesh_position(&self.meshes[k], t, y)
    }
}
