//! Involute geometry of a standard external spur-gear pair.
//!
//! Everything here follows from the number of teeth, the module, the pressure angle and the
//! addendum coefficient of a pair cut without profile shift and mounted at the standard centre
//! distance (docs/model.md §4):
//!
//! * pitch radius `r = m·z/2`, base radius `r_b = r·cos α`, tip radius `r_a = r + h_a·m`;
//! * centre distance `a = r1 + r2`, base pitch `p_b = π·m·cos α`;
//! * contact ratio `ε = [√(r_a1² − r_b1²) + √(r_a2² − r_b2²) − a·sin α] / p_b`.

use thiserror::Error;

/// A geometric inconsistency of the pair; the message names the case-file key to change.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GeometryError {
    /// The tip circle lies inside (or on) the base circle: no involute flank exists.
    #[error("[{gear}] the tip circle (radius {tip_radius:.6e} m) does not clear the base circle (radius {base_radius:.6e} m); raise geometry.addendum_coefficient or lower geometry.pressure_angle_deg")]
    TipInsideBase {
        /// `pinion` or `gear`.
        gear: &'static str,
        /// Tip radius r_a [m].
        tip_radius: f64,
        /// Base radius r_b [m].
        base_radius: f64,
    },
    /// The contact ratio is below one: the pair loses contact between two tooth pairs.
    #[error("geometry.contact_ratio = {0:.6} is below 1: the mesh would lose contact between tooth pairs; allowed: 1 < contact_ratio < 2 (the rectangular-wave model assumes one or two pairs in contact)")]
    ContactRatioBelowOne(f64),
}

/// Radii of one gear [m].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GearRadii {
    /// Number of teeth z.
    pub teeth: u32,
    /// Pitch (reference) radius r = m·z/2 [m].
    pub pitch: f64,
    /// Base radius r_b = r·cos α [m].
    pub base: f64,
    /// Tip (addendum) radius r_a = r + h_a·m [m].
    pub tip: f64,
}

impl GearRadii {
    fn new(teeth: u32, module: f64, pressure_angle: f64, addendum_coefficient: f64) -> Self {
        let pitch = 0.5 * module * teeth as f64;
        Self {
            teeth,
            pitch,
            base: pitch * pressure_angle.cos(),
            tip: pitch + addendum_coefficient * module,
        }
    }

    /// Length of the path of approach or recess this gear's tip cuts off the line of action,
    /// `√(r_a² − r_b²)` [m].
    fn tip_tangent_length(&self) -> f64 {
        (self.tip * self.tip - self.base * self.base).sqrt()
    }
}

/// Geometry of a standard spur pair (no profile shift, standard centre distance).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PairGeometry {
    /// Module m [m].
    pub module: f64,
    /// Pressure angle α of the basic rack [rad].
    pub pressure_angle: f64,
    /// Operating pressure angle α′ [rad]: the angle of the line of action. Equal to α for this
    /// standard pair; a profile-shifted pair (energy stiffness model) sets it with
    /// [`PairGeometry::with_operating_mesh`].
    pub operating_pressure_angle: f64,
    /// Addendum coefficient h_a [-].
    pub addendum_coefficient: f64,
    /// Pinion (driving gear) radii.
    pub pinion: GearRadii,
    /// Gear (driven gear) radii.
    pub gear: GearRadii,
    /// Centre distance a = r1 + r2 [m].
    pub centre_distance: f64,
    /// Base pitch p_b = π·m·cos α [m].
    pub base_pitch: f64,
    /// Contact ratio ε from the involute geometry [-].
    pub involute_contact_ratio: f64,
    /// Contact ratio used by the model [-]: the involute one unless the case overrides it.
    pub contact_ratio: f64,
}

impl PairGeometry {
    /// Builds the pair and checks it.
    ///
    /// `module` [m], `pressure_angle` [rad], `addendum_coefficient` [-]; `contact_ratio_override`
    /// replaces the involute contact ratio when given.
    pub fn new(
        pinion_teeth: u32,
        gear_teeth: u32,
        module: f64,
        pressure_angle: f64,
        addendum_coefficient: f64,
        contact_ratio_override: Option<f64>,
    ) -> Result<Self, GeometryError> {
        let pinion = GearRadii::new(pinion_teeth, module, pressure_angle, addendum_coefficient);
        let gear = GearRadii::new(gear_teeth, module, pressure_angle, addendum_coefficient);
        for (name, r) in [("pinion", &pinion), ("gear", &gear)] {
            if r.tip <= r.base {
                return Err(GeometryError::TipInsideBase {
                    gear: name,
                    tip_radius: r.tip,
                    base_radius: r.base,
                });
            }
        }
        let centre_distance = pinion.pitch + gear.pitch;
        let base_pitch = std::f64::consts::PI * module * pressure_angle.cos();
        let path_of_contact = pinion.tip_tangent_length() + gear.tip_tangent_length()
            - centre_distance * pressure_angle.sin();
        let involute_contact_ratio = path_of_contact / base_pitch;
        let contact_ratio = contact_ratio_override.unwrap_or(involute_contact_ratio);
        if !(contact_ratio >= 1.0) {
            return Err(GeometryError::ContactRatioBelowOne(contact_ratio));
        }
        Ok(Self {
            module,
            pressure_angle,
            operating_pressure_angle: pressure_angle,
            addendum_coefficient,
            pinion,
            gear,
            centre_distance,
            base_pitch,
            involute_contact_ratio,
            contact_ratio,
        })
    }

