//! The drivetrain format (the README's case-file table): `[system]`, `[gears.NAME]`, `[rotors.NAME]`,
//! `[shafts.NAME]`, `[meshes.NAME]`, `[motors.NAME]`, `[loads.NAME]` → a validated
//! [`Drivetrain`] with the nominal rotation of its driving body.
//!
//! Elements are read in file order (the first motor drives, the first mesh sets the output grid
//! unless `simulation.grid_mesh` names another). References (`on`, `driver`, `driven`,
//! `between`) are checked against the element names; senses and speed ratios come from
//! [`Kinematics::of`]. Choices this format makes where docs/drivetrain.md is silent:
//!
//! * `backlash` defaults to 0 (no clearance), as for the planetary meshes of §5;
//! * both gears of a mesh need the same module, pressure angle and addendum coefficient (and,
//!   with the energy model, dedendum coefficient): one involute pair;
//! * a `balanced` load must be the only load and every motor constant-torque: its torque is
//!   Σ T_M·ratio_motor/ratio_load (the paper's T2 = T1·R2/R1 through the train);
//! * `initial_speed_rpm` of an induction or dc motor is read only from rest (a static start runs
//!   at the operating point);
//! * the operating point of a static start balances the first motor against all loads.

use super::error::CaseError;
use super::pair::{body, phase};
use super::resolve::{self, full, not_allowed, num, rad_per_s, show, sig, Resolver};
use super::schema::Context;
use super::stiffness::{self, read_file, PairKeys};
use super::{Case, CaseFormat};
use crate::drivetrain::kinematics::{Kinematics, TopologyError};
use crate::drivetrain::{
    drive, Assembly, Bearing, BodyRef, Drivetrain, Gear, Load, LoadLaw, Mesh, MeshKind, Motor,
    MotorLaw, PlanetarySet, Ramp, Reference, Rotor, Shaft, StartKind,
};
use crate::dynamics::InitialState;
use crate::mesh::{EnergyInput, MeshForceLaw, MeshPhase};
use toml::Value;

/// The element tables, in the order [`Drivetrain`] lists them.
pub(super) const KINDS: &[&str] = &["gears", "rotors", "shafts", "meshes", "motors", "loads"];

/// The element names of a case, per kind, in file order.
pub(super) struct Names {
    kinds: Vec<(&'static str, Vec<String>)>,
    /// The gears of the planetary sets (`stage.sun`, …), numbered after `[gears]`.
    members: Vec<String>,
    /// The meshes of the planetary sets (`stage.sp1`, …), numbered after `[meshes]`.
    set_meshes: Vec<String>,
}

impl Names {
    pub(super) fn of(table: &toml::Table) -> Names {
        let kinds = KINDS
            .iter()
            .map(|&k| {
                let names = table
                    .get(k)
                    .and_then(Value::as_table)
                    .map(|t| t.keys().cloned().collect())
                    .unwrap_or_default();
                (k, names)
            })
            .collect();
        let sets: Vec<&String> = table
            .get("planetary")
            .and_then(Value::as_table)
            .map(|t| t.keys().collect())
            .unwrap_or_default();
        let members = sets
            .iter()
            .flat_map(|set| super::planetary::member_names(table, set))
            .collect();
        let set_meshes = sets
            .iter()
            .flat_map(|set| super::planetary::mesh_names(table, set))
            .collect();
        Names {
            kinds,
            members,
            set_meshes,
        }
    }

    /// The names of kind `kind` (`gears`).
    pub(super) fn of_kind(&self, kind: &str) -> &[String] {
        self.kinds
            .iter()
            .find(|(k, _)| *k == kind)
            .map_or(&[], |(_, v)| v.as_slice())
    }

    /// The kind and index of element `name`.
    fn find(&self, name: &str) -> Option<(&'static str, usize)> {
        let gears = self.of_kind("gears").len();
        self.kinds
            .iter()
            .find_map(|(k, v)| v.iter().position(|n| n == name).map(|i| (*k, i)))
            .or_else(|| {
                let i = self.members.iter().position(|n| n == name)?;
                Some(("gears", gears + i))
            })
            .or_else(|| {
                let i = self.set_meshes.iter().position(|n| n == name)?;
                Some(("meshes", self.of_kind("meshes").len() + i))
            })
    }

