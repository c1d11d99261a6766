//! Time-varying mesh stiffness (TVMS) of a spur pair from its tooth geometry: the analytical
//! potential-energy method.
//!
//! # Model
//!
//! One tooth pair in contact is a series of springs (Yang & Lin 1987; Tian 2004):
//!
//! ```text
//! 1/k_pair = 1/k_h + Σ_{pinion, gear} (1/k_b + 1/k_s + 1/k_a + 1/k_f)
//! ```
//!
//! with the Hertzian contact stiffness k_h, and per tooth the bending k_b, shear k_s and axial
//! compressive k_a stiffness of the tooth as a cantilever of variable section, and the
//! fillet-foundation stiffness k_f of the gear body (Sainsot, Velex & Duverger 2004). Tooth pairs
//! in contact act in parallel: with two pairs in contact k = k_pair,1 + k_pair,2.
//!
//! # Tooth profile
//!
//! The tooth is the one a rack cutter generates ([`super::root`]): the involute of the base circle
//! down to the form radius r_F, then the trochoid fillet traced by the cutter's tip radius down to
//! the root circle, with undercut where the fillet cuts into the involute. The cantilever runs
//! from the fillet's foot on the root circle (half-thickness r_f·sin θ_f) up the fillet and the
//! involute to the load point: the fillet part of the bending, shear and axial energies is
//! integrated over the generated fillet, as Ma, Song, Pang & Wen (2014) do with the transition
//! curve, instead of the straight-sided section (half-thickness r_b·sin α2 from the base circle
//! down) used before. Contact is only possible on the usable involute: the path of contact starts
//! no lower than r_F on either gear, so an undercut that removes involute the mating tip would
//! have used shortens the path (and the contact ratio); a mating tip below r_F of a tooth
//! without undercut would dig into the fillet (interference, an error).
//!
//! Tips are not shortened for profile-shifted pairs (r_a = r + (h_a + x)·m), and there is no tip
//! relief. The material is in plane stress (E, not E/(1 − ν²), in k_b, k_a, k_f).
//!
//! # Units
//!
//! SI throughout: lengths [m], moduli [Pa], stiffnesses [N/m], angles [rad].
//!
//! # References
//!
//! * D.C.H. Yang, J.Y. Lin (1987), Hertzian damping, tooth friction and bending elasticity in gear
//!   impact dynamics, J. Mech. Trans. Autom. Des. 109, 189–196.
//! * X. Tian (2004), Dynamic simulation for system response of gearbox including localized gear
//!   faults, M.Sc. thesis, University of Alberta.
//! * S. Wu, M.J. Zuo, A. Parey (2008), Simulation of spur gear dynamics and estimation of fault
//!   growth, J. Sound Vib. 317, 608–624 (Tian's integrals in the notation used here).
//! * P. Sainsot, P. Velex, O. Duverger (2004), Contribution of gear body to tooth deflections —
//!   a new bidimensional analytical formula, J. Mech. Des. 126, 748–752.
//! * X. Liang, M.J. Zuo, M. Pandey (2014), Analytical evaluation of time-varying mesh stiffness
//!   for planetary gear sets, Mech. Mach. Theory 76, 20–38; H. Ma, R. Song, X. Pang, B. Wen
//!   (2014), Time-varying mesh stiffness calculation of cracked spur gears, Eng. Fail. Anal. 44,
//!   179–194 (root circle below the base circle).
//! * ISO 21771 / any gear text for the involute relations (operating pressure angle, contact
//!   ratio, tooth thickness, undercut limit).

use super::quadrature::GaussLegendre;
use super::root::{inv, Generation, ProfileError, ToothProfile};
use super::stiffness::{StiffnessModel, StiffnessModelError};
use serde::Serialize;
use thiserror::Error;

/// Smallest tip tooth thickness allowed, as a multiple of the module: s_a ≥ 0.2·m.
///
/// A pointed tooth has s_a ≤ 0; in practice 0.2·m (through-hardened) to 0.4·m (case-hardened) is
/// the lower limit used in design (e.g. Niemann–Winter). 0.2·m is the lenient end: it rejects
/// pointed and nearly pointed teeth, not merely unusual designs.
pub const MIN_TIP_THICKNESS_PER_MODULE: f64 = 0.2;

/// Shear correction factor 1.2 of a rectangular section (Tian 2004).
const SHEAR_FACTOR: f64 = 1.2;

/// One gear blank: what the case file gives per gear (`[pinion]`, `[gear]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GearBlank {
    /// Number of teeth z [-].
    pub teeth: u32,
    /// Profile shift coefficient x [-] (`profile_shift`).
    pub profile_shift: f64,
    /// Face width L [m] (`face_width`).
    pub face_width: f64,
    /// Young's modulus E [Pa] (`youngs_modulus`).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν [-] (`poissons_ratio`).
    pub poissons_ratio: f64,
    /// Bore (or rim inner) diameter [m] (`bore_diameter`): the inner radius r_int of the
    /// fillet-foundation formula is half of it.
    pub bore_diameter: f64,
    /// Tip radius of the rack cutter that generates the tooth, ρ_fP/m [-]
    /// (`cutter_tip_radius_coefficient`, default 0.38 of ISO 53:1998 profiles A and B).
    pub cutter_tip_radius_coefficient: f64,
}

/// Input of the potential-energy model, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyInput {
    /// Driving gear (index 1).
    pub pinion: GearBlank,
    /// Driven gear (index 2).
    pub gear: GearBlank,
    /// Module m [m].
    pub module: f64,
    /// Pressure angle of the basic rack α [rad].
    pub pressure_angle: f64,
    /// Addendum coefficient h_a [-] (default 1).
    pub addendum_coefficient: f64,
    /// Dedendum coefficient h_f [-] (default 1.25).
    pub dedendum_coefficient: f64,
}

impl EnergyInput {
    /// The blank of the pinion (0) or the gear (1).
    pub fn blank(&self, i: usize) -> &GearBlank {
        [&self.pinion, &self.gear][i]
    }

    /// A pair with the default addendum (1) and dedendum (1.25) coefficients.
    pub fn new(pinion: GearBlank, gear: GearBlank, module: f64, pressure_angle: f64) -> Self {
        Self {
            pinion,
            gear,
            module,
            pressure_angle,
            addendum_coefficient: 1.0,
            dedendum_coefficient: 1.25,
        }
    }
}

/// Why a gear pair cannot be modelled; names the case-file key, the value and what is allowed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EnergyError {
    /// A value that is not finite or outside its physical range.
    #[error("{key} = {value} is not allowed; allowed: {allowed}")]
    OutOfRange {
        /// Case-file key, e.g. `pinion.face_width`.
        key: String,
        /// Value given (SI units; angles in rad).
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The cutter's two tip fillets overlap: its tip radius does not fit on its tooth.
    #[error("{gear}.cutter_tip_radius_coefficient = {value} does not fit the cutter's tip: its two tip fillets would overlap; allowed: 0 ≤ value ≤ (π/4 − h_f·tan α)·cos α/(1 − sin α) = {maximum:.4} (with geometry.dedendum_coefficient and geometry.pressure_angle_deg of this pair)")]
    CutterTipRadius {
        /// `pinion` or `gear`.
        gear: &'static str,
        /// ρ* given.
        value: f64,
        /// The largest ρ* that fits.
        maximum: f64,
    },
    /// The undercut cuts the root section through.
    #[error("{gear}.profile_shift = {profile_shift} leaves the {teeth}-tooth {gear} no root: the cutter's fillet reaches the tooth's centre line (half-thickness {half_thickness:.3e} m ≤ 0); raise {gear}.profile_shift (x ≥ {minimum:.4} avoids undercut altogether)")]
    TooThin {
        /// `pinion` or `gear`.
        gear: &'static str,
        /// Number of teeth.
        teeth: u32,
        /// Profile shift given.
        profile_shift: f64,
        /// Smallest half-thickness of the fillet [m].
        half_thickness: f64,
        /// x_min of no undercut [-].
        minimum: f64,
    },
    /// The tooth tip is pointed or nearly so.
    #[error("{gear}.profile_shift = {profile_shift} makes the {gear}'s tooth (nearly) pointed: tip thickness s_a = {tip_thickness:.4e} m < {MIN_TIP_THICKNESS_PER_MODULE}·m = {minimum:.4e} m; lower {gear}.profile_shift or geometry.addendum_coefficient")]
    PointedTooth {
        /// `pinion` or `gear`.
        gear: &'static str,
        /// Profile shift given.
        profile_shift: f64,
        /// s_a [m].
        tip_thickness: f64,
        /// 0.2·m [m].
        minimum: f64,
    },
    /// The bore reaches the root circle.
    #[error("{gear}.bore_diameter = {bore_diameter} m is not below the root diameter {root_diameter:.6e} m; allowed: 0 < bore_diameter < root diameter")]
    BoreTooLarge {
        /// `pinion` or `gear`.
        gear: &'static str,
        /// Bore diameter given [m].
        bore_diameter: f64,
        /// Root diameter d_f = 2·r_f [m].
        root_diameter: f64,
    },
    /// The contact ratio is outside (1, 2): the model handles one or two pairs in contact.
    #[error("the contact ratio from the geometry is ε = {0:.5}; allowed: 1 < ε < 2 (one or two tooth pairs in contact); change geometry.addendum_coefficient, the profile shifts or the tooth numbers")]
    ContactRatio(f64),
    /// The path of contact reaches below the start of the usable involute (the form circle) of a
    /// tooth without undercut: the mating tip would dig into its fillet.
    #[error("the mating tip reaches the {gear}'s flank at radius {contact_radius:.6e} m, below the start of its usable involute (form radius {involute_start:.6e} m, where the cutter's fillet begins): interference; raise {gear}.profile_shift, lower geometry.addendum_coefficient or lower {gear}.cutter_tip_radius_coefficient")]
    Interference {
        /// `pinion` or `gear` (the gear whose flank is interfered with).
        gear: &'static str,
        /// Lowest contact radius on that gear [m].
        contact_radius: f64,
        /// Form radius r_F [m].
        involute_start: f64,
    },
}

