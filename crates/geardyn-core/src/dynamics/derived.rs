//! Quantities derived from a pair's parameters (printed by `geardyn check`, stored in
//! `summary.json`).

use super::pair::GearPair;
use crate::drivetrain::Assembly;
use serde::Serialize;
use std::f64::consts::TAU;

/// Derived quantities of a pair, SI units.
#[derive(Debug, Clone, Serialize)]
pub struct DerivedQuantities {
    /// Pitch radii (pinion, gear) [m].
    pub pitch_radius: [f64; 2],
    /// Base radii (pinion, gear) [m].
    pub base_radius: [f64; 2],
    /// Tip radii (pinion, gear) [m].
    pub tip_radius: [f64; 2],
    /// Centre distance (operating) [m].
    pub centre_distance: f64,
    /// Angle of the line of action, the operating pressure angle α′ [deg].
    pub line_of_action_angle_deg: f64,
    /// Base pitch [m].
    pub base_pitch: f64,
    /// Contact ratio from the involute geometry [-].
    pub involute_contact_ratio: f64,
    /// Contact ratio used [-].
    pub contact_ratio: f64,
    /// Gear ratio z2/z1 [-].
    pub gear_ratio: f64,
    /// Mean mesh stiffness k̄ [N/m].
    pub mean_mesh_stiffness: f64,
    /// Equivalent torsional mass m_e [kg].
    pub equivalent_mass: f64,
    /// Mesh damping at k̄ [N·s/m].
    pub mean_mesh_damping: f64,
    /// Input and output speeds [rpm].
    pub speed_rpm: [f64; 2],
    /// Mesh frequency [Hz].
    pub mesh_frequency: f64,
    /// Mesh period [s].
    pub mesh_period: f64,
    /// Rotation periods of pinion and gear [s].
    pub rotation_period: [f64; 2],
    /// Rotation frequencies of pinion and gear [Hz].
    pub rotation_frequency: [f64; 2],
    /// Static mesh force T1/R1 [N].
    pub static_mesh_force: f64,
    /// Static mesh deflection (T1/R1)/k̄ [m].
    pub static_deflection: f64,
    /// Torque balance T2 − T1·R2/R1 [N·m] (zero unless the output torque is overridden).
    pub torque_imbalance: f64,
    /// Natural frequencies of the elastic modes, linearised in contact at k̄ [Hz].
    pub natural_frequencies: Vec<f64>,
}

impl DerivedQuantities {
    /// Computes them.
    pub fn of(pair: &GearPair) -> Self {
        let g = &pair.geometry;
        let k = pair.stiffness.mean();
        let w1 = pair.input_speed;
        let w2 = pair.output_speed();
        Self {
            pitch_radius: [g.pinion.pitch, g.gear.pitch],
            base_radius: [g.pinion.base, g.gear.base],
            tip_radius: [g.pinion.tip, g.gear.tip],
            centre_distance: g.centre_distance,
            line_of_action_angle_deg: pair.line_of_action_angle().to_degrees(),
            base_pitch: g.base_pitch,
            involute_contact_ratio: g.involute_contact_ratio,
            contact_ratio: g.contact_ratio,
            gear_ratio: g.ratio(),
            mean_mesh_stiffness: k,
            equivalent_mass: pair.mesh.equivalent_mass,
            mean_mesh_damping: pair.mesh.damping(k),
            speed_rpm: [w1 * 60.0 / TAU, w2 * 60.0 / TAU],
            mesh_frequency: pair.mesh_frequency(),
            mesh_period: pair.mesh_period(),
            rotation_period: [TAU / w1, TAU / w2],
            rotation_frequency: [w1 / TAU, w2 / TAU],
            static_mesh_force: pair.static_mesh_force(),
            static_deflection: if k > 0.0 {
                pair.static_mesh_force() / k
            } else {
                f64::INFINITY
            },
            torque_imbalance: pair.output_torque
                - pair.input_torque * pair.gear.base_radius / pair.pinion.base_radius,
            natural_frequencies: Assembly::of_pair(pair)
                .natural_modes()
                .iter()
                .filter(|m| !m.rigid_body)
                .map(|m| m.frequency)
                .collect(),
        }
    }
}

impl std::fmt::Display for DerivedQuantities {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mm = |v: f64| v * 1e3;
        writeln!(
            f,
            "pitch radius      {:10.4} / {:.4} mm (pinion / gear)",
            mm(self.pitch_radius[0]),
            mm(self.pitch_radius[1])
        )?;
        writeln!(
            f,
            "base radius       {:10.4} / {:.4} mm",
            mm(self.base_radius[0]),
            mm(self.base_radius[1])
        )?;
        writeln!(
            f,
            "tip radius        {:10.4} / {:.4} mm",
            mm(self.tip_radius[0]),
            mm(self.tip_radius[1])
        )?;
        writeln!(f, "centre distance   {:10.4} mm", mm(self.centre_distance))?;
        writeln!(
            f,
            "line of action    {:10.4}° (operating pressure angle)",
            self.line_of_action_angle_deg
        )?;
        writeln!(f, "base pitch        {:10.4} mm", mm(self.base_pitch))?;
        writeln!(
            f,
            "contact ratio     {:10.5} (involute {:.5})",
            self.contact_ratio, self.involute_contact_ratio
        )?;
        writeln!(f, "gear ratio        {:10.5}", self.gear_ratio)?;
        writeln!(
            f,
            "mean stiffness    {:10.5e} N/m",
            self.mean_mesh_stiffness
        )?;
        writeln!(f, "equivalent mass   {:10.5e} kg", self.equivalent_mass)?;
        writeln!(
            f,
            "mesh damping      {:10.5} N·s/m at mean stiffness",
            self.mean_mesh_damping
        )?;
        writeln!(
            f,
            "speed             {:10.3} / {:.3} rpm",
            self.speed_rpm[0], self.speed_rpm[1]
        )?;
        writeln!(
            f,
            "mesh frequency    {:10.3} Hz (period {:.6e} s)",
            self.mesh_frequency, self.mesh_period
        )?;
        writeln!(
            f,
            "rotation period   {:10.6} / {:.6} s ({:.4} / {:.4} Hz)",
            self.rotation_period[0],
            self.rotation_period[1],
            self.rotation_frequency[0],
            self.rotation_frequency[1]
        )?;
        writeln!(
            f,
            "static mesh force {:10.3} N, deflection {:.4e} m",
            self.static_mesh_force, self.static_deflection
        )?;
        if self.torque_imbalance.abs() > 1e-12 {
            writeln!(f, "torque imbalance  {:10.4e} N·m (output torque ≠ T1·R2/R1: the rotation accelerates)", self.torque_imbalance)?;
        }
        let nf: Vec<String> = self
            .natural_frequencies
            .iter()
            .map(|v| format!("{v:.2}"))
            .collect();
        write!(
            f,
            "natural freqs     {} Hz (in contact at mean stiffness)",
            nf.join(", ")
        )
    }
}