    /// "gears a, b; rotors m" for the kinds in `kinds`.
    fn listing(&self, kinds: &[&str]) -> String {
        let parts: Vec<String> = kinds
            .iter()
            .map(|&k| {
                let mut v: Vec<&str> = self.of_kind(k).iter().map(String::as_str).collect();
                if k == "gears" {
                    v.extend(self.members.iter().map(String::as_str));
                }
                if k == "meshes" {
                    v.extend(self.set_meshes.iter().map(String::as_str));
                }
                match v[..] {
                    [] => format!("no {k}"),
                    _ => format!("{k} {}", v.join(", ")),
                }
            })
            .collect();
        parts.join("; ")
    }
}

/// What a reference must name.
#[derive(Clone, Copy)]
enum Want {
    Gear,
    Body,
    Mesh,
}

impl Want {
    fn kinds(self) -> &'static [&'static str] {
        match self {
            Want::Gear => &["gears"],
            Want::Body => &["gears", "rotors"],
            Want::Mesh => &["meshes"],
        }
    }
    fn what(self) -> &'static str {
        match self {
            Want::Gear => "a gear",
            Want::Body => "a body (a gear or a rotor)",
            Want::Mesh => "a mesh",
        }
    }
}

/// Resolves `value` of `section.key` to an element of kind `want`: its kind and index.
fn lookup(
    names: &Names,
    section: &str,
    key: &str,
    value: &str,
    want: Want,
) -> Result<(&'static str, usize), CaseError> {
    let found = names.find(value);
    match found {
        Some((kind, i)) if want.kinds().contains(&kind) => Ok((kind, i)),
        _ => {
            let named = match found {
                Some((kind, _)) => format!("it names [{kind}.{value}]"),
                None => "it names no element".to_string(),
            };
            Err(not_allowed(
                section,
                key,
                show(&Value::String(value.to_string())),
                format!(
                    "{named}; it must name {} of this case: {}",
                    want.what(),
                    names.listing(want.kinds())
                ),
            ))
        }
    }
}

/// The body of a reference found by [`lookup`].
fn body_of((kind, i): (&str, usize)) -> BodyRef {
    match kind {
        "gears" => BodyRef::Gear(i),
        _ => BodyRef::Rotor(i),
    }
}

/// A required reference `section.key`; records it.
fn reference(
    r: &mut Resolver<'_>,
    names: &Names,
    section: &str,
    key: &str,
    want: Want,
) -> Result<usize, CaseError> {
    let value = r
        .string(section, key)?
        .ok_or_else(|| Resolver::missing(section, key))?;
    let (_, i) = lookup(names, section, key, value, want)?;
    r.record(section, key, Value::String(value.to_string()));
    Ok(i)
}

/// A required body reference `section.key`; records it.
fn body_reference(
    r: &mut Resolver<'_>,
    names: &Names,
    section: &str,
    key: &str,
) -> Result<BodyRef, CaseError> {
    let value = r
        .string(section, key)?
        .ok_or_else(|| Resolver::missing(section, key))?;
    let found = lookup(names, section, key, value, Want::Body)?;
    r.record(section, key, Value::String(value.to_string()));
    Ok(body_of(found))
}

/// The `model` name of a motor law.
fn motor_model(law: &MotorLaw) -> &'static str {
    match law {
        MotorLaw::ConstantTorque { .. } => "constant_torque",
        MotorLaw::ConstantSpeed { .. } => "constant_speed",
        MotorLaw::Induction { .. } => "induction",
        MotorLaw::Dc { .. } => "dc",
        MotorLaw::Pi { .. } => "pi",
    }
}

/// What the resolver keeps of a gear besides its [`Gear`].
struct GearInfo {
    section: String,
    module: f64,
    alpha_deg: f64,
    addendum: f64,
    lateral: bool,
}

/// `[gears.NAME]`.
fn gear(r: &mut Resolver<'_>, name: &str) -> Result<(Gear, GearInfo), CaseError> {
    let s = format!("gears.{name}");
    let lateral = r.boolean(&s, "lateral")?;
    let c = Context {
        model: "",
        fit: false,
        energy: true, // checked once the meshes are known
        lateral,
    };
    r.check_unused(&s, &c, "")?;
    let teeth = r.integer_req(&s, "teeth")? as u32;
    let module = r.real_req(&s, "module")?;
    let alpha_deg = r.real_req(&s, "pressure_angle_deg")?;
    let addendum = r.real_def(&s, "addendum_coefficient")?;
    // As crate::geometry computes the radii of a pair.
    let pitch = 0.5 * module * teeth as f64;
    let base = pitch * alpha_deg.to_radians().cos();
    let b = body(r, &s, teeth, module, base)?;
    let bearing = if lateral {
        let k = r.real_req(&s, "bearing_stiffness")?;
        let c = r.real_req(&s, "bearing_damping")?;
        Some(Bearing {
            stiffness_x: r.real_or(&s, "bearing_stiffness_x", k)?,
            stiffness_y: r.real_or(&s, "bearing_stiffness_y", k)?,
            damping_x: r.real_or(&s, "bearing_damping_x", c)?,
            damping_y: r.real_or(&s, "bearing_damping_y", c)?,
        })
    } else {
        None
    };
    let gear = Gear {
        name: name.to_string(),
        teeth,
        mass: b.mass,
        inertia: b.inertia,
        eccentricity: b.eccentricity,
        eccentricity_phase: b.eccentricity_phase,
        runout: b.runout,
        runout_phase: b.runout_phase,
        base_radius: base,
        pitch_radius: pitch,
        bearing,
    };
    let info = GearInfo {
        section: s,
        module,
        alpha_deg,
        addendum,
        lateral,
    };
    Ok((gear, info))
}

