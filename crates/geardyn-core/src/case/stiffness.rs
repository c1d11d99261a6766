//! The mesh of one gear pair, shared by both formats: involute geometry, the stiffness model
//! of `[mesh]` / `[meshes.NAME]` (rectangular, constant, energy, fourier, table) and the
//! potential-energy model built from the two gears' blanks.
//!
//! [`PairKeys`] says where the keys live: the pair format reads the stiffness keys from
//! `[mesh]`, ε from `[geometry]` and the blanks from `[pinion]`, `[gear]`; the drivetrain format
//! reads them from `[meshes.NAME]` and the driver's and driven gear's `[gears.NAME]`.

use super::error::CaseError;
use super::resolve::{full, not_allowed, num, show, sig, what, Resolver};
use crate::geometry::{GeometryError, PairGeometry};
use crate::mesh::EnergyInput;
use crate::mesh::{fourier_fit, EnergyError, EnergyModel, GearBlank, StiffnessModel};
use std::path::{Path, PathBuf};
use toml::Value;

/// Points per smooth segment of the table the energy model is resolved to for the integrator
/// (linear interpolation between them; the curve's relative interpolation error is < 1e-6).
pub const ENERGY_TABLE_POINTS: usize = 256;

/// Where the keys of one pair's mesh are.
pub(super) struct PairKeys<'s> {
    /// Section of the stiffness keys (`mesh`, `meshes.m1`).
    pub mesh: &'s str,
    /// Section of `contact_ratio` (`geometry`, `meshes.m1`).
    pub ratio: &'s str,
    /// Section of the tooth-form coefficients (`geometry`, the driver's `gears.a`).
    pub tooth: &'s str,
    /// Sections of the driver's and the driven gear's blank (`pinion`, `gear` / `gears.a`, …).
    pub blanks: [&'s str; 2],
    /// Prefix of tooth-geometry messages ("" for the pair).
    pub context: String,
}

impl PairKeys<'_> {
    /// The pair-format pair.
    pub(super) fn pair() -> PairKeys<'static> {
        PairKeys {
            mesh: "mesh",
            ratio: "geometry",
            tooth: "geometry",
            blanks: ["pinion", "gear"],
            context: String::new(),
        }
    }

    fn model_key(&self) -> String {
        full(self.mesh, "model")
    }

    /// A key of the energy model's messages (`pinion.profile_shift`, `geometry.module`) as the
    /// key of this case.
    fn case_key(&self, key: &str) -> String {
        key.split(" + ")
            .map(|k| {
                let (prefix, rest) = k.split_once('.').unwrap_or(("", k));
                match prefix {
                    "pinion" => full(self.blanks[0], rest),
                    "gear" => full(self.blanks[1], rest),
                    "geometry" => full(self.tooth, rest),
                    _ => k.to_string(),
                }
            })
            .collect::<Vec<_>>()
            .join(" + ")
    }
}

/// The stiffness model name and, for a Fourier series fitted to a model, the fitted model.
pub(super) fn model_choice(
    r: &mut Resolver<'_>,
    section: &str,
) -> Result<(&'static str, Option<&'static str>), CaseError> {
    let model = r.choice(section, "model")?;
    let fit = if model == "fourier" && r.raw(section, "fourier_fit_harmonics").is_some() {
        Some(r.choice(section, "fourier_fit_model")?)
    } else {
        None
    };
    Ok((model, fit))
}

/// Whether the model (or the model a series is fitted to) is the potential-energy model.
pub(super) fn uses_energy(model: &str, fit: Option<&str>) -> bool {
    model == "energy" || fit == Some("energy")
}