/// Angle of the fillet's tangent to the tooth's centre line at the root's critical section [deg]:
/// 30° for external gears (ISO 6336-3).
pub const CRITICAL_TANGENT_DEG: f64 = 30.0;

/// Resolved geometry of one gear's tooth [m, rad].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ToothGeometry {
    /// Number of teeth z.
    pub teeth: u32,
    /// Reference (pitch) radius r = m·z/2 [m].
    pub pitch_radius: f64,
    /// Base radius r_b = r·cos α [m].
    pub base_radius: f64,
    /// Tip radius r_a = r + (h_a + x)·m [m].
    pub tip_radius: f64,
    /// Root radius r_f = r − (h_f − x)·m [m].
    pub root_radius: f64,
    /// Inner (bore) radius r_int [m].
    pub bore_radius: f64,
    /// Half tooth angle on the base circle α2 = π/(2z) + inv α + 2x·tan α/z [rad] (Tian 2004
    /// with the profile-shifted tooth thickness s = m(π/2 + 2x·tan α)).
    pub base_half_angle: f64,
    /// Tip tooth thickness s_a = 2r_a[(π/2 + 2x·tan α)/z + inv α − inv α_a] [m].
    pub tip_thickness: f64,
    /// Half-thickness of the cantilever where it leaves the root circle, r_f·sin θ_f [m].
    pub root_half_thickness: f64,
    /// Half-thickness s_Fn/2 of the root's critical section, where the fillet's tangent is at 30°
    /// to the centre line (ISO 6336-3): where a root crack starts ([`super::fault`]) [m].
    pub critical_half_thickness: f64,
    /// The fillet parameter γ of the critical section ([`ToothProfile::critical_section`]) [rad].
    pub critical_parameter: f64,
    /// The generated profile: involute, fillet, form radius, undercut.
    pub profile: ToothProfile,
    /// Face width L [m].
    pub face_width: f64,
    /// Young's modulus E [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio ν [-].
    pub poissons_ratio: f64,
}

/// Operating geometry of the pair [m, rad].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeshGeometry {
    /// Operating pressure angle α', inv α' = inv α + 2·tan α·(x1 + x2)/(z1 + z2) [rad].
    pub operating_pressure_angle: f64,
    /// Operating centre distance a' = (r1 + r2)·cos α / cos α' [m].
    pub operating_centre_distance: f64,
    /// Base pitch p_b = π·m·cos α [m].
    pub base_pitch: f64,
    /// Length N1N2 = a'·sin α' of the line of action between the base-circle tangent points [m].
    pub line_of_action: f64,
    /// Start of contact A, as the pinion's roll length: the gear's tip, N1N2 − √(r_a2² − r_b2²), or
    /// the pinion's form point if the undercut removed the involute below it [m].
    pub start_of_contact: f64,
    /// End of contact E: the pinion's tip, N1E = √(r_a1² − r_b1²), or the gear's form point [m].
    pub end_of_contact: f64,
    /// Contact ratio ε = (N1E − N1A)/p_b [-], with N1A and N1E limited to the usable involute of
    /// both gears.
    pub contact_ratio: f64,
    /// Contact ratio from the tip circles alone, as if both involutes reached the base circles
    /// [-]; larger than `contact_ratio` when an undercut removes involute the path would use.
    pub tip_contact_ratio: f64,
}

/// Stiffness components of one tooth [N/m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ToothStiffness {
    /// Bending stiffness k_b [N/m].
    pub bending: f64,
    /// Shear stiffness k_s [N/m].
    pub shear: f64,
    /// Axial compressive stiffness k_a [N/m].
    pub axial: f64,
    /// Fillet-foundation stiffness k_f [N/m].
    pub fillet: f64,
}

impl ToothStiffness {
    /// Compliance 1/k_b + 1/k_s + 1/k_a + 1/k_f [m/N].
    pub fn compliance(&self) -> f64 {
        1.0 / self.bending + 1.0 / self.shear + 1.0 / self.axial + 1.0 / self.fillet
    }
}

/// Stiffness of one tooth pair in contact [N/m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairStiffness {
    /// Hertzian contact stiffness k_h [N/m].
    pub hertz: f64,
    /// The pinion tooth.
    pub pinion: ToothStiffness,
    /// The gear tooth.
    pub gear: ToothStiffness,
    /// 1/(1/k_h + Σ tooth compliances) [N/m].
    pub total: f64,
}

/// One tooth pair's stiffness over the mesh cycle; zero where the pair is out of contact.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct PairSeries {
    /// Whether the pair is in contact at each sample.
    pub in_contact: Vec<bool>,
    /// Pair stiffness [N/m].
    pub k: Vec<f64>,
    /// Hertzian stiffness [N/m].
    pub hertz: Vec<f64>,
    /// Bending stiffness of [pinion, gear] tooth [N/m].
    pub bending: [Vec<f64>; 2],
    /// Shear stiffness of [pinion, gear] tooth [N/m].
    pub shear: [Vec<f64>; 2],
    /// Axial compressive stiffness of [pinion, gear] tooth [N/m].
    pub axial: [Vec<f64>; 2],
    /// Fillet-foundation stiffness of [pinion, gear] [N/m].
    pub fillet: [Vec<f64>; 2],
}

impl PairSeries {
    fn push(&mut self, p: Option<PairStiffness>) {
        let zero = ToothStiffness {
            bending: 0.0,
            shear: 0.0,
            axial: 0.0,
            fillet: 0.0,
        };
        let (c, hertz, total, t) = match p {
            Some(p) => (true, p.hertz, p.total, [p.pinion, p.gear]),
            None => (false, 0.0, 0.0, [zero, zero]),
        };
        self.in_contact.push(c);
        self.k.push(total);
        self.hertz.push(hertz);
        for g in 0..2 {
            self.bending[g].push(t[g].bending);
            self.shear[g].push(t[g].shear);
            self.axial[g].push(t[g].axial);
            self.fillet[g].push(t[g].fillet);
        }
    }
}

/// The TVMS over one mesh cycle.
///
/// Mesh fraction u ∈ [0, 1): u = 0 is the start of a double-tooth zone (a new pair enters at the
/// gear's tip), double contact lasts for u < ε − 1, single contact for the rest — the phase of
/// docs/model.md §4's rectangular wave.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyTvms {
    /// Mesh fraction u_i = i/N [-].
    pub mesh_fraction: Vec<f64>,
    /// Total mesh stiffness k(u_i) [N/m].
    pub k_total: Vec<f64>,
    /// `pairs[0]`: the pair that enters at u = 0 (in contact all cycle); `pairs[1]`: the
    /// preceding pair, one base pitch further along the path (in contact for u < ε − 1).
    pub pairs: [PairSeries; 2],
    /// Contact ratio ε [-].
    pub contact_ratio: f64,
    /// Mesh fractions where the stiffness switches: [ε − 1 (a pair leaves), 1 (a pair enters)].
    pub switch_fractions: [f64; 2],
    /// Mean stiffness over the cycle k̄ [N/m] (by quadrature of the continuous curve).
    pub mean: f64,
    /// Mean over the double-tooth zone [0, ε − 1) [N/m].
    pub double_tooth_mean: f64,
    /// Mean over the single-tooth zone [ε − 1, 1) [N/m].
    pub single_tooth_mean: f64,
}

/// The potential-energy model of a validated pair.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyModel {
    /// The input it was built from.
    pub input: EnergyInput,
    /// Pinion tooth.
    pub pinion: ToothGeometry,
    /// Gear tooth.
    pub gear: ToothGeometry,
    /// Operating geometry.
    pub mesh: MeshGeometry,
    /// Hertzian contact stiffness k_h [N/m] (independent of the contact position).
    pub hertz: f64,
    pub(crate) gl: GaussLegendre,
    /// The healthy beam tables of the pinion and gear teeth ([`ToothGeometry::beam_tables`]).
    pub(crate) tables: [BeamTables; 2],
}

/// Solves inv φ = target for φ ∈ (0, π/2) by Newton's method (d inv/dφ = tan² φ).
fn inv_inverse(target: f64, guess: f64) -> f64 {
    let mut phi = guess;
    for _ in 0..100 {
        let t = phi.tan();
        let step = (t - phi - target) / (t * t);
        phi -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    phi
}

fn check(key: String, value: f64, ok: bool, allowed: &'static str) -> Result<(), EnergyError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(EnergyError::OutOfRange {
            key,
            value,
            allowed,
        })
    }
}