/// Both gears of mesh `section` must agree on `key` (module, pressure angle, …).
fn same(
    r: &Resolver<'_>,
    section: &str,
    a: &GearInfo,
    b: &GearInfo,
    key: &str,
    va: f64,
    vb: f64,
) -> Result<(), CaseError> {
    if va == vb {
        return Ok(());
    }
    Err(not_allowed(
        &b.section,
        key,
        r.shown(&b.section, key, vb),
        format!(
            "{section} meshes {} with {}, and {} = {} differs from {} = {}; the two gears of a spur mesh need the same {}",
            a.section,
            b.section,
            full(&b.section, key),
            num(vb),
            full(&a.section, key),
            num(va),
            key.trim_end_matches("_deg").replace('_', " ")
        ),
    ))
}

/// `[meshes.NAME]`, with the potential-energy input when its stiffness uses it.
fn mesh(
    r: &mut Resolver<'_>,
    names: &Names,
    gears: &[Gear],
    info: &[GearInfo],
    name: &str,
) -> Result<(Mesh, Option<EnergyInput>), CaseError> {
    let s = format!("meshes.{name}");
    let a = reference(r, names, &s, "driver", Want::Gear)?;
    let b = reference(r, names, &s, "driven", Want::Gear)?;
    for (key, i) in [("driver", a), ("driven", b)] {
        if i >= info.len() {
            return Err(not_allowed(
                &s,
                key,
                show(r.raw(&s, key).expect("read above")),
                "it names a member of a planetary set; a set's members join the drivetrain through shafts, motors and loads, its meshes are its own".into(),
            ));
        }
    }
    if a == b {
        return Err(not_allowed(
            &s,
            "driven",
            show(r.raw(&s, "driven").expect("read above")),
            format!("it names the driver too; {s} must join two different gears"),
        ));
    }
    let (model, fit) = stiffness::model_choice(r, &s)?;
    let energy = stiffness::uses_energy(model, fit);
    let c = Context {
        model,
        fit: fit.is_some(),
        energy,
        lateral: true,
    };
    r.check_unused(&s, &c, &full(&s, "model"))?;
    let (ga, gb) = (&info[a], &info[b]);
    same(r, &s, ga, gb, "module", ga.module, gb.module)?;
    same(
        r,
        &s,
        ga,
        gb,
        "pressure_angle_deg",
        ga.alpha_deg,
        gb.alpha_deg,
    )?;
    same(
        r,
        &s,
        ga,
        gb,
        "addendum_coefficient",
        ga.addendum,
        gb.addendum,
    )?;
    if energy {
        let da = r.real_def(&ga.section, "dedendum_coefficient")?;
        let db = r.real_def(&gb.section, "dedendum_coefficient")?;
        same(r, &s, ga, gb, "dedendum_coefficient", da, db)?;
    }
    let keys = PairKeys {
        mesh: &s,
        ratio: &s,
        tooth: &ga.section,
        blanks: [&ga.section, &gb.section],
        context: format!(
            "in {s} (\"pinion\" is its driver {}, \"gear\" its driven {}): ",
            ga.section, gb.section
        ),
    };
    let teeth = [gears[a].teeth, gears[b].teeth];
    let (module, alpha, add) = (ga.module, ga.alpha_deg, ga.addendum);
    let em = if energy {
        Some(stiffness::energy_model(
            r, &keys, teeth, module, alpha, add,
        )?)
    } else {
        None
    };
    let geometry =
        stiffness::pair_geometry(r, &keys, model, em.as_ref(), teeth, module, alpha, add)?;
    let stiffness = stiffness::stiffness_model(r, &keys, model, fit, &geometry, em.as_ref())?;
    let pairs = stiffness::tooth_pairs(r, &keys, model, em.as_ref())?;
    let (ia, ib) = (gears[a].inertia, gears[b].inertia);
    let (ra, rb) = (gears[a].base_radius, gears[b].base_radius);
    let law = MeshForceLaw {
        backlash: r.real_def(&s, "backlash")?,
        damping_ratio: r.real_def(&s, "damping_ratio")?,
        equivalent_mass: ia * ib / (ib * ra * ra + ia * rb * rb),
    };
    let mesh = Mesh {
        name: name.to_string(),
        driver: a,
        driven: b,
        centre_line: r.real_def(&s, "centre_line_deg")?.to_radians(),
        geometry,
        stiffness,
        law,
        phase: phase(r, &s)?,
        phase_offset: r.real_def(&s, "phase_offset")?,
        kind: MeshKind::External,
        pairs,
        centre_distance_variation: false,
    };
    let runouts = [gears[a].runout, gears[b].runout];
    let cdv =
        super::pair::centre_distance_variation(r, &s, &mesh.geometry, mesh.law.backlash, runouts)?;
    let mesh = Mesh {
        centre_distance_variation: cdv,
        ..mesh
    };
    Ok((mesh, em.map(|e| e.input)))
}