/// The involute geometry of the pair: ε from the energy model, an override, or the involute.
#[allow(clippy::too_many_arguments)]
pub(super) fn pair_geometry(
    r: &mut Resolver<'_>,
    keys: &PairKeys<'_>,
    model: &str,
    energy: Option<&EnergyModel>,
    teeth: [u32; 2],
    module: f64,
    alpha_deg: f64,
    addendum: f64,
) -> Result<PairGeometry, CaseError> {
    let rectangular = model == "rectangular";
    let rect_rule = format!(
        "with {} = \"rectangular\" (one or two tooth pairs in contact)",
        keys.model_key()
    );
    let ratio_override = match energy {
        // The energy model's contact ratio includes the profile shifts and the operating centre
        // distance; it is the one the dynamics uses (switch positions and derived quantities).
        Some(e) => Some(e.mesh.contact_ratio),
        None => {
            let given = r.real(keys.ratio, "contact_ratio").map_err(|e| match e {
                CaseError::NotAllowed { key, value, rule } if rectangular => {
                    CaseError::NotAllowed {
                        key,
                        value,
                        rule: format!("{rule} {rect_rule}"),
                    }
                }
                e => e,
            })?;
            if let Some(v) = given.filter(|&v| rectangular && v >= 2.0) {
                return Err(not_allowed(
                    keys.ratio,
                    "contact_ratio",
                    r.shown(keys.ratio, "contact_ratio", v),
                    format!(
                        "{} must satisfy 1 ≤ value < 2 {rect_rule}",
                        what(keys.ratio, "contact_ratio")
                    ),
                ));
            }
            given
        }
    };
    let shown = r.shown(keys.tooth, "addendum_coefficient", addendum);
    let geometry = PairGeometry::new(
        teeth[0],
        teeth[1],
        module,
        alpha_deg.to_radians(),
        addendum,
        ratio_override,
    )
    .map_err(|e| geometry_error(e, shown, keys))?;
    // Profile-shifted gears mesh at the operating pressure angle and centre distance: the line
    // of action of the equations of motion turns with them.
    let geometry = match energy {
        Some(e) => geometry.with_operating_mesh(
            e.mesh.operating_pressure_angle,
            e.mesh.operating_centre_distance,
        ),
        None => geometry,
    };
    if rectangular && geometry.contact_ratio >= 2.0 {
        // Only reachable without an override (the override is range-checked above).
        return Err(not_allowed(
            keys.tooth,
            "addendum_coefficient",
            r.shown(keys.tooth, "addendum_coefficient", addendum),
            format!(
                "it gives an involute contact ratio ε = {:.6} ≥ 2, and {} = \"rectangular\" needs 1 ≤ ε < 2; lower {} or set {}",
                geometry.contact_ratio,
                keys.model_key(),
                full(keys.tooth, "addendum_coefficient"),
                full(keys.ratio, "contact_ratio"),
            ),
        ));
    }
    if energy.is_none() {
        r.record(
            keys.ratio,
            "contact_ratio",
            Value::Float(geometry.contact_ratio),
        );
    }
    Ok(geometry)
}

/// Maps a geometry inconsistency to the key the user should change.
fn geometry_error(e: GeometryError, addendum: String, keys: &PairKeys<'_>) -> CaseError {
    let add = full(keys.tooth, "addendum_coefficient");
    match e {
        GeometryError::TipInsideBase { gear, tip_radius, base_radius } => not_allowed(
            keys.tooth,
            "addendum_coefficient",
            addendum,
            format!(
                "the {gear} tip circle (radius {} m) must clear its base circle (radius {} m); raise {add} or lower {}",
                sig(tip_radius),
                sig(base_radius),
                full(keys.tooth, "pressure_angle_deg"),
            ),
        ),
        GeometryError::ContactRatioBelowOne(eps) => not_allowed(
            keys.tooth,
            "addendum_coefficient",
            addendum,
            format!(
                "it gives an involute contact ratio ε = {eps:.6} < 1 (the pair would lose contact between tooth pairs); raise {add} or set {} (1 ≤ value < 2)",
                full(keys.ratio, "contact_ratio"),
            ),
        ),
    }
}