impl ToothGeometry {
    pub(crate) fn new(
        name: &'static str,
        b: &GearBlank,
        inp: &EnergyInput,
    ) -> Result<Self, EnergyError> {
        let key = |k: &str| format!("{name}.{k}");
        check(key("teeth"), b.teeth as f64, b.teeth >= 3, "an integer ≥ 3")?;
        check(
            key("profile_shift"),
            b.profile_shift,
            true,
            "a finite coefficient",
        )?;
        check(key("face_width"), b.face_width, b.face_width > 0.0, "> 0 m")?;
        check(
            key("youngs_modulus"),
            b.youngs_modulus,
            b.youngs_modulus > 0.0,
            "> 0 Pa",
        )?;
        let nu = b.poissons_ratio;
        check(
            key("poissons_ratio"),
            nu,
            nu > -1.0 && nu < 0.5,
            "−1 < ν < 0.5",
        )?;
        check(
            key("bore_diameter"),
            b.bore_diameter,
            b.bore_diameter > 0.0,
            "> 0 m (the fillet-foundation formula of Sainsot et al. needs the bore)",
        )?;

        let rs = b.cutter_tip_radius_coefficient;
        check(
            key("cutter_tip_radius_coefficient"),
            rs,
            rs >= 0.0,
            "≥ 0 (the cutter's tip radius ρ_fP/m; 0 is a sharp tip)",
        )?;
        let (m, alpha, ha) = (inp.module, inp.pressure_angle, inp.addendum_coefficient);
        let x = b.profile_shift;
        let generation = Generation {
            teeth: b.teeth,
            module: m,
            pressure_angle: alpha,
            dedendum_coefficient: inp.dedendum_coefficient,
            tip_radius_coefficient: rs,
            profile_shift: x,
        };
        let profile = ToothProfile::new(&generation).map_err(|e| match e {
            ProfileError::TipRadiusTooLarge { maximum } => EnergyError::CutterTipRadius {
                gear: name,
                value: rs,
                maximum,
            },
            ProfileError::TooThin { half_thickness } => EnergyError::TooThin {
                gear: name,
                teeth: b.teeth,
                profile_shift: x,
                half_thickness,
                minimum: generation.no_undercut_profile_shift(),
            },
        })?;
        let critical = profile.critical_section(CRITICAL_TANGENT_DEG.to_radians());
        let pitch_radius = profile.pitch_radius;
        let base_radius = profile.base_radius;
        let tip_radius = pitch_radius + (ha + x) * m;
        let root_radius = profile.root_radius;
        let base_half_angle = profile.base_half_angle;
        let tip_pressure_angle = (base_radius / tip_radius).acos();
        let tip_thickness = 2.0 * tip_radius * (base_half_angle - inv(tip_pressure_angle));
        let minimum = MIN_TIP_THICKNESS_PER_MODULE * m;
        if !(tip_thickness >= minimum) {
            return Err(EnergyError::PointedTooth {
                gear: name,
                profile_shift: x,
                tip_thickness,
                minimum,
            });
        }
        if !(root_radius > 0.0 && b.bore_diameter < 2.0 * root_radius) {
            return Err(EnergyError::BoreTooLarge {
                gear: name,
                bore_diameter: b.bore_diameter,
                root_diameter: 2.0 * root_radius,
            });
        }
        Ok(Self {
            teeth: b.teeth,
            pitch_radius,
            base_radius,
            tip_radius,
            root_radius,
            bore_radius: 0.5 * b.bore_diameter,
            base_half_angle,
            tip_thickness,
            root_half_thickness: root_radius * profile.root_half_angle.sin(),
            critical_half_thickness: profile.fillet(critical).0[0],
            critical_parameter: critical,
            profile,
            face_width: b.face_width,
            youngs_modulus: b.youngs_modulus,
            poissons_ratio: nu,
        })
    }

    /// Tian's profile parameter a where the usable involute starts (the form radius r_F):
    /// a_F = α2 − √((r_F/r_b)² − 1).
    fn involute_start_parameter(&self) -> f64 {
        self.base_half_angle - self.profile.form_roll_length / self.base_radius
    }

    /// Radius where the flank's usable involute starts: the form radius r_F [m].
    pub fn involute_start_radius(&self) -> f64 {
        self.profile.form_radius
    }

    /// Bending, shear, axial-compressive and fillet-foundation stiffness of this tooth with the
    /// load at the point of roll angle `roll` = tan(profile angle) = (roll length)/r_b.
    ///
    /// With α1 = roll − α2 the angle of the load to the normal of the tooth centre line and a the
    /// profile parameter, Tian (2004) (notation of Wu, Zuo & Parey 2008, eqs. 5–7):
    ///
    /// ```text
    /// 1/k_b = ∫_{−α1}^{a0} 3{1 + cos α1[(α2 − a)sin a − cos a]}²(α2 − a)cos a / (2EL[sin a + (α2 − a)cos a]³) da
    /// 1/k_s = ∫_{−α1}^{a0} 1.2(1 + ν)(α2 − a)cos a·cos²α1 / (EL[sin a + (α2 − a)cos a]) da
    /// 1/k_a = ∫_{−α1}^{a0} (α2 − a)cos a·sin²α1 / (2EL[sin a + (α2 − a)cos a]) da
    /// ```
    ///
    /// a0 = a_F, the form radius (see [`Self::involute_start_parameter`]). Below it, the fillet
    /// (x(γ), y(γ)) of [`ToothProfile::fillet`], γ from π/2 (root circle) to γ_F, adds the beam
    /// energies of sections of half-thickness h = x(γ) at height y(γ), with the moment
    /// M/F = cos α1·(y_c − y) − h_c·sin α1 (y_c, h_c the load point), I = 2h³L/3, A = 2hL,
    /// G = E/(2(1 + ν)):
    ///
    /// ```text
    /// 1/k_b += ∫ (M/F)²/(EI) dy   = 3/(2EL) ∫ (M/F)²/h³ dy
    /// 1/k_s += ∫ 1.2 cos²α1/(GA) dy = 1.2(1 + ν) cos²α1/(EL) ∫ dy/h
    /// 1/k_a += ∫ sin²α1/(EA) dy   = sin²α1/(2EL) ∫ dy/h
    /// ```
    ///
    /// integrated over γ with dy = (dy/dγ)·dγ.
    ///
    /// Fillet foundation (Sainsot, Velex & Duverger 2004, eq. 3 and Table 1):
    ///
    /// ```text
    /// 1/k_f = cos²α1/(EL) · {L*(u_f/S_f)² + M*(u_f/S_f) + P*(1 + Q* tan²α1)}
    /// X*(h_fi, θ_f) = A/θ_f² + B·h_fi² + C·h_fi/θ_f + D/θ_f + E·h_fi + F,   h_fi = r_f/r_int
    /// ```
    ///
    /// with u_f the distance along the centre line from the root circle to the point where the
    /// line of action of the load crosses the centre line, u_f = r_b/cos α1 − r_f (the line of
    /// action is tangent to the base circle), θ_f = X_f/r the half angle of the tooth at the root
    /// circle, where the two fillets touch it, and S_f = 2r_f·sin θ_f its chord. (Some authors take u_f to the height of the
    /// load point instead; the two differ by h_c·tan α1.)
    #[cfg(test)] // (the engine uses the form with its beam tables built once)
    pub(crate) fn stiffness_at(&self, roll: f64, gl: &GaussLegendre) -> ToothStiffness {
        self.stiffness_with(roll, &self.beam_tables(gl, Section::Whole))
    }

    /// [`Self::stiffness_at`] of the beam whose sections, and the tables of its integrals that
    /// do not depend on the load point, are `tables` ([`Self::beam_tables`]): a local fault's
    /// reduced section ([`super::fault`]) or the whole one. The fillet foundation is unchanged.
    ///
    /// The involute's integrals come from [`InvoluteTable`] (one panel per load point, the rest
    /// tabulated once per tooth), the fillet's from [`FilletMoments`].
    pub(crate) fn stiffness_with(&self, roll: f64, tables: &BeamTables) -> ToothStiffness {
        let (rb, a2) = (self.base_radius, self.base_half_angle);
        let (e, l, nu) = (self.youngs_modulus, self.face_width, self.poissons_ratio);
        let a1 = roll - a2;
        let (s1, c1) = a1.sin_cos();
        let [int_b, int_sa] = self.involute_integrals(a1, c1, tables);
        let mut inv_b = int_b / (e * l);
        let mut inv_s = SHEAR_FACTOR * (1.0 + nu) * c1 * c1 * int_sa / (e * l);
        let mut inv_a = s1 * s1 * int_sa / (2.0 * e * l);

        let rf = self.root_radius;
        let yc = rb * (c1 + (a1 + a2) * s1);
        let hc = rb * ((a1 + a2) * c1 - s1);
        let (fb, fs) = tables.fillet.integrals(yc - hc * s1 / c1);
        inv_b += 3.0 * c1 * c1 * fb / (2.0 * e * l);
        inv_s += SHEAR_FACTOR * (1.0 + nu) * c1 * c1 * fs / (e * l);
        inv_a += s1 * s1 * fs / (2.0 * e * l);

        let hr = self.root_half_thickness;
        let sf = 2.0 * hr;
        let theta_f = (hr / rf).asin();
        let hfi = rf / self.bore_radius;
        let uf = rb / c1 - rf;
        let [ls, ms, ps, qs] = sainsot_coefficients(hfi, theta_f);
        let ratio = uf / sf;
        let inv_f = c1 * c1 / (e * l)
            * (ls * ratio * ratio + ms * ratio + ps * (1.0 + qs * (s1 / c1).powi(2)));

        ToothStiffness {
            bending: 1.0 / inv_b,
            shear: 1.0 / inv_s,
            axial: 1.0 / inv_a,
            fillet: 1.0 / inv_f,
        }
    }

    /// The involute's bending integral ∫ 3·mom²(α2 − a)cos a/(2h³) da and shear/axial factor
    /// ∫ (α2 − a)cos a/h da from the load point (a = −α1) to a0 ([`Self::stiffness_with`]): the
    /// panel from −α1 to the first node L_j of `tables`' grid at or above it, plus the table's
    /// integrals from L_j. With Y(a) = X(a) + 1 = (α2 − a)sin a + 2sin²(a/2) (X as in
    /// mom = 1 + cos α1·X), mom = m_j + cos α1·(Y − Y_j), m_j = 2sin²(α1/2) + cos α1·Y_j, so the
    /// load point enters the tabulated part only through m_j and cos α1:
    /// mom² = m_j² + 2m_j·cos α1·(Y − Y_j) + cos²α1·(Y − Y_j)², each power of Y − Y_j ≥ 0
    /// integrated once per node ([`InvoluteTable`]).
    fn involute_integrals(&self, a1: f64, c1: f64, tables: &BeamTables) -> [f64; 2] {
        let a2 = self.base_half_angle;
        let section = tables.section;
        let direct = |a: f64| {
            let (sa, ca) = a.sin_cos();
            let h = section.involute(sa + (a2 - a) * ca, self.base_radius);
            let mom = 1.0 + c1 * ((a2 - a) * sa - ca);
            [
                3.0 * mom * mom * (a2 - a) * ca / (2.0 * h * h * h),
                (a2 - a) * ca / h,
            ]
        };
        let t = &tables.involute;
        let lower = -a1;
        let j = t.lower.partition_point(|&x| x < lower);
        let Some(&node) = t.lower.get(j) else {
            let top = *t.lower.last().expect("a grid has nodes");
            return t.rule.integrate2(lower, top, 1, direct);
        };
        let part = if node > lower {
            let panels = ((node - lower) / t.step).ceil().max(1.0) as usize;
            t.rule.integrate2(lower, node, panels, direct)
        } else {
            [0.0; 2]
        };
        let m = 2.0 * (0.5 * a1).sin().powi(2) + c1 * t.y[j];
        let [m0, m1, m2, shear] = t.from[j];
        [
            part[0] + 1.5 * (m * m * m0 + 2.0 * m * c1 * m1 + c1 * c1 * m2),
            part[1] + shear,
        ]
    }