/// `[shafts.NAME]`: two bodies and a stiffness given or from diameter, length, shear modulus.
fn shaft(r: &mut Resolver<'_>, names: &Names, name: &str) -> Result<Shaft, CaseError> {
    let s = format!("shafts.{name}");
    let between = r
        .strings(&s, "between")?
        .ok_or_else(|| Resolver::missing(&s, "between"))?;
    let [first, second] = between[..] else {
        return Err(not_allowed(
            &s,
            "between",
            show(r.raw(&s, "between").expect("read above")),
            format!(
                "it names {} bodies; a shaft joins exactly two, between = [\"A\", \"B\"]",
                between.len()
            ),
        ));
    };
    let a = body_of(lookup(names, &s, "between", first, Want::Body)?);
    let b = body_of(lookup(names, &s, "between", second, Want::Body)?);
    if a == b {
        return Err(not_allowed(
            &s,
            "between",
            show(r.raw(&s, "between").expect("read above")),
            "it names the same body twice; a shaft joins two different bodies".into(),
        ));
    }
    let pair = Value::Array(vec![first.into(), second.into()]);
    r.record(&s, "between", pair);
    let geometric = ["diameter", "length", "shear_modulus"];
    let given: Vec<&str> = geometric
        .into_iter()
        .filter(|k| r.raw(&s, k).is_some())
        .collect();
    let stiffness = match (r.raw(&s, "stiffness"), given.first()) {
        (Some(_), Some(k)) => {
            return Err(not_allowed(
                &s,
                k,
                show(r.raw(&s, k).expect("given")),
                format!(
                    "{s}.stiffness is given too; give either {s}.stiffness or diameter, length and shear_modulus"
                ),
            ))
        }
        (Some(_), None) => r.real_req(&s, "stiffness")?,
        (None, Some(_)) => {
            let d = r.real_req(&s, "diameter")?;
            let l = r.real_req(&s, "length")?;
            let g = r.real_req(&s, "shear_modulus")?;
            g * std::f64::consts::PI * d.powi(4) / (32.0 * l)
        }
        (None, None) => {
            return Err(CaseError::Missing {
                key: full(&s, "stiffness"),
                expected: "the torsional stiffness k_t [N·m/rad], a number that must satisfy value > 0 (or give diameter, length and shear_modulus)".into(),
            })
        }
    };
    Ok(Shaft {
        name: name.to_string(),
        a,
        b,
        stiffness,
        damping: r.real_def(&s, "damping")?,
    })
}

/// The torque law of motor section `s` of model `model`.
fn motor_law(r: &mut Resolver<'_>, s: &str, model: &str) -> Result<MotorLaw, CaseError> {
    let rpm = |r: &mut Resolver<'_>, key: &str| r.real_req(s, key).map(rad_per_s);
    Ok(match model {
        "constant_torque" => MotorLaw::ConstantTorque {
            torque: r.real_req(s, "torque")?,
        },
        "constant_speed" => MotorLaw::ConstantSpeed {
            speed: rpm(r, "speed_rpm")?,
        },
        "induction" => MotorLaw::Induction {
            synchronous_speed: rpm(r, "synchronous_speed_rpm")?,
            breakdown_torque: r.real_req(s, "breakdown_torque")?,
            breakdown_slip: r.real_req(s, "breakdown_slip")?,
        },
        "dc" => MotorLaw::Dc {
            stall_torque: r.real_req(s, "stall_torque")?,
            no_load_speed: rpm(r, "no_load_speed_rpm")?,
        },
        _ => MotorLaw::Pi {
            speed: rpm(r, "speed_rpm")?,
            kp: r.real_req(s, "kp")?,
            ki: r.real_req(s, "ki")?,
            torque_limit: r.real_req(s, "torque_limit")?,
        },
    })
}