/// The tooth geometry and material of one gear for the energy model.
fn blank(r: &mut Resolver<'_>, section: &str, teeth: u32) -> Result<GearBlank, CaseError> {
    Ok(GearBlank {
        teeth,
        face_width: r.real_req(section, "face_width")?,
        youngs_modulus: r.real_def(section, "youngs_modulus")?,
        poissons_ratio: r.real_def(section, "poissons_ratio")?,
        bore_diameter: r.real_req(section, "bore_diameter")?,
        profile_shift: r.real_def(section, "profile_shift")?,
        cutter_tip_radius_coefficient: r.real_def(section, "cutter_tip_radius_coefficient")?,
    })
}

/// Builds the potential-energy model from the two blanks and the tooth-form coefficients.
pub(super) fn energy_model(
    r: &mut Resolver<'_>,
    keys: &PairKeys<'_>,
    teeth: [u32; 2],
    module: f64,
    alpha_deg: f64,
    addendum: f64,
) -> Result<EnergyModel, CaseError> {
    let pinion = blank(r, keys.blanks[0], teeth[0])?;
    let gear = blank(r, keys.blanks[1], teeth[1])?;
    let dedendum = r.real_def(keys.tooth, "dedendum_coefficient")?;
    if dedendum < addendum {
        return Err(not_allowed(
            keys.tooth,
            "dedendum_coefficient",
            r.shown(keys.tooth, "dedendum_coefficient", dedendum),
            format!(
                "the dedendum coefficient h_f [-] must be ≥ {} = {} (the mating tip must clear the root)",
                full(keys.tooth, "addendum_coefficient"),
                num(addendum)
            ),
        ));
    }
    let input = EnergyInput {
        pinion,
        gear,
        module,
        pressure_angle: alpha_deg.to_radians(),
        addendum_coefficient: addendum,
        dedendum_coefficient: dedendum,
    };
    let model = EnergyModel::new(input).map_err(|error| energy_error(keys, error))?;
    for (i, name) in ["pinion", "gear"].into_iter().enumerate() {
        if let Some(message) = undercut_warning(&model, i) {
            let key = keys.case_key(&format!("{name}.profile_shift"));
            let shown = r.shown(
                keys.blanks[i],
                "profile_shift",
                model.input.blank(i).profile_shift,
            );
            let cutter = keys.case_key(&format!("{name}.cutter_tip_radius_coefficient"));
            r.warn(
                key.clone(),
                shown.clone(),
                format!(
                    "{}{key} = {shown} {message} (with {cutter} = {})",
                    keys.context,
                    num(model.input.blank(i).cutter_tip_radius_coefficient)
                ),
            );
        }
    }
    Ok(model)
}

/// The case error of an energy-model error: the key it names, as a key of this case.
pub(super) fn energy_error(keys: &PairKeys<'_>, error: EnergyError) -> CaseError {
    let key = match &error {
        EnergyError::OutOfRange { key, .. } => key.clone(),
        EnergyError::CutterTipRadius { gear, .. } => {
            format!("{gear}.cutter_tip_radius_coefficient")
        }
        EnergyError::TooThin { gear, .. }
        | EnergyError::PointedTooth { gear, .. }
        | EnergyError::Interference { gear, .. } => format!("{gear}.profile_shift"),
        EnergyError::BoreTooLarge { gear, .. } => format!("{gear}.bore_diameter"),
        EnergyError::ContactRatio(_) => "geometry.addendum_coefficient".to_string(),
    };
    CaseError::Tooth {
        key: keys.case_key(&key),
        context: keys.context.clone(),
        error,
    }
}

/// `fourier_fit_harmonics` harmonics of `section` fitted to `base` (the `target` model).
pub(super) fn fit_series(
    r: &mut Resolver<'_>,
    section: &str,
    base: &StiffnessModel,
    target: &str,
) -> Result<StiffnessModel, CaseError> {
    let n = r.integer_req(section, "fourier_fit_harmonics")?;
    fourier_fit(base, n as usize).map_err(|e| {
        not_allowed(
            section,
            "fourier_fit_harmonics",
            n.to_string(),
            format!("{n} harmonics of the \"{target}\" stiffness: {e}"),
        )
    })
}