    /// The same pair meshing at operating pressure angle `angle` [rad] and centre distance
    /// `centre_distance` [m] (profile-shifted gears: inv α′ = inv α + 2 tan α (x1 + x2)/(z1 + z2)).
    /// The base radii do not change; the line of action turns to α′.
    pub fn with_operating_mesh(mut self, angle: f64, centre_distance: f64) -> Self {
        self.operating_pressure_angle = angle;
        self.centre_distance = centre_distance;
        self
    }

    /// Gear ratio z2/z1 [-].
    pub fn ratio(&self) -> f64 {
        self.gear.teeth as f64 / self.pinion.teeth as f64
    }
}

/// inv α_w = tan α_w − α_w of the operating pressure angle at centre distance `a` of two gears
/// whose base radii sum to `base_sum` (cos α_w = base_sum/a; tan α_w = √(a² − base_sum²)/base_sum).
/// The backlash half-clearance moves with it: b(a) = b0 + base_sum·(inv α_w(a) − inv α_w(a0))
/// (docs/model.md §3a).
pub fn operating_involute(base_sum: f64, a: f64) -> f64 {
    (a * a - base_sum * base_sum).sqrt() / base_sum - (base_sum / a).acos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    /// The paper's pair, computed by hand:
    /// r1 = 28.75 mm, r2 = 58.75 mm, rb = r·cos 20°, ra = r + 2.5 mm, a = 87.5 mm,
    /// ε = (√(31.25² − 27.01616²) + √(61.25² − 55.20694²) − 87.5·sin 20°)/(π·2.5·cos 20°)
    ///   = (15.70636 + 26.52841 − 29.92676)/7.38033 = 1.66768.
    #[test]
    fn paper_pair_radii_and_contact_ratio_match_hand_calculation() {
        let g = PairGeometry::new(23, 47, 2.5e-3, deg(20.0), 1.0, None).unwrap();
        assert!((g.pinion.pitch - 28.75e-3).abs() < 1e-15);
        assert!((g.gear.pitch - 58.75e-3).abs() < 1e-15);
        assert!((g.pinion.base - 27.016_16e-3).abs() < 1e-8);
        assert!((g.gear.base - 55.206_94e-3).abs() < 1e-8);
        assert!((g.pinion.tip - 31.25e-3).abs() < 1e-15);
        assert!((g.centre_distance - 87.5e-3).abs() < 1e-15);
        assert!((g.base_pitch - 7.380_33e-3).abs() < 1e-8);
        assert!(
            (g.contact_ratio - 1.667_68).abs() < 1e-5,
            "{}",
            g.contact_ratio
        );
    }

    /// A 20/20 pair, m = 1 mm, α = 20°: r = 10, rb = 9.396926, ra = 11,
    /// √(121 − 88.30222) = 5.718197, ε = (2·5.718197 − 20·0.3420201)/(π·0.9396926) = 1.556838.
    #[test]
    fn equal_pair_contact_ratio_matches_hand_calculation() {
        let g = PairGeometry::new(20, 20, 1e-3, deg(20.0), 1.0, None).unwrap();
        assert!((g.pinion.base - 9.396_926e-3).abs() < 1e-9);
        assert!(
            (g.contact_ratio - 1.556_838).abs() < 2e-6,
            "{}",
            g.contact_ratio
        );
    }

    #[test]
    fn override_replaces_contact_ratio_and_low_ratio_is_rejected() {
        let g = PairGeometry::new(23, 47, 2.5e-3, deg(20.0), 1.0, Some(1.5)).unwrap();
        assert_eq!(g.contact_ratio, 1.5);
        assert!(matches!(
            PairGeometry::new(23, 47, 2.5e-3, deg(20.0), 1.0, Some(0.9)),
            Err(GeometryError::ContactRatioBelowOne(_))
        ));
        // A tiny addendum gives a contact ratio below one.
        assert!(PairGeometry::new(23, 47, 2.5e-3, deg(20.0), 0.3, None).is_err());
    }

    #[test]
    fn tip_inside_base_circle_is_rejected() {
        // With α = 60°, rb = r/2 and a zero addendum the tip circle equals the pitch circle,
        // which clears rb; a negative addendum of −0.6 m at z = 2 does not.
        let err = PairGeometry::new(2, 47, 1e-3, deg(60.0), -0.6, None).unwrap_err();
        assert!(matches!(
            err,
            GeometryError::TipInsideBase { gear: "pinion", .. }
        ));
    }
}