/// A motor's or load's body (`on`) and `model`, its other keys checked against that model.
fn driven_element(
    r: &mut Resolver<'_>,
    names: &Names,
    s: &str,
) -> Result<(BodyRef, &'static str), CaseError> {
    let on = body_reference(r, names, s, "on")?;
    let model = r.choice(s, "model")?;
    let c = Context {
        model,
        fit: false,
        energy: false,
        lateral: false,
    };
    r.check_unused(s, &c, &full(s, "model"))?;
    Ok((on, model))
}

/// `[motors.NAME]`; `rest` when the run starts from standstill.
fn motor(r: &mut Resolver<'_>, names: &Names, name: &str, rest: bool) -> Result<Motor, CaseError> {
    let s = format!("motors.{name}");
    let (on, model) = driven_element(r, names, &s)?;
    let law = motor_law(r, &s, model)?;
    let ramp = match (r.real(&s, "ramp_to_rpm")?, r.real(&s, "ramp_time")?) {
        (None, None) => None,
        (Some(to), Some(time)) => {
            r.record(&s, "ramp_to_rpm", Value::Float(to));
            r.record(&s, "ramp_time", Value::Float(time));
            Some(Ramp {
                to_speed: rad_per_s(to),
                time,
            })
        }
        (Some(_), None) => return Err(Resolver::missing(&s, "ramp_time")),
        (None, Some(_)) => return Err(Resolver::missing(&s, "ramp_to_rpm")),
    };
    let initial = r.real(&s, "initial_speed_rpm")?;
    let initial_speed = match (model, initial) {
        ("constant_torque", None) => {
            return Err(CaseError::Missing {
                key: full(&s, "initial_speed_rpm"),
                expected: "the initial (nominal) speed [rpm] of a constant_torque motor, which has no speed of its own; a number that must satisfy value ≥ 0".into(),
            })
        }
        ("induction" | "dc", Some(_)) if !rest => {
            return Err(not_allowed(
                &s,
                "initial_speed_rpm",
                show(r.raw(&s, "initial_speed_rpm").expect("given")),
                format!(
                    "it applies only with simulation.initial_state = \"rest\"; a static start of a \"{model}\" motor runs at its operating point"
                ),
            ))
        }
        (_, v) => v,
    };
    if let Some(v) = initial_speed {
        r.record(&s, "initial_speed_rpm", Value::Float(v));
    }
    Ok(Motor {
        name: name.to_string(),
        on,
        law,
        ramp,
        initial_speed: initial_speed.map(rad_per_s),
    })
}

/// `[loads.NAME]` (a balanced load's torque is set once the ratios are known).
fn load(r: &mut Resolver<'_>, names: &Names, name: &str) -> Result<Load, CaseError> {
    let s = format!("loads.{name}");
    let (on, model) = driven_element(r, names, &s)?;
    let law = match model {
        "constant" => LoadLaw::Constant {
            torque: r.real_req(&s, "torque")?,
        },
        "quadratic" => LoadLaw::Quadratic {
            rated_torque: r.real_req(&s, "rated_torque")?,
            rated_speed: rad_per_s(r.real_req(&s, "rated_speed_rpm")?),
        },
        "table" => load_table(r, &s)?,
        _ => LoadLaw::Balanced { torque: f64::NAN },
    };
    Ok(Load {
        name: name.to_string(),
        on,
        law,
    })
}

/// `table_file` of a load: a CSV `speed_rpm,torque` with strictly increasing speeds.
fn load_table(r: &mut Resolver<'_>, s: &str) -> Result<LoadLaw, CaseError> {
    let missing = format!(
        "with {s}.model = \"table\": the path of a CSV file with columns speed_rpm,torque (relative to the case file)"
    );
    let (path, text) = read_file(r, s, "table_file", &missing)?;
    let shown = show(r.raw(s, "table_file").expect("read above"));
    let file = path.display().to_string();
    let bad = |rule: String| not_allowed(s, "table_file", shown.clone(), rule);
    let (mut speeds, mut torques) = (Vec::new(), Vec::new());
    let mut header = false;
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if !header {
            if cells != ["speed_rpm", "torque"] {
                return Err(bad(format!(
                    "{file} line {}: the header is {line:?}; it must be speed_rpm,torque",
                    i + 1
                )));
            }
            header = true;
            continue;
        }
        let parsed: Vec<f64> = cells.iter().filter_map(|c| c.parse().ok()).collect();
        let [w, t] = parsed[..] else {
            return Err(bad(format!(
                "{file} line {}: {line:?} is not two numbers speed_rpm,torque",
                i + 1
            )));
        };
        let w = rad_per_s(w);
        if !(w.is_finite() && t.is_finite()) || speeds.last().is_some_and(|&p| w <= p) {
            return Err(bad(format!(
                "{file} line {}: {line:?}: speeds must be finite and strictly increasing, torques finite",
                i + 1
            )));
        }
        speeds.push(w);
        torques.push(t);
    }
    if speeds.is_empty() {
        return Err(bad(format!(
            "{file} has no rows; it needs the header speed_rpm,torque and at least one row"
        )));
    }
    let absolute = path.canonicalize().unwrap_or(path);
    r.record(
        s,
        "table_file",
        Value::String(absolute.display().to_string()),
    );
    Ok(LoadLaw::Table { speeds, torques })
}