/// "undercuts the 17-tooth pinion …": the size of gear `i`'s undercut and what it does to the
/// contact ratio; `None` without undercut.
fn undercut_warning(model: &EnergyModel, i: usize) -> Option<String> {
    let (name, tooth) = [("pinion", &model.pinion), ("gear", &model.gear)][i];
    let u = tooth.profile.undercut?;
    let mesh = &model.mesh;
    let mm = |v: f64| format!("{:.4} mm", v * 1e3);
    let lost = format!(
        "undercuts the {}-tooth {name} (no undercut from x_min = {:.4}): the cutter's tip fillet removes the involute between the base circle (r_b = {}) and the form radius r_F = {}, a lost involute height of {:.2} µm ({} of roll length)",
        tooth.teeth,
        u.minimum_profile_shift,
        mm(tooth.base_radius),
        mm(tooth.profile.form_radius),
        u.lost_height * 1e6,
        mm(tooth.profile.form_roll_length),
    );
    let change = mesh.contact_ratio - mesh.tip_contact_ratio;
    let effect = if change < 0.0 {
        format!(
            "; the mating tip would reach below r_F, so contact starts at r_F: the contact ratio drops from {:.4} to {:.4} ({change:+.4})",
            mesh.tip_contact_ratio, mesh.contact_ratio
        )
    } else {
        format!(
            "; the mating tip meets the flank above r_F, so the contact ratio is unchanged (ε = {:.4})",
            mesh.contact_ratio
        )
    };
    Some(lost + &effect)
}

/// The stiffness model `model` of the mesh keys in `keys.mesh`; with the energy model, the
/// local faults of the two gears (`keys.blanks`) over their period.
pub(super) fn stiffness_model(
    r: &mut Resolver<'_>,
    keys: &PairKeys<'_>,
    model: &str,
    fit: Option<&str>,
    geometry: &PairGeometry,
    energy: Option<&EnergyModel>,
) -> Result<StiffnessModel, CaseError> {
    let section = keys.mesh;
    let rect = |r: &mut Resolver<'_>| -> Result<StiffnessModel, CaseError> {
        let single = r.real_def(section, "single_tooth_stiffness")?;
        let double = r.real_def(section, "double_tooth_stiffness")?;
        Ok(StiffnessModel::Rectangular {
            single,
            double,
            contact_ratio: geometry.contact_ratio,
        })
    };
    let energy_table = |e: &EnergyModel| {
        e.stiffness_model(ENERGY_TABLE_POINTS)
            .expect("the energy model of a valid pair tabulates to a valid table")
    };
    Ok(match model {
        "rectangular" => rect(r)?,
        "constant" => {
            let mean = rect(r)?.mean();
            let k = r.real_or(section, "stiffness", mean)?;
            StiffnessModel::Constant { stiffness: k }
        }
        "energy" => {
            rect(r)?; // the paper's wave is recorded (read by every model, used by some)
            let e = energy.expect("energy model resolved");
            let read = super::fault::mesh_faults(r, keys, e)?;
            e.faulty_stiffness_model(&read.faults, ENERGY_TABLE_POINTS)
                .map_err(|err| read.error(r, keys, err))?
        }
        "table" => {
            rect(r)?;
            table_model(r, section)?
        }
        _ => match fit {
            Some(target) => {
                let wave = rect(r)?;
                if target == "energy" {
                    super::fault::reject_in_fit(r, keys)?;
                }
                let base = match target {
                    "energy" => energy_table(energy.expect("energy model resolved")),
                    _ => wave,
                };
                fit_series(r, section, &base, target)?
            }
            None => {
                let mean = rect(r)?.mean();
                fourier_series(r, section, mean)?
            }
        },
    })
}