    /// Y(a) = (α2 − a)sin a + 2sin²(a/2) and the weight (α2 − a)cos a/h³ of the involute's
    /// bending integrals, and (α2 − a)cos a/h, at profile parameter a ([`InvoluteTable`]).
    fn involute_terms(&self, a: f64, section: Section) -> [f64; 3] {
        let a2 = self.base_half_angle;
        let (sa, ca) = a.sin_cos();
        let h = section.involute(sa + (a2 - a) * ca, self.base_radius);
        let w = (a2 - a) * ca;
        [involute_y(a2, a), w / (h * h * h), w / h]
    }
}

/// Y(a) = (α2 − a)sin a + 2sin²(a/2) = X(a) + 1 without X's cancellation ([`ToothGeometry`]'s
/// involute integrals); it grows with a (dY/da = (α2 − a)cos a > 0 below the base circle).
fn involute_y(a2: f64, a: f64) -> f64 {
    (a2 - a) * a.sin() + 2.0 * (0.5 * a).sin().powi(2)
}

/// The section a tooth's cantilever keeps: whole, or reduced by a root crack (Chen & Shao 2011,
/// [`super::fault`]) that starts at the critical section (half-thickness `start` = h_c) and
/// ends at half-thickness `tip` = h_q = h_c − q·sin ν [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Section {
    Whole,
    Cracked { start: f64, tip: f64 },
}

impl Section {
    /// The involute's section, all of it above a crack's start: h ↦ (h + min(h, h_q))/2, with h
    /// in units of `unit` [m] (r_b).
    #[inline]
    fn involute(self, h: f64, unit: f64) -> f64 {
        match self {
            Section::Whole => h,
            Section::Cracked { tip, .. } => 0.5 * (h + h.min(tip / unit)),
        }
    }

    /// The fillet's section [m]: the fillet widens monotonically towards the root, so the
    /// sections below a crack's start are those wider than h_c and keep their whole section;
    /// the ones above get the involute's law.
    fn fillet(self, h: f64) -> f64 {
        match self {
            Section::Cracked { start, .. } if h <= start => self.involute(h, 1.0),
            _ => h,
        }
    }
}

impl ToothGeometry {
    /// What the beam integrals of [`Self::stiffness_with`] need that does not depend on the load
    /// point, for `section`: built once per tooth and section law instead of once per contact
    /// position. A cracked section's fillet quadrature runs over the fillet above the crack's
    /// start and below it separately (8 panels each, `gl` on each), so that no panel straddles
    /// the jump in the section; the involute's grid has a node where the crack's tip is, where
    /// the section law has a kink.
    pub(crate) fn beam_tables(&self, gl: &GaussLegendre, section: Section) -> BeamTables {
        let (top, root) = (self.profile.junction, std::f64::consts::FRAC_PI_2);
        let nodes: Vec<(f64, f64)> = match section {
            Section::Whole => gl.points(top, root, 8).collect(),
            Section::Cracked { .. } => {
                let split = self.critical_parameter;
                gl.points(top, split, 8)
                    .chain(gl.points(split, root, 8))
                    .collect()
            }
        };
        BeamTables {
            section,
            fillet: self.fillet_moments(nodes, section),
            involute: self.involute_table(section),
        }
    }

    /// The fillet's moments over the quadrature nodes (γ, weight) of [`Self::beam_tables`].
    fn fillet_moments(&self, nodes: Vec<(f64, f64)>, section: Section) -> FilletMoments {
        // c_i = w_i·(dy/dγ)_i/h_i³: ∫ (y_0 − y)²/h³ dy ≈ −Σ c_i (y_0 − y_i)² (γ runs from the
        // form point down to the root circle, where y falls).
        let terms: Vec<(f64, f64, f64)> = nodes
            .into_iter()
            .map(|(g, weight)| {
                let ([h, y], [_, dy]) = self.profile.fillet(g);
                let h = section.fillet(h);
                (weight * dy / h.powi(3), y, weight * dy / h)
            })
            .collect();
        let s0: f64 = terms.iter().map(|t| t.0).sum();
        let centroid = terms.iter().map(|t| t.0 * t.1).sum::<f64>() / s0;
        let s2 = terms.iter().map(|t| t.0 * (t.1 - centroid).powi(2)).sum();
        FilletMoments {
            s0,
            centroid,
            s2,
            shear: -terms.iter().map(|t| t.2).sum::<f64>(),
        }
    }

    /// The involute's integrals from each node of a grid of lower limits to a0
    /// ([`InvoluteTable`]): [`INVOLUTE_INTERVALS`] equal intervals from a hair below the tip's
    /// parameter to a0, plus a node wherever the involute's half-thickness crosses a crack's
    /// tip h_q, where `section` has a kink.
    fn involute_table(&self, section: Section) -> InvoluteTable {
        let rule = GaussLegendre::new(INVOLUTE_RULE);
        let a2 = self.base_half_angle;
        let top = self.involute_start_parameter();
        let tip_roll = (self.tip_radius.powi(2) / self.base_radius.powi(2) - 1.0).sqrt();
        let low = a2 - tip_roll - 1e-3;
        let n = INVOLUTE_INTERVALS;
        let mut lower: Vec<f64> = (0..=n)
            .map(|i| low + (top - low) * i as f64 / n as f64)
            .collect();
        lower[n] = top;
        if let Section::Cracked { tip, .. } = section {
            let k = tip / self.base_radius;
            let h = |a: f64| {
                let (sa, ca) = f64::sin_cos(a);
                sa + (a2 - a) * ca - k
            };
            let mut crossings = Vec::new();
            for w in lower.windows(2) {
                if (h(w[0]) > 0.0) != (h(w[1]) > 0.0) {
                    let up = h(w[1]) > 0.0;
                    crossings.push(super::root::bisect(w[0], w[1], 60, |a| (h(a) > 0.0) == up));
                }
            }
            lower.extend(crossings);
            lower.sort_by(f64::total_cmp);
        }
        // From each node L_j: ∫ (Y − Y_j)^k·w/h³ for k = 0, 1, 2 and ∫ w/h, the interval to the
        // next node by quadrature, the rest from that node's moments shifted by
        // δ = Y_{j+1} − Y_j > 0 (every term ≥ 0).
        let y: Vec<f64> = lower.iter().map(|&a| involute_y(a2, a)).collect();
        let mut from = vec![[0.0; 4]; lower.len()];
        for j in (0..lower.len() - 1).rev() {
            let yj = y[j];
            let part = rule
                .points(lower[j], lower[j + 1], 1)
                .fold([0.0; 4], |s, (a, w)| {
                    let [ya, r, q] = self.involute_terms(a, section);
                    let d = ya - yj;
                    [
                        s[0] + w * r,
                        s[1] + w * r * d,
                        s[2] + w * r * d * d,
                        s[3] + w * q,
                    ]
                });
            let [n0, n1, n2, ns] = from[j + 1];
            let delta = y[j + 1] - yj;
            from[j] = [
                part[0] + n0,
                part[1] + (n1 + delta * n0),
                part[2] + (n2 + 2.0 * delta * n1 + delta * delta * n0),
                part[3] + ns,
            ];
        }
        InvoluteTable {
            rule,
            step: (top - low) / n as f64,
            lower,
            y,
            from,
        }
    }
}

/// Gauss–Legendre points of each panel of [`InvoluteTable`] (its grid's intervals and the panel
/// from a load point to the next node).
const INVOLUTE_RULE: usize = 8;
/// Equal intervals of [`InvoluteTable`]'s grid.
const INVOLUTE_INTERVALS: usize = 32;

/// One tooth's beam tables for one section law ([`ToothGeometry::beam_tables`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BeamTables {
    section: Section,
    fillet: FilletMoments,
    involute: InvoluteTable,
}

/// The involute's integrals from each node L_j of a grid of lower limits (ascending, the last
/// a0) to a0 ([`ToothGeometry::involute_integrals`]): Y_j = Y(L_j) and, with the weight
/// w = (α2 − a)cos a, ∫ (Y − Y_j)^k·w/h³ da for k = 0, 1, 2 and ∫ w/h da.
#[derive(Debug, Clone, PartialEq)]
struct InvoluteTable {
    rule: GaussLegendre,
    step: f64,
    lower: Vec<f64>,
    y: Vec<f64>,
    from: Vec<[f64; 4]>,
}

/// The fillet's bending and shear integrals as moments of its quadrature nodes: with
/// c_i = w_i·(dy/dγ)_i/h_i³, Σ c_i (y_0 − y_i)² = s0·(y_0 − ȳ)² + s2 about the centroid
/// ȳ = Σ c_i y_i/s0, s2 = Σ c_i (y_i − ȳ)² (no cancellation: the c_i have one sign).
#[derive(Debug, Clone, Copy, PartialEq)]
struct FilletMoments {
    s0: f64,
    centroid: f64,
    s2: f64,
    shear: f64,
}

impl FilletMoments {
    /// The fillet's ∫ (y_0 − y)²/h³ dy and ∫ dy/h from the root circle (γ = π/2) to the form
    /// point (γ_F): M/F = cos α1·(y_0 − y) with y_0 = y_c − h_c·tan α1, where the load's line of
    /// action crosses the centre line.
    fn integrals(&self, y0: f64) -> (f64, f64) {
        let d = y0 - self.centroid;
        (-(self.s0 * d * d + self.s2), self.shear)
    }
}