/// The elements of the case, read in file order.
fn elements(r: &mut Resolver<'_>, names: &Names, rest: bool) -> Result<Read, CaseError> {
    let mut gears = Vec::new();
    let mut info = Vec::new();
    for name in names.of_kind("gears") {
        let (g, i) = gear(r, name)?;
        gears.push(g);
        info.push(i);
    }
    let mut rotors = Vec::new();
    for name in names.of_kind("rotors") {
        let s = format!("rotors.{name}");
        rotors.push(Rotor {
            name: name.clone(),
            inertia: r.real_req(&s, "inertia")?,
        });
    }
    let mut meshes = Vec::new();
    let mut energy = Vec::new();
    let n_gears = gears.len();
    let n_meshes = names.of_kind("meshes").len();
    let (set_gears, set_meshes, planetary) = super::planetary::sets(r, n_gears, n_meshes)?;
    gears.extend(set_gears);
    for name in names.of_kind("meshes") {
        let (m, e) = mesh(r, names, &gears, &info, name)?;
        meshes.push(m);
        energy.push(e);
    }
    energy.extend(set_meshes.iter().map(|_| None));
    meshes.extend(set_meshes);
    // Energy-model keys of a gear that no energy mesh reads would be ignored.
    for (g, i) in info.iter().enumerate() {
        let used = meshes
            .iter()
            .zip(&energy)
            .any(|(m, e)| e.is_some() && (m.driver == g || m.driven == g));
        let c = Context {
            model: "",
            fit: false,
            energy: used,
            lateral: i.lateral,
        };
        r.check_unused(&i.section, &c, "")?;
    }
    let shafts = names
        .of_kind("shafts")
        .iter()
        .map(|n| shaft(r, names, n))
        .collect::<Result<_, _>>()?;
    let motors = names
        .of_kind("motors")
        .iter()
        .map(|n| motor(r, names, n, rest))
        .collect::<Result<_, _>>()?;
    let loads = names
        .of_kind("loads")
        .iter()
        .map(|n| load(r, names, n))
        .collect::<Result<_, _>>()?;
    Ok(Read {
        gears,
        rotors,
        shafts,
        meshes,
        energy,
        motors,
        loads,
        planetary,
    })
}

/// The elements as read.
struct Read {
    gears: Vec<Gear>,
    rotors: Vec<Rotor>,
    shafts: Vec<Shaft>,
    meshes: Vec<Mesh>,
    energy: Vec<Option<EnergyInput>>,
    motors: Vec<Motor>,
    loads: Vec<Load>,
    planetary: Vec<PlanetarySet>,
}

/// The kinematics, or the topology error as a case error naming the element.
fn kinematics(dt: &Drivetrain) -> Result<Kinematics, CaseError> {
    Kinematics::of(dt).map_err(|e| {
        let key = match &e {
            TopologyError::Contradiction { element, .. } => element.clone(),
            TopologyError::Disconnected { body, .. } => body.clone(),
        };
        CaseError::Drivetrain {
            key,
            message: e.to_string(),
        }
    })
}

/// Sets the torque of a balanced load: Σ T_M·ratio_motor/ratio_load over the motors, all of
/// which must be constant-torque; the load must be the only one.
fn balance(dt: &mut Drivetrain, kin: &Kinematics) -> Result<bool, CaseError> {
    let Some(i) = dt
        .loads
        .iter()
        .position(|l| matches!(l.law, LoadLaw::Balanced { .. }))
    else {
        return Ok(false);
    };
    let key = format!("loads.{}.model", dt.loads[i].name);
    let refuse = |rule: String| CaseError::NotAllowed {
        key: key.clone(),
        value: "\"balanced\"".into(),
        rule,
    };
    if dt.loads.len() > 1 {
        return Err(refuse(format!(
            "a balanced load balances the motors' constant torque and must be the only load; this case has {} loads",
            dt.loads.len()
        )));
    }
    let mut torque = 0.0;
    for m in &dt.motors {
        let MotorLaw::ConstantTorque { torque: t } = m.law else {
            return Err(refuse(format!(
                "a balanced load needs constant_torque motors (it balances their constant torque); motors.{} is not one: use a load of model \"constant\", \"quadratic\" or \"table\"",
                m.name
            )));
        };
        torque += t * kin.ratio(m.on) / kin.ratio(dt.loads[i].on);
    }
    dt.loads[i].law = LoadLaw::Balanced { torque };
    Ok(true)
}