/// The tooth pairs of a mesh (`None`: one combined spring): an energy-model mesh with
/// `tooth_pairs = true` or a gear with tip relief or pitch deviations (super::pairs). Another
/// model refuses the error keys, which it would ignore.
pub(super) fn tooth_pairs(
    r: &mut Resolver<'_>,
    keys: &PairKeys<'_>,
    model: &str,
    energy: Option<&EnergyModel>,
) -> Result<Option<std::sync::Arc<crate::mesh::ToothPairs>>, CaseError> {
    if let ("energy", Some(e)) = (model, energy) {
        let faults = super::fault::mesh_faults(r, keys, e)?;
        return super::pairs::tooth_pairs(r, keys, e, &faults.faults);
    }
    for section in keys.blanks {
        for key in super::pairs::ERROR_KEYS {
            if let Some(raw) = r.raw(section, key) {
                return Err(not_allowed(
                    section,
                    key,
                    show(raw),
                    format!(
                        "{}manufacturing errors need the tooth-pair contact of {} = \"energy\" (a Fourier series fitted to it covers one mesh cycle); this mesh has \"{model}\"",
                        keys.context,
                        keys.model_key()
                    ),
                ));
            }
        }
    }
    Ok(None)
}

/// A Fourier series given by its mean, amplitudes and phases.
fn fourier_series(
    r: &mut Resolver<'_>,
    section: &str,
    default_mean: f64,
) -> Result<StiffnessModel, CaseError> {
    let mean = r.real_or(section, "fourier_mean", default_mean)?;
    let amplitudes = r
        .real_array(section, "fourier_amplitudes")?
        .unwrap_or_default();
    let phases = match r.real_array(section, "fourier_phases_deg")? {
        Some(p) if p.len() != amplitudes.len() => {
            return Err(not_allowed(
                section,
                "fourier_phases_deg",
                show(r.raw(section, "fourier_phases_deg").unwrap()),
                format!(
                    "it has {} phases and {} has {} amplitudes; give one phase per amplitude (or leave it out for all zero)",
                    p.len(),
                    full(section, "fourier_amplitudes"),
                    amplitudes.len()
                ),
            ))
        }
        Some(p) => p,
        None => vec![0.0; amplitudes.len()],
    };
    r.record_array(section, "fourier_amplitudes", &amplitudes);
    r.record_array(section, "fourier_phases_deg", &phases);
    let harmonics = amplitudes
        .iter()
        .zip(&phases)
        .map(|(&a, &p)| (a, p.to_radians()))
        .collect();
    StiffnessModel::fourier(mean, harmonics).map_err(|e| {
        let shown = r
            .raw(section, "fourier_amplitudes")
            .map_or_else(|| "[]".to_string(), show);
        not_allowed(
            section,
            "fourier_amplitudes",
            shown,
            format!(
                "with {} = {}: {e}",
                full(section, "fourier_mean"),
                num(mean)
            ),
        )
    })
}

/// A file named by `section.key`, relative to the case file; its path and text.
pub(super) fn read_file(
    r: &Resolver<'_>,
    section: &str,
    key: &str,
    missing: &str,
) -> Result<(PathBuf, String), CaseError> {
    let Some(name) = r.string(section, key)? else {
        return Err(CaseError::Missing {
            key: full(section, key),
            expected: missing.to_string(),
        });
    };
    let path = if Path::new(name).is_absolute() {
        PathBuf::from(name)
    } else {
        r.base_dir.join(name)
    };
    let text = std::fs::read_to_string(&path).map_err(|e| {
        not_allowed(
            section,
            key,
            show(&Value::String(name.to_string())),
            format!("cannot read {}: {e}", path.display()),
        )
    })?;
    Ok((path, text))
}