/// L*, M*, P*, Q* of Sainsot, Velex & Duverger (2004), Table 1:
/// X* = A/θ_f² + B·h_fi² + C·h_fi/θ_f + D/θ_f + E·h_fi + F.
pub fn sainsot_coefficients(hfi: f64, theta_f: f64) -> [f64; 4] {
    const T: [[f64; 6]; 4] = [
        [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
        [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
        [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
        [
            -6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904,
        ],
    ];
    T.map(|[a, b, c, d, e, f]| {
        a / (theta_f * theta_f) + b * hfi * hfi + c * hfi / theta_f + d / theta_f + e * hfi + f
    })
}

impl EnergyModel {
    /// Validates the input and resolves the geometry.
    ///
    /// Operating geometry of a profile-shifted pair (backlash-free mesh):
    /// inv α' = inv α + 2·tan α·(x1 + x2)/(z1 + z2), a' = (r1 + r2)·cos α/cos α';
    /// contact ratio ε = [√(r_a1² − r_b1²) + √(r_a2² − r_b2²) − a'·sin α']/(π·m·cos α).
    ///
    /// Hertzian stiffness (Yang & Lin 1987), constant along the path of contact:
    /// k_h = πEL/(4(1 − ν²)) for equal materials; in general, with both compliances in series,
    /// k_h = πL/(2[(1 − ν1²)/E1 + (1 − ν2²)/E2]), which reduces to the former. L is the common
    /// face width min(L1, L2).
    pub fn new(input: EnergyInput) -> Result<Self, EnergyError> {
        let m = input.module;
        check("geometry.module".into(), m, m > 0.0, "> 0 m")?;
        let alpha = input.pressure_angle;
        check(
            "geometry.pressure_angle_deg".into(),
            alpha,
            alpha > 0.0 && alpha < 45f64.to_radians(),
            "0° < α < 45°",
        )?;
        let ha = input.addendum_coefficient;
        check("geometry.addendum_coefficient".into(), ha, ha > 0.0, "> 0")?;
        let hf = input.dedendum_coefficient;
        check(
            "geometry.dedendum_coefficient".into(),
            hf,
            hf >= ha,
            "≥ geometry.addendum_coefficient (no negative tip clearance)",
        )?;

        let pinion = ToothGeometry::new("pinion", &input.pinion, &input)?;
        let gear = ToothGeometry::new("gear", &input.gear, &input)?;

        let (z1, z2) = (input.pinion.teeth as f64, input.gear.teeth as f64);
        let (x1, x2) = (input.pinion.profile_shift, input.gear.profile_shift);
        let target = inv(alpha) + 2.0 * alpha.tan() * (x1 + x2) / (z1 + z2);
        let op = inv_inverse(target, alpha);
        check(
            "pinion.profile_shift + gear.profile_shift".into(),
            x1 + x2,
            op.is_finite() && op > 0.0 && op < std::f64::consts::FRAC_PI_2,
            "a sum that gives an operating pressure angle in (0°, 90°)",
        )?;
        let centre = (pinion.pitch_radius + gear.pitch_radius) * alpha.cos() / op.cos();
        let base_pitch = std::f64::consts::PI * m * alpha.cos();
        let line = centre * op.sin();
        let tip_len = |g: &ToothGeometry| (g.tip_radius.powi(2) - g.base_radius.powi(2)).sqrt();
        let tip_start = line - tip_len(&gear);
        let tip_end = tip_len(&pinion);
        // Interference: the lowest contact point on each flank must lie on its usable involute.
        // Below the form radius of an undercut tooth there is no flank to meet (the cutter's tip,
        // deeper than the mating tip, cleared it): the path of contact is shortened instead.
        for (name, g, roll_len) in [
            ("pinion", &pinion, tip_start),
            ("gear", &gear, line - tip_end),
        ] {
            let form = g.profile.form_roll_length;
            if g.profile.undercut.is_none() && !(roll_len >= form) {
                return Err(EnergyError::Interference {
                    gear: name,
                    contact_radius: g.base_radius.hypot(roll_len.max(0.0)),
                    involute_start: g.involute_start_radius(),
                });
            }
        }
        let start = tip_start.max(pinion.profile.form_roll_length);
        let end = tip_end.min(line - gear.profile.form_roll_length);
        let contact_ratio = (end - start) / base_pitch;
        if !(contact_ratio > 1.0 && contact_ratio < 2.0) {
            return Err(EnergyError::ContactRatio(contact_ratio));
        }
        let l = input.pinion.face_width.min(input.gear.face_width);
        let compliance = |b: &GearBlank| (1.0 - b.poissons_ratio.powi(2)) / b.youngs_modulus;
        let hertz = std::f64::consts::PI * l
            / (2.0 * (compliance(&input.pinion) + compliance(&input.gear)));
        let gl = GaussLegendre::new(16);
        let tables = [&pinion, &gear].map(|t| t.beam_tables(&gl, Section::Whole));
        Ok(Self {
            input,
            pinion,
            gear,
            mesh: MeshGeometry {
                operating_pressure_angle: op,
                operating_centre_distance: centre,
                base_pitch,
                line_of_action: line,
                start_of_contact: start,
                end_of_contact: end,
                contact_ratio,
                tip_contact_ratio: (tip_end - tip_start) / base_pitch,
            },
            hertz,
            gl,
            tables,
        })
    }

    /// Stiffness of a healthy tooth of gear `g` (0: pinion) loaded at roll angle `roll`
    /// ([`ToothGeometry::stiffness_at`], with its beam tables built once).
    pub(crate) fn tooth_at(&self, g: usize, roll: f64) -> ToothStiffness {
        let t = [&self.pinion, &self.gear][g];
        t.stiffness_with(roll, &self.tables[g])
    }

    /// Stiffness of one tooth pair whose contact point is `s` [m] along the path of contact from
    /// its start A (0 ≤ s ≤ ε·p_b): the pinion's roll length is N1A + s, the gear's N1N2 − N1A − s.
    pub fn pair_at(&self, s: f64) -> PairStiffness {
        let l1 = self.mesh.start_of_contact + s;
        let l2 = self.mesh.line_of_action - l1;
        let p = self.tooth_at(0, l1 / self.pinion.base_radius);
        let g = self.tooth_at(1, l2 / self.gear.base_radius);
        PairStiffness::in_series(self.hertz, p, g)
    }

    /// Total mesh stiffness at mesh fraction u [N/m] (periodic; right-continuous at switches).
    pub fn stiffness(&self, u: f64) -> f64 {
        let m = &self.mesh;
        two_pairs(u, m.base_pitch, m.contact_ratio, |s| self.pair_at(s).total)
    }

    /// The TVMS sampled at u_i = i/samples, i = 0 … samples − 1, with per-pair and
    /// per-component arrays and the exact (quadrature) means.
    pub fn tvms(&self, samples: usize) -> EnergyTvms {
        let eps = self.mesh.contact_ratio;
        let pb = self.mesh.base_pitch;
        let mut pairs = [PairSeries::default(), PairSeries::default()];
        let mut mesh_fraction = Vec::with_capacity(samples);
        let mut k_total = Vec::with_capacity(samples);
        for i in 0..samples {
            let u = i as f64 / samples as f64;
            let first = self.pair_at(u * pb);
            let second = (u < eps - 1.0).then(|| self.pair_at((1.0 + u) * pb));
            mesh_fraction.push(u);
            k_total.push(first.total + second.map_or(0.0, |p| p.total));
            pairs[0].push(Some(first));
            pairs[1].push(second);
        }
        let kp = |s: f64| self.pair_at(s).total;
        let gl = &self.gl;
        let d = eps - 1.0;
        let double = gl.integrate(0.0, d, 8, |u| kp(u * pb) + kp((1.0 + u) * pb)) / d;
        let single = gl.integrate(d, 1.0, 8, |u| kp(u * pb)) / (1.0 - d);
        EnergyTvms {
            mesh_fraction,
            k_total,
            pairs,
            contact_ratio: eps,
            switch_fractions: [d, 1.0],
            mean: double * d + single * (1.0 - d),
            double_tooth_mean: double,
            single_tooth_mean: single,
        }
    }

    /// The TVMS as a [`StiffnessModel::Table`] for the integrator: `points_per_segment` (≥ 2)
    /// points in each of the double-tooth segment [0, ε − 1) and the single-tooth segment
    /// [ε − 1, 1), the last one a hair (1e-9 of the segment) before the switch, with the switches
    /// declared at 0 and ε − 1.
    pub fn stiffness_model(
        &self,
        points_per_segment: usize,
    ) -> Result<StiffnessModel, StiffnessModelError> {
        tabulate(self.mesh.contact_ratio, points_per_segment, |u| {
            self.stiffness(u)
        })
    }
}

impl PairStiffness {
    /// The pair of contact stiffness k_h and teeth `pinion`, `gear` in series.
    pub(crate) fn in_series(hertz: f64, pinion: ToothStiffness, gear: ToothStiffness) -> Self {
        let total = 1.0 / (1.0 / hertz + pinion.compliance() + gear.compliance());
        Self {
            hertz,
            pinion,
            gear,
            total,
        }
    }
}

/// The mesh stiffness at mesh fraction u (periodic) of pairs `pair(s)` s along the path from
/// where they enter, base pitch `pb` apart: the pair at u·p_b, and for u < ε − 1 the one that
/// entered a cycle before it.
pub(crate) fn two_pairs(u: f64, pb: f64, contact_ratio: f64, pair: impl Fn(f64) -> f64) -> f64 {
    let u = u - u.floor();
    let mut k = pair(u * pb);
    if u < contact_ratio - 1.0 {
        k += pair((1.0 + u) * pb);
    }
    k
}

/// A mesh stiffness `k(u)` with contact ratio ε as [`EnergyModel::stiffness_model`] lays it out.
pub(crate) fn tabulate(
    contact_ratio: f64,
    points_per_segment: usize,
    k: impl Fn(f64) -> f64,
) -> Result<StiffnessModel, StiffnessModelError> {
    let n = points_per_segment.max(2);
    let d = contact_ratio - 1.0;
    let mut u = Vec::with_capacity(2 * n);
    for (a, b) in [(0.0, d), (d, 1.0)] {
        for j in 0..n {
            u.push(a + (b - a) * (j as f64 / (n - 1) as f64) * (1.0 - 1e-9));
        }
    }
    let k = u.iter().map(|&x| k(x)).collect();
    StiffnessModel::from_points(u, k, vec![0.0, d])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blank(teeth: u32, bore: f64) -> GearBlank {
        GearBlank {
            teeth,
            profile_shift: 0.0,
            face_width: 0.02,
            youngs_modulus: 206e9,
            poissons_ratio: 0.3,
            bore_diameter: bore,
            cutter_tip_radius_coefficient: 0.38,
        }
    }

    /// The paper's pair (23/47, m = 2.5 mm, α = 20°) in steel, 20 mm wide, bores 20/40 mm.
    fn paper_input() -> EnergyInput {
        EnergyInput::new(
            blank(23, 0.020),
            blank(47, 0.040),
            2.5e-3,
            20f64.to_radians(),
        )
    }

    fn paper() -> EnergyModel {
        EnergyModel::new(paper_input()).unwrap()
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// Every component of `got` within `tol` of `want`'s, relative; `what` names the case.
    fn assert_each_within(got: &[f64], want: &[f64], tol: f64, what: &str) {
        assert_eq!(got.len(), want.len(), "{what}");
        for (j, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(rel(*g, *w) < tol, "{what}: component {j}: {g} vs {w}");
        }
    }

    /// s_Fn/2 of ISO 6336-3's closed form ([`crate::mesh::root`]'s test of the critical section)
    /// for a standard tooth (x = 0) cut by the ISO 53 rack (ρ_fP = 0.38·m) [m].
    fn iso_critical_half_thickness(z: u32, m: f64) -> f64 {
        0.5 * crate::mesh::root::tests::iso_s_fn(z, 0.0, 0.38, m)
    }

    /// The tooth's beam compliances E·L·(1/k_b, 1/k_s, 1/k_a) with the load at roll angle
    /// `roll`, computed independently of the model: the profile is the brute-force rack envelope
    /// of [`super::super::root`]'s tests (the cutter swept through 2000 positions) on radii
    /// r_f … r_c crowded towards the root, below them the fillet's foot on the root circle (polar
    /// angle X_f/r, X_f of the tip circle found by offsetting the cutter's lines), each section
    /// (h, y) = r·(sin ψ, cos ψ), and the beam
    /// energies ∫M²/(EI) dy, ∫1.2F_b²/(GA) dy, ∫F_a²/(EA) dy by the trapezoidal rule in y. The
    /// load point and its angle α1 come from the involute's polar form: r_c = r_b·√(1 + t²),
    /// ψ_c = α2 − (t − atan t), α1 = atan t − ψ_c.
    fn independent_compliance(t: &ToothGeometry, m: f64, hf: f64, roll: f64) -> [f64; 3] {
        independent_cracked_compliance(t, m, hf, roll, [f64::INFINITY; 2])
    }

    /// [`independent_compliance`] of a tooth with a root crack that starts at the section of
    /// half-thickness `crack[0]` and whose tip is `crack[1]` [m] from the centre line (∞: no
    /// crack): each section above the start (narrower than it; the profile narrows from the
    /// root up) spans h on the healthy side and min(h, h_q) on the cracked side, with its own
    /// area A = (h + h_e)L and second moment I = (h + h_e)³L/12 in ∫M²/(EI), ∫1.2F_b²/(GA),
    /// ∫F_a²/(EA) (Chen & Shao 2011); the sections below it are whole.
    pub(crate) fn independent_cracked_compliance(
        t: &ToothGeometry,
        m: f64,
        hf: f64,
        roll: f64,
        [h_start, hq]: [f64; 2],
    ) -> [f64; 3] {
        let (z, alpha) = (t.teeth, 20f64.to_radians());
        let r = 0.5 * m * z as f64;
        let rb = r * alpha.cos();
        let a2 = std::f64::consts::PI / (2.0 * z as f64) + alpha.tan() - alpha;
        let rc = rb * (1.0 + roll * roll).sqrt();
        let psi_c = a2 - (roll - roll.atan());
        let (hc, yc) = (rc * psi_c.sin(), rc * psi_c.cos());
        let a1 = roll.atan() - psi_c;
        let (s1, c1) = a1.sin_cos();
        let sec = independent_sections(z, m, hf, roll);
        let f = |[h, y]: [f64; 2]| {
            let mom = c1 * (yc - y) - hc * s1;
            let width = if h > h_start { 2.0 * h } else { h + h.min(hq) }; // A/L
            let inertia = width.powi(3) / 12.0; // I/L
            let g = 1.0 / (2.0 * (1.0 + t.poissons_ratio)); // G/E
            [
                mom * mom / inertia,
                1.2 * c1 * c1 / (g * width),
                s1 * s1 / width,
            ]
        };
        // Trapezoidal rule on every point and on every other one, then Richardson's
        // extrapolation (the error of the rule falls as the square of the spacing).
        let trapezoid = |pts: &[[f64; 2]]| {
            let mut out = [0.0; 3];
            for w in pts.windows(2) {
                let (f0, f1, dy) = (f(w[0]), f(w[1]), w[1][1] - w[0][1]);
                for j in 0..3 {
                    out[j] += 0.5 * (f0[j] + f1[j]) * dy;
                }
            }
            out
        };
        let richardson = |sec: &[[f64; 2]]| {
            let fine = trapezoid(sec);
            // Every other point, and the last one if the count is even (its interval then
            // spans one fine step).
            let mut coarse: Vec<[f64; 2]> = sec.iter().step_by(2).copied().collect();
            if sec.len() % 2 == 0 {
                coarse.extend(sec.last());
            }
            let coarse = trapezoid(&coarse);
            [0, 1, 2].map(|j| fine[j] + (fine[j] - coarse[j]) / 3.0)
        };
        // The section jumps at the crack's start: the sections below it and above it are
        // integrated apart, each to the start's height (interpolated linearly in h between its
        // neighbours; the sections narrow from the root up).
        let Some(i) = sec.iter().position(|s| s[0] <= h_start).filter(|&i| i > 0) else {
            return richardson(&sec);
        };
        let ([h0, y0], [h1, y1]) = (sec[i - 1], sec[i]);
        let y = y0 + (y1 - y0) * (h_start - h0) / (h1 - h0);
        // Just below the start (the whole section) and just above it (the cracked one).
        let below: Vec<[f64; 2]> = sec[..i]
            .iter()
            .copied()
            .chain([[h_start * (1.0 + 1e-15), y]])
            .collect();
        let above: Vec<[f64; 2]> = [[h_start, y]]
            .into_iter()
            .chain(sec[i..].iter().copied())
            .collect();
        let (a, b) = (richardson(&below), richardson(&above));
        [0, 1, 2].map(|j| a[j] + b[j])
    }

    /// The sections (h, y) of [`independent_cracked_compliance`]'s tooth (z teeth, module m,
    /// dedendum h_f, α = 20°, ρ* = 0.38, no shift) from the root circle up to the load point at
    /// roll angle `roll`. The brute-force envelope is most of the tests' time and does not depend
    /// on the crack, so each (z, m, h_f, roll) is computed once in the test binary: the beam, crack
    /// and bending tests load the paper's teeth at the same roll angles.
    fn independent_sections(z: u32, m: f64, hf: f64, roll: f64) -> Vec<[f64; 2]> {
        type Cell = std::sync::Arc<std::sync::OnceLock<Vec<[f64; 2]>>>;
        static DONE: std::sync::Mutex<std::collections::BTreeMap<[u64; 4], Cell>> =
            std::sync::Mutex::new(std::collections::BTreeMap::new());
        let key = [z as u64, m.to_bits(), hf.to_bits(), roll.to_bits()];
        let cell = DONE.lock().unwrap().entry(key).or_default().clone();
        cell.get_or_init(|| {
            let n = 300;
            let (x, alpha) = (0.0, 20f64.to_radians());
            let g = crate::mesh::root::Generation {
                teeth: z,
                module: m,
                pressure_angle: alpha,
                dedendum_coefficient: hf,
                tip_radius_coefficient: 0.38,
                profile_shift: x,
            };
            let r = 0.5 * m * z as f64;
            let (rb, rf) = (r * alpha.cos(), r - hf * m);
            let a2 = std::f64::consts::PI / (2.0 * z as f64) + alpha.tan() - alpha;
            let rc = rb * (1.0 + roll * roll).sqrt();
            let psi_c = a2 - (roll - roll.atan());
            let radii: Vec<f64> = (1..=n)
                .map(|k| rf + (rc - rf) * (k as f64 / n as f64).powi(2))
                .collect();
            let mut psi = crate::mesh::root::tests::envelope(&g, &radii[..n - 1], 2000);
            psi.push(psi_c);
            // The fillet's foot on the root circle: the tip circle's lowest point when its
            // centre passes over it, at the polar angle X_f/r.
            let theta_f = crate::mesh::root::tests::tip_centre(&g)[0] / r;
            std::iter::once([rf * theta_f.sin(), rf * theta_f.cos()])
                .chain(
                    radii
                        .iter()
                        .zip(&psi)
                        .map(|(r, p)| [r * p.sin(), r * p.cos()]),
                )
                .collect()
        })
        .clone()
    }

    /// The model's bending, shear and axial compliances over the generated profile (fillet and
    /// involute) agree with the independent calculation, for a tooth without undercut whose root
    /// circle lies below (23 teeth) or above (47) its base circle and for undercut pinions (17 and
    /// 12 teeth, where the fillet cuts into the involute), with the load low, at the pitch point
    /// and at the tip.
    #[test]
    fn beam_compliances_over_the_generated_profile_match_an_independent_quadrature() {
        let m3 = |z1: u32| {
            let mut i = paper_input();
            i.module = 3e-3;
            i.pinion.teeth = z1;
            i.gear.teeth = 38;
            EnergyModel::new(i).unwrap()
        };
        let paper = paper();
        let (p17, p12) = (m3(17), m3(12));
        assert!(p17.pinion.profile.undercut.is_some() && p12.pinion.profile.undercut.is_some());
        for (model, t, module) in [
            (&paper, &paper.pinion, 2.5e-3),
            (&paper, &paper.gear, 2.5e-3),
            (&p17, &p17.pinion, 3e-3),
            (&p12, &p12.pinion, 3e-3),
        ] {
            let rb = t.base_radius;
            let low = t.profile.form_roll_length / rb + 0.02;
            let tip = (t.tip_radius.powi(2) / (rb * rb) - 1.0).sqrt();
            for roll in [low, 20f64.to_radians().tan(), tip] {
                let k = t.stiffness_at(roll, &model.gl);
                let el = t.youngs_modulus * t.face_width;
                let want = independent_compliance(t, module, 1.25, roll);
                let got = [1.0 / k.bending, 1.0 / k.shear, 1.0 / k.axial].map(|c| c * el);
                let what = format!("z = {}, roll {roll}", t.teeth);
                assert_each_within(&got, &want, 1e-5, &what);
            }
        }
    }

    /// The tabulated involute integrals ([`InvoluteTable`]: one panel per load point, moments of
    /// Y − Y_j from the grid's nodes) equal the direct composite quadrature of the integrands
    /// as printed (mom² unexpanded, 2 × 64 panels of 16 points, split where a crack's tip puts a
    /// kink in the section) to round-off, whole and cracked, from the form point to the tip.
    #[test]
    fn tabulated_involute_integrals_equal_the_direct_quadrature() {
        let mut input = paper_input();
        let g16 = GaussLegendre::new(16);
        for (z1, z2, m) in [(23, 47, 2.5e-3), (17, 38, 3e-3), (12, 38, 3e-3)] {
            (input.pinion.teeth, input.gear.teeth, input.module) = (z1, z2, m);
            let model = EnergyModel::new(input).unwrap();
            for t in [&model.pinion, &model.gear] {
                let (rb, a2, a0) = (
                    t.base_radius,
                    t.base_half_angle,
                    t.involute_start_parameter(),
                );
                let h = |a: f64| a.sin() + (a2 - a) * a.cos();
                for depth in [0.0, 1e-3, 2e-3, 3e-3] {
                    let start = t.critical_half_thickness;
                    let tip = start - depth * 45f64.to_radians().sin();
                    let section = match depth {
                        0.0 => Section::Whole,
                        _ => Section::Cracked { start, tip },
                    };
                    let low = t.profile.form_roll_length / rb + 0.01;
                    let top = (t.tip_radius.powi(2) / (rb * rb) - 1.0).sqrt();
                    let tables = t.beam_tables(&g16, section);
                    for i in 0..=24 {
                        let roll = low + (top - low) * i as f64 / 24.0;
                        let a1 = roll - a2;
                        let c1 = a1.cos();
                        // The kink: where h(a)·r_b = h_q on [−α1, a0], by bisection.
                        let (mut lo, mut hi) = (-a1, a0);
                        let kink = (depth > 0.0 && (h(lo) * rb - tip) * (h(hi) * rb - tip) < 0.0)
                            .then(|| {
                                for _ in 0..80 {
                                    let mid = 0.5 * (lo + hi);
                                    if (h(mid) * rb > tip) == (h(hi) * rb > tip) {
                                        hi = mid;
                                    } else {
                                        lo = mid;
                                    }
                                }
                                0.5 * (lo + hi)
                            });
                        let f = |a: f64| {
                            let hs =
                                0.5 * (h(a) + h(a).min(if depth > 0.0 { tip / rb } else { h(a) }));
                            let mom = 1.0 + c1 * ((a2 - a) * a.sin() - a.cos());
                            let w = (a2 - a) * a.cos();
                            [3.0 * mom * mom * w / (2.0 * hs.powi(3)), w / hs]
                        };
                        let split = kink.unwrap_or(0.5 * (a0 - a1));
                        let want = [(-a1, split), (split, a0)]
                            .map(|(a, b)| g16.integrate2(a, b, 64, f))
                            .into_iter()
                            .fold([0.0; 2], |s, v| [s[0] + v[0], s[1] + v[1]]);
                        let got = t.involute_integrals(a1, c1, &tables);
                        let what = format!("z = {}, depth {depth}, roll {roll}", t.teeth);
                        assert_each_within(&got, &want, 1e-13, &what);
                    }
                }
            }
        }
    }

    /// A root crack's bending, shear and axial compliances (the reduced sections of Chen & Shao
    /// 2011, through [`crate::mesh::fault`]) agree with the independent quadrature over the
    /// brute-force profile with each section's own A and I, for cracks to 30, 60 and 90 % of the
    /// depth that reaches the centre line, the load low, at the pitch point and at the tip. The
    /// crack starts at ISO 6336-3's critical section, whose half-thickness the test takes from the
    /// standard's closed form ([`iso_critical_half_thickness`]), not from the model.
    #[test]
    fn cracked_tooth_compliances_match_an_independent_quadrature() {
        use crate::mesh::{ToothFault, ToothFaults};
        let model = paper();
        let angle = 45f64.to_radians();
        for (g, t) in [(0, &model.pinion), (1, &model.gear)] {
            let rb = t.base_radius;
            let low = t.profile.form_roll_length / rb + 0.02;
            let tip = (t.tip_radius.powi(2) / (rb * rb) - 1.0).sqrt();
            let hc = iso_critical_half_thickness(t.teeth, 2.5e-3);
            for frac in [0.3, 0.6, 0.9] {
                let depth = frac * hc / angle.sin();
                let hq = hc - depth * angle.sin();
                let f = ToothFault::Crack { depth, angle };
                for roll in [low, 20f64.to_radians().tan(), tip] {
                    let k = model.faulty_tooth(g, roll, &ToothFaults::of(&f), false);
                    let el = t.youngs_modulus * t.face_width;
                    let want = independent_cracked_compliance(t, 2.5e-3, 1.25, roll, [hc, hq]);
                    let got = [1.0 / k.bending, 1.0 / k.shear, 1.0 / k.axial].map(|c| c * el);
                    let what = format!("z = {}, crack {frac}, roll {roll}", t.teeth);
                    assert_each_within(&got, &want, 2e-4, &what);
                }
            }
        }
    }

    /// The fillet-foundation formula's inputs come from the generated root: θ_f is where the
    /// brute-force envelope meets the root circle, and S_f = 2·r_f·sin θ_f.
    #[test]
    fn fillet_foundation_sees_the_generated_root_thickness() {
        let m = paper();
        for t in [&m.pinion, &m.gear] {
            let g = crate::mesh::root::Generation {
                teeth: t.teeth,
                module: 2.5e-3,
                pressure_angle: 20f64.to_radians(),
                dedendum_coefficient: 1.25,
                tip_radius_coefficient: 0.38,
                profile_shift: 0.0,
            };
            let psi =
                crate::mesh::root::tests::envelope(&g, &[t.root_radius * (1.0 + 1e-9)], 20000);
            assert!(
                (t.root_half_thickness - t.root_radius * psi[0].sin()).abs()
                    < 1e-3 * t.root_half_thickness,
                "{} vs {}",
                t.root_half_thickness,
                t.root_radius * psi[0].sin()
            );
        }
    }

    #[test]
    fn contact_ratio_and_path_match_hand_calculation() {
        let m = paper();
        // Same as geometry.rs's hand value; N1A, N1E from the mpmath script.
        assert!((m.mesh.contact_ratio - 1.667_675_063_18).abs() < 1e-10);
        assert!(rel(m.mesh.start_of_contact, 3.398_360_527_33e-3) < 1e-10);
        assert!(rel(m.mesh.end_of_contact, 1.570_635_046_70e-2) < 1e-10);
        let g = crate::geometry::PairGeometry::new(23, 47, 2.5e-3, 20f64.to_radians(), 1.0, None)
            .unwrap();
        assert!((m.mesh.contact_ratio - g.contact_ratio).abs() < 1e-12);
    }

    /// 23/47 with x1 = 0.3, x2 = −0.1; hand values from mpmath: findroot of
    /// inv α' = inv α + 2 tan α (x1 + x2)/(z1 + z2), a' = (r1 + r2)cos α/cos α',
    /// ε from the shifted tip radii, s_a1 = 2r_a1[(π/2 + 2x1 tan α)/z1 + inv α − inv α_a1].
    #[test]
    fn profile_shifted_operating_geometry_matches_hand_calculation() {
        let mut inp = paper_input();
        inp.pinion.profile_shift = 0.3;
        inp.gear.profile_shift = -0.1;
        let m = EnergyModel::new(inp).unwrap();
        assert!(rel(m.mesh.operating_pressure_angle, 0.364_053_285_160_327) < 1e-13);
        assert!(rel(m.mesh.operating_centre_distance, 0.087_989_846_994_518_3) < 1e-13);
        assert!(rel(m.mesh.contact_ratio, 1.594_240_463_489_06) < 1e-12);
        assert!(rel(m.pinion.tip_thickness, 1.504_472_042_853_61e-3) < 1e-12);
    }

    fn scaled(f: impl Fn(&mut GearBlank)) -> EnergyModel {
        let mut inp = paper_input();
        f(&mut inp.pinion);
        f(&mut inp.gear);
        EnergyModel::new(inp).unwrap()
    }

    fn all_components(p: &PairStiffness) -> [f64; 10] {
        let t = |s: &ToothStiffness| [s.bending, s.shear, s.axial, s.fillet];
        let (a, b) = (t(&p.pinion), t(&p.gear));
        [
            p.hertz, a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], p.total,
        ]
    }

    #[test]
    fn every_component_scales_linearly_with_face_width_and_youngs_modulus() {
        let base = paper();
        let wide = scaled(|b| b.face_width *= 2.5);
        let stiff = scaled(|b| b.youngs_modulus *= 3.0);
        let path = base.mesh.contact_ratio * base.mesh.base_pitch;
        for j in 0..=10 {
            let s = path * j as f64 / 10.0;
            let k0 = all_components(&base.pair_at(s));
            for (model, factor) in [(&wide, 2.5), (&stiff, 3.0)] {
                let k1 = all_components(&model.pair_at(s));
                for i in 0..10 {
                    assert!(rel(k1[i], factor * k0[i]) < 1e-12, "s = {s}, component {i}");
                }
            }
        }
        let (t0, t1) = (base.tvms(64), wide.tvms(64));
        assert!(rel(t1.mean, 2.5 * t0.mean) < 1e-12);
        for (a, b) in t0.k_total.iter().zip(&t1.k_total) {
            assert!(rel(*b, 2.5 * a) < 1e-12);
        }
    }

    /// The pinion's k_b falls monotonically as the load climbs from near its root to its tip, and
    /// the gear's rises as its load descends; the end values agree with the independent
    /// quadrature above.
    #[test]
    fn bending_stiffness_is_lowest_with_load_at_tip_and_highest_near_root() {
        let m = paper();
        let path = m.mesh.contact_ratio * m.mesh.base_pitch;
        let n = 200;
        // Along the path the pinion's load point climbs from near its root to its tip, the gear's
        // goes from its tip down towards its root.
        let kb: Vec<(f64, f64)> = (0..=n)
            .map(|j| {
                let p = m.pair_at(path * j as f64 / n as f64);
                (p.pinion.bending, p.gear.bending)
            })
            .collect();
        for w in kb.windows(2) {
            assert!(w[1].0 < w[0].0, "pinion k_b must fall as the load climbs");
            assert!(w[1].1 > w[0].1, "gear k_b must rise as the load descends");
        }
        let t = &m.pinion;
        let el = t.youngs_modulus * t.face_width;
        for (s, k) in [(path, kb[n].0), (0.0, kb[0].0)] {
            let roll = (m.mesh.start_of_contact + s) / t.base_radius;
            let want = el / independent_compliance(t, 2.5e-3, 1.25, roll)[0];
            assert!(rel(k, want) < 1e-5, "{k} vs {want}");
        }
    }

    #[test]
    fn double_tooth_stiffness_is_sum_of_both_pairs_at_same_instants() {
        let m = paper();
        let t = m.tvms(500);
        let pb = m.mesh.base_pitch;
        let d = m.mesh.contact_ratio - 1.0;
        assert_eq!(t.switch_fractions, [d, 1.0]);
        for (i, &u) in t.mesh_fraction.iter().enumerate() {
            let first = m.pair_at(u * pb).total;
            assert_eq!(t.pairs[0].k[i], first);
            assert!(t.pairs[0].in_contact[i]);
            if u < d {
                let second = m.pair_at((1.0 + u) * pb).total;
                assert!(t.pairs[1].in_contact[i]);
                assert!(rel(t.k_total[i], first + second) < 1e-15);
                assert!(t.k_total[i] > 1.5 * first.min(second));
            } else {
                assert!(!t.pairs[1].in_contact[i]);
                assert_eq!(t.pairs[1].k[i], 0.0);
                assert_eq!(t.k_total[i], first);
            }
        }
        // The means agree with the sampled curve (midpoint rule over 500 samples).
        let avg = t.k_total.iter().sum::<f64>() / t.k_total.len() as f64;
        assert!(rel(avg, t.mean) < 2e-3, "{avg} vs {}", t.mean);
    }

    /// ISO 6336-1 (method B, simplified): single-pair stiffness c' ≈ 14 N/(mm·µm) per mm of face
    /// width for solid steel spur gears, mesh stiffness c_γα = c'·(0.75·ε_α + 0.25).
    /// For b = 20 mm: c' = 2.8e8 N/m, c_γ = 2.8e8·(0.75·1.66768 + 0.25) = 4.2021e8 N/m.
    #[test]
    fn mean_stiffness_is_of_the_order_of_iso_6336_simplified_mesh_stiffness() {
        let m = paper();
        let t = m.tvms(200);
        let c_single = 14.0 * 1e3 * 1e6 * 0.020; // N/(mm·µm) → N/m² per m, times b [m]
        let c_gamma = c_single * (0.75 * t.contact_ratio + 0.25);
        assert!(rel(c_gamma, 4.2021e8) < 1e-4);
        let ratio = t.mean / c_gamma;
        // This build gives a mean of 3.9945e8 N/m, ratio 0.951. (The straight-sided root
        // section before the generated fillet gave 3.3924e8, ratio 0.807; the change, +17.7 %, is
        // the root model's alone: README and docs/model.md.)
        assert!(rel(t.mean, 3.994_466_7e8) < 1e-6, "{}", t.mean);
        assert!((0.5..2.0).contains(&ratio), "ratio {ratio}");
        // The single-pair stiffness is also of the order of c'.
        assert!((0.5..2.0).contains(&(t.single_tooth_mean / c_single)));
    }

    #[test]
    fn table_model_reproduces_the_curve_and_its_switches() {
        let m = paper();
        let table = m.stiffness_model(200).unwrap();
        let d = m.mesh.contact_ratio - 1.0;
        let s = table.segment_at(0.3);
        assert_eq!((s.start, s.end), (0.0, d));
        let s = table.next_segment(&s);
        assert_eq!((s.start, s.end), (d, 1.0));
        // One-sided limits at the switch: double-tooth value from the left, single from the right.
        let left = table.stiffness_in(d, &table.segment_at(0.0));
        let right = table.stiffness_in(d, &s);
        assert!(
            rel(
                left,
                m.pair_at(d * m.mesh.base_pitch).total
                    + m.pair_at((1.0 + d) * m.mesh.base_pitch).total
            ) < 1e-6
        );
        assert!(rel(right, m.pair_at(d * m.mesh.base_pitch).total) < 1e-9);
        for j in 0..997 {
            let u = (j as f64 + 0.31) / 997.0;
            assert!(rel(table.stiffness(u), m.stiffness(u)) < 1e-5, "u = {u}");
        }
        assert!(rel(table.mean(), m.tvms(10).mean) < 1e-5);
        assert_eq!(table.name(), "table");
        assert!(!table.is_piecewise_constant());
    }

    #[test]
    fn bad_inputs_are_rejected_with_the_key() {
        let err = |f: &dyn Fn(&mut EnergyInput)| {
            let mut inp = paper_input();
            f(&mut inp);
            EnergyModel::new(inp).unwrap_err()
        };
        // Undercut (z = 12 at 20° needs x ≥ 1 − 12·sin²20°/2 = 0.29813) is no error: the pair
        // computes, on a shorter path of contact.
        let mut small = paper_input();
        small.pinion.teeth = 12;
        let m = EnergyModel::new(small).unwrap();
        let u = m.pinion.profile.undercut.unwrap();
        assert!((u.minimum_profile_shift - 0.298_133_329_4).abs() < 2e-4);
        assert!(m.mesh.contact_ratio < m.mesh.tip_contact_ratio);
        // A cutter radius that does not fit, and one below zero.
        let e = err(&|i| i.gear.cutter_tip_radius_coefficient = 0.5);
        assert!(
            matches!(e, EnergyError::CutterTipRadius { gear: "gear", maximum, .. } if (maximum - 0.4719).abs() < 1e-4),
            "{e}"
        );
        assert!(e
            .to_string()
            .contains("gear.cutter_tip_radius_coefficient = 0.5"));
        // A tooth cut through by its undercut.
        let e = err(&|i| {
            i.pinion.teeth = 8;
            i.pinion.profile_shift = -1.2;
            i.pinion.bore_diameter = 0.005;
        });
        assert!(
            matches!(e, EnergyError::TooThin { gear: "pinion", .. }),
            "{e}"
        );
        assert!(e.to_string().contains("pinion.profile_shift = -1.2"));
        // A mating tip deeper than the cutter's straight flank (h_a = 1.2 > 1.25 − 0.38·(1 − sin α)
        // = 1.0) meets the fillet of a tooth without undercut.
        let e = err(&|i| i.addendum_coefficient = 1.2);
        assert!(matches!(e, EnergyError::Interference { .. }), "{e}");
        // x = 0.5 is fine for z = 12 (s_a = 0.285 m); x = 0.8 leaves s_a = 0.0196 m < 0.2 m.
        let mut ok = paper_input();
        ok.pinion.teeth = 12;
        ok.pinion.profile_shift = 0.5;
        assert!(EnergyModel::new(ok).is_ok());
        let e = err(&|i| {
            i.pinion.teeth = 12;
            i.pinion.profile_shift = 0.8
        });
        assert!(
            matches!(e, EnergyError::PointedTooth { gear: "pinion", tip_thickness, .. } if rel(tip_thickness, 0.019_563_843_82 * 2.5e-3) < 1e-8),
            "{e}"
        );
        // Root diameter of the pinion is 51.25 mm.
        let e = err(&|i| i.pinion.bore_diameter = 0.052);
        assert!(
            matches!(e, EnergyError::BoreTooLarge { gear: "pinion", .. }),
            "{e}"
        );
        assert!(e.to_string().contains("pinion.bore_diameter"));
        for (f, key) in [
            (
                &(|i: &mut EnergyInput| i.gear.face_width = f64::NAN) as &dyn Fn(&mut EnergyInput),
                "gear.face_width",
            ),
            (
                &|i: &mut EnergyInput| i.pinion.face_width = -0.02,
                "pinion.face_width",
            ),
            (
                &|i: &mut EnergyInput| i.gear.youngs_modulus = 0.0,
                "gear.youngs_modulus",
            ),
            (
                &|i: &mut EnergyInput| i.pinion.poissons_ratio = 0.5,
                "pinion.poissons_ratio",
            ),
            (
                &|i: &mut EnergyInput| i.gear.bore_diameter = 0.0,
                "gear.bore_diameter",
            ),
            (
                &|i: &mut EnergyInput| i.pinion.profile_shift = f64::INFINITY,
                "pinion.profile_shift",
            ),
            (
                &|i: &mut EnergyInput| i.module = f64::NAN,
                "geometry.module",
            ),
            (
                &|i: &mut EnergyInput| i.pressure_angle = 0.0,
                "geometry.pressure_angle_deg",
            ),
            (
                &|i: &mut EnergyInput| i.dedendum_coefficient = 0.9,
                "geometry.dedendum_coefficient",
            ),
            (
                &|i: &mut EnergyInput| i.pinion.cutter_tip_radius_coefficient = -0.1,
                "pinion.cutter_tip_radius_coefficient",
            ),
        ] {
            let e = err(f);
            assert!(
                matches!(&e, EnergyError::OutOfRange { key: k, .. } if k == key),
                "{key}: {e}"
            );
            assert!(e.to_string().contains(key));
        }
        // A short addendum gives ε < 1.
        let e = err(&|i| i.addendum_coefficient = 0.3);
        assert!(
            matches!(e, EnergyError::ContactRatio(eps) if eps < 1.0),
            "{e}"
        );
    }
}