/// The driving body's nominal rotation and the speed time-phased meshes follow.
fn drive_reference(
    dt: &Drivetrain,
    kin: &Kinematics,
    rest: bool,
    balanced: bool,
) -> Result<(Reference, f64), CaseError> {
    let m = &dt.motors[0];
    let constant = Reference::constant;
    let (reference, known) = match m.law {
        MotorLaw::ConstantSpeed { speed } | MotorLaw::Pi { speed, .. } => (
            Reference {
                ramp: m.ramp,
                ..Reference::constant(speed)
            },
            m.ramp.is_none(),
        ),
        MotorLaw::ConstantTorque { .. } => (
            constant(m.initial_speed.expect("required for constant_torque")),
            balanced,
        ),
        _ if rest => (constant(m.initial_speed.unwrap_or(0.0)), false),
        _ => (constant(operating_point(dt, kin)?), false),
    };
    if !known {
        if let Some(mesh) = dt.meshes.iter().find(|x| x.phase == MeshPhase::Time) {
            let model = motor_model(&m.law);
            let why = match m.law {
                MotorLaw::ConstantSpeed { .. } | MotorLaw::Pi { .. } => "its set speed ramps",
                MotorLaw::ConstantTorque { .. } => "its load is not balanced",
                _ => "its speed follows the load",
            };
            return Err(CaseError::NotAllowed {
                key: format!("meshes.{}.phase", mesh.name),
                value: "\"time\"".into(),
                rule: format!(
                    "a time-phased mesh needs a known constant speed (a constant_speed or pi motor without a ramp, or a constant_torque motor with a balanced load); motors.{} is \"{model}\" and {why}: use phase = \"angle\"",
                    m.name
                ),
            });
        }
    }
    Ok((reference, reference.speed))
}

/// The speed of the first motor where its torque balances the loads reflected through the
/// ratios (a static start of an induction or dc motor).
fn operating_point(dt: &Drivetrain, kin: &Kinematics) -> Result<f64, CaseError> {
    let m = &dt.motors[0];
    let root = kin.ratio(m.on);
    let load = |w: f64| -> f64 {
        dt.loads
            .iter()
            .map(|l| {
                let q = kin.ratio(l.on) / root;
                q * l.law.torque_at(q * w)
            })
            .sum()
    };
    drive::operating_point(&m.law, &load).ok_or_else(|| {
        let (key, top) = match m.law {
            MotorLaw::Induction { .. } => ("breakdown_torque", "synchronous"),
            _ => ("stall_torque", "no-load"),
        };
        let loads: Vec<String> = dt.loads.iter().map(|l| format!("loads.{}", l.name)).collect();
        CaseError::Drivetrain {
            key: format!("motors.{}.{key}", m.name),
            message: format!(
                "motors.{} has no operating point: below its {top} speed its torque never balances {} reflected through the ratios; raise motors.{}.{key}, lower the load torque, or start from rest (simulation.initial_state = \"rest\")",
                m.name,
                if loads.is_empty() { "the loads (there are none)".to_string() } else { loads.join(" + ") },
                m.name
            ),
        }
    })
}

/// A set's held member carries no shaft, motor or load, and `carrier_speed_rpm` is for a set
/// without a motor.
fn check_sets(r: &Resolver<'_>, dt: &Drivetrain) -> Result<(), CaseError> {
    for set in &dt.planetary {
        let s = format!("planetary.{}", set.name);
        let speed = r.raw(&s, "carrier_speed_rpm");
        if let (Some(v), Some(m)) = (speed, dt.motors.first()) {
            return Err(not_allowed(
                &s,
                "carrier_speed_rpm",
                show(v),
                format!(
                    "motors.{} drives the case, and the carrier's speed follows from it through the ratios; carrier_speed_rpm is for a set without a motor",
                    m.name
                ),
            ));
        }
        let held = BodyRef::Gear(set.members()[set.held]);
        let on = |b: BodyRef| b == held;
        let element = dt
            .shafts
            .iter()
            .find(|x| on(x.a) || on(x.b))
            .map(|x| format!("shafts.{}", x.name))
            .or_else(|| {
                dt.motors
                    .iter()
                    .find(|x| on(x.on))
                    .map(|x| format!("motors.{}", x.name))
            })
            .or_else(|| {
                dt.loads
                    .iter()
                    .find(|x| on(x.on))
                    .map(|x| format!("loads.{}", x.name))
            });
        if let Some(element) = element {
            let member = dt.gears[set.members()[set.held]].name.clone();
            return Err(CaseError::Drivetrain {
                key: element.clone(),
                message: format!(
                    "{element} connects to {member}, which its torsional support holds as the reaction member of planetary.{} (the first of ring, carrier, sun with a torsional_stiffness; the ring when none has one); connect another member, or move the support",
                    set.name
                ),
            });
        }
    }
    Ok(())
}