/// `table_file`: a CSV `mesh_fraction,stiffness` over one mesh cycle, with the switches of
/// `table_switches`.
///
/// Rules: a header line `mesh_fraction,stiffness`; `#` starts a comment; blank lines are
/// skipped; mesh fractions finite, strictly increasing, in [0, 1]; stiffnesses finite and > 0.
/// A last row at mesh fraction 1 closes the period: without a switch declared at 0 (or 1) its
/// stiffness must equal the first row's (the table is periodic, k(1) = k(0)); with one it is the
/// left limit of the last piece.
fn table_model(r: &mut Resolver<'_>, section: &str) -> Result<StiffnessModel, CaseError> {
    let missing = format!(
        "with {} = \"table\": the path of a CSV file with columns mesh_fraction,stiffness (relative to the case file)",
        full(section, "model")
    );
    let (path, text) = read_file(r, section, "table_file", &missing)?;
    let shown = show(r.raw(section, "table_file").expect("read above"));
    let bad = |rule: String| not_allowed(section, "table_file", shown.clone(), rule);
    let switches = r.real_array(section, "table_switches")?.unwrap_or_default();
    for &s in &switches {
        if !(0.0..=1.0).contains(&s) {
            return Err(not_allowed(
                section,
                "table_switches",
                show(r.raw(section, "table_switches").unwrap()),
                format!("switch {} is outside one mesh cycle; switches must be mesh fractions in [0, 1]", num(s)),
            ));
        }
    }
    let (u, k) = parse_table(&text, &path.display().to_string(), &switches).map_err(bad)?;
    let model = StiffnessModel::from_points(u, k, switches.clone()).map_err(|e| {
        bad(format!(
            "{} with {} = {switches:?}: {e}",
            path.display(),
            full(section, "table_switches")
        ))
    })?;
    let absolute = path.canonicalize().unwrap_or(path);
    r.record(
        section,
        "table_file",
        Value::String(absolute.display().to_string()),
    );
    r.record_array(section, "table_switches", &switches);
    Ok(model)
}

/// Rows of a stiffness CSV (see [`table_model`]); errors name the file and line.
fn parse_table(text: &str, file: &str, switches: &[f64]) -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut header = false;
    let (mut u, mut k, mut lines) = (Vec::new(), Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if !header {
            if cells != ["mesh_fraction", "stiffness"] {
                return Err(format!(
                    "{file} line {line_no}: the header is {line:?}; it must be mesh_fraction,stiffness"
                ));
            }
            header = true;
            continue;
        }
        let [a, b] = cells[..] else {
            return Err(format!("{file} line {line_no}: {line:?} has {} columns; it must have 2 (mesh_fraction,stiffness)", cells.len()));
        };
        let parse = |c: &str, what: &str| {
            c.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!("{file} line {line_no}: {what} = {c:?} is not a finite number")
                })
        };
        let (x, y) = (parse(a, "mesh_fraction")?, parse(b, "stiffness")?);
        if !(0.0..=1.0).contains(&x) || u.last().is_some_and(|&p| x <= p) {
            return Err(format!(
                "{file} line {line_no}: mesh_fraction = {a} is not allowed; mesh fractions must be strictly increasing and in [0, 1] (one mesh cycle; the table is periodic)"
            ));
        }
        if !(y > 0.0) {
            return Err(format!(
                "{file} line {line_no}: stiffness = {b} N/m is not allowed; it must be > 0"
            ));
        }
        u.push(x);
        k.push(y);
        lines.push(line_no);
    }
    if !header {
        return Err(format!(
            "{file} is empty; it needs the header mesh_fraction,stiffness and at least 2 rows"
        ));
    }
    if u.len() < 2 {
        return Err(format!(
            "{file} has {} rows; a stiffness table needs at least 2",
            u.len()
        ));
    }
    if u.last() == Some(&1.0) {
        let n = u.len() - 1;
        let switch_at_zero = switches.iter().any(|&s| s == 0.0 || s == 1.0);
        if switch_at_zero {
            u[n] = 1.0 - 1e-12;
        } else if u[0] != 0.0 || (k[n] - k[0]).abs() > 1e-9 * k[0].abs() {
            return Err(format!(
                "{file} line {}: the table is not periodic: stiffness {} N/m at mesh_fraction 1 differs from {} N/m at mesh_fraction {}; make them equal, or declare the jump with mesh.table_switches = [0.0, …]",
                lines[n], num(k[n]), num(k[0]), num(u[0])
            ));
        } else {
            u.pop();
            k.pop();
        }
    }
    Ok((u, k))
}