/// A planetary set without a motor: natural modes only (no speed, no time response; the run
/// settings are read but [`Case::simulation`] refuses to run it).
fn set_alone(r: &mut Resolver<'_>, name: String, dt: Drivetrain) -> Result<Case, CaseError> {
    let reference = Reference::constant(0.0);
    // One output sample: the settings are read and checked, never used.
    let duration = r.real_def("simulation", "duration")?;
    let samples = r.integer_def("simulation", "samples_per_mesh_period")? as f64;
    let simulation = resolve::settings(r, &dt, duration * samples, InitialState::Static)?;
    Ok(Case {
        name,
        format: CaseFormat::Drivetrain,
        pair: None,
        energy: None,
        drivetrain: dt,
        reference,
        time_speed: 0.0,
        start: StartKind::Static,
        simulation,
    })
}

/// Resolves a drivetrain-format case.
pub(super) fn resolve(r: &mut Resolver<'_>, name: String) -> Result<Case, CaseError> {
    let names = Names::of(r.input());
    let gravity = r.real_def("system", "gravity")?;
    let rest = r.choice("simulation", "initial_state")? == "rest";
    let read = elements(r, &names, rest)?;
    let sets = !read.planetary.is_empty();
    for (kind, example) in [
        (
            "motors",
            "[motors.NAME] with on = \"BODY\" and model = \"constant_torque\"",
        ),
        (
            "meshes",
            "[meshes.NAME] with driver = \"GEAR\" and driven = \"GEAR\"",
        ),
    ] {
        // A planetary set brings its own meshes, and alone (no motor) it has modes.
        if names.of_kind(kind).is_empty() && !sets {
            return Err(CaseError::Missing {
                key: format!("[{kind}.NAME]"),
                expected: format!("a drivetrain needs at least one: add {example}"),
            });
        }
    }
    let grid_mesh = match r.raw("simulation", "grid_mesh") {
        None => 0,
        Some(_) => reference(r, &names, "simulation", "grid_mesh", Want::Mesh)?,
    };
    r.record(
        "simulation",
        "grid_mesh",
        Value::String(read.meshes[grid_mesh].name.clone()),
    );
    let mut dt = Drivetrain {
        gravity,
        gears: read.gears,
        rotors: read.rotors,
        shafts: read.shafts,
        meshes: read.meshes,
        motors: read.motors,
        loads: read.loads,
        grid_mesh,
        planetary: read.planetary,
    };
    check_sets(r, &dt)?;
    let kin = kinematics(&dt)?;
    super::planetary::phase_meshes(&mut dt, |g| kin.gear_ratio[g]);
    if dt.motors.is_empty() {
        return set_alone(r, name, dt);
    }
    let balanced = balance(&mut dt, &kin)?;
    let (reference, time_speed) = drive_reference(&dt, &kin, rest, balanced)?;
    let assembly =
        Assembly::new(&dt, reference, time_speed).map_err(|e| CaseError::Drivetrain {
            key: "meshes".into(),
            message: e.to_string(),
        })?;
    let period = assembly.grid_mesh_period();
    if !(period.is_finite() && period > 0.0) {
        let m = &dt.motors[0];
        let key = match m.law {
            MotorLaw::ConstantTorque { .. } => "initial_speed_rpm",
            _ => "speed_rpm",
        };
        return Err(not_allowed(
            &format!("motors.{}", m.name),
            key,
            show(r.raw(&format!("motors.{}", m.name), key).unwrap_or(&Value::Float(0.0))),
            format!(
                "the output grid needs a nominal speed > 0 (the mesh period of meshes.{} is {} s); give the motor a speed or a ramp to one",
                dt.meshes[grid_mesh].name,
                sig(period)
            ),
        ));
    }
    let initial_state = if rest {
        InitialState::Rest
    } else {
        InitialState::Static
    };
    let simulation = resolve::settings(r, &dt, period, initial_state)?;
    Ok(Case {
        name,
        format: CaseFormat::Drivetrain,
        pair: None,
        energy: read.energy[grid_mesh],
        drivetrain: dt,
        reference: Reference {
            fluctuation: simulation.signal.speed_fluctuation,
            ..reference
        },
        time_speed,
        start: if rest {
            StartKind::Rest
        } else {
            StartKind::Static
        },
        simulation,
    })
}
