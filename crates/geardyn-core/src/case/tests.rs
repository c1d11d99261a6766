use super::resolve::rad_per_s;
use super::*;
use crate::drivetrain::{BodyRef, LoadLaw, MotorLaw};
use crate::dynamics::{InitialState, Method};
use crate::mesh::{MeshPhase, StiffnessModel};
use std::f64::consts::PI;

/// The pair of a pair-format case.
fn pair(case: &Case) -> &GearPair {
    case.pair.as_ref().expect("a pair-format case")
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(f64::MIN_POSITIVE)
}

/// Table 1 with the docs/model.md §6 defaults, checked against hand-computed numbers:
/// r1 = 28.75 mm, r2 = 58.75 mm, I = ½·m·r², R = r·cos 20°, T2 = T1·R2/R1 = 50·47/23,
/// ω1 = 3000 rpm = 100π rad/s, ε = 1.66768, k̄ = k_d(ε−1) + k_s(2−ε) ≈ 2.10122e8 N/m.
#[test]
fn paper_case_resolves_to_table_1_and_model_defaults() {
    let case = Case::paper();
    let p = pair(&case);
    assert_eq!(case.name, "paper");
    assert_eq!((p.pinion.teeth, p.gear.teeth), (23, 47));
    assert_eq!((p.pinion.mass, p.gear.mass), (0.21, 0.37));
    assert!(close(
        p.pinion.inertia,
        0.5 * 0.21 * 0.028_75 * 0.028_75,
        1e-14
    ));
    assert!(close(
        p.gear.inertia,
        0.5 * 0.37 * 0.058_75 * 0.058_75,
        1e-14
    ));
    assert!(close(
        p.pinion.base_radius,
        28.75e-3 * (20f64).to_radians().cos(),
        1e-14
    ));
    assert!(close(
        p.gear.base_radius,
        58.75e-3 * (20f64).to_radians().cos(),
        1e-14
    ));
    assert!(
        close(p.output_torque, 50.0 * 47.0 / 23.0, 1e-13),
        "{}",
        p.output_torque
    );
    assert_eq!(p.input_torque, 50.0);
    assert!(close(p.input_speed, 100.0 * PI, 1e-15));
    assert!(close(p.mesh_frequency(), 1150.0, 1e-13));
    assert!(
        (p.geometry.contact_ratio - 1.667_68).abs() < 1e-5,
        "{}",
        p.geometry.contact_ratio
    );
    let eps = p.geometry.contact_ratio;
    match p.stiffness {
        StiffnessModel::Rectangular {
            single,
            double,
            contact_ratio,
        } => {
            assert_eq!((single, double, contact_ratio), (1.3e8, 2.5e8, eps))
        }
        ref other => panic!("paper stiffness is {other:?}"),
    }
    let kbar = 2.5e8 * (eps - 1.0) + 1.3e8 * (2.0 - eps);
    assert!(close(p.stiffness.mean(), kbar, 1e-15));
    assert!((kbar - 2.101_22e8).abs() < 2e3, "{kbar}");
    assert_eq!(p.mesh_phase, MeshPhase::Time);
    assert_eq!((p.mesh.backlash, p.mesh.damping_ratio), (5e-5, 0.10));
    let (i1, i2, r1, r2) = (
        p.pinion.inertia,
        p.gear.inertia,
        p.pinion.base_radius,
        p.gear.base_radius,
    );
    assert!(close(
        p.mesh.equivalent_mass,
        i1 * i2 / (i2 * r1 * r1 + i1 * r2 * r2),
        1e-15
    ));
    for b in [p.pinion_bearing, p.gear_bearing] {
        assert_eq!(
            (b.stiffness_x, b.stiffness_y, b.damping_x, b.damping_y),
            (6.56e7, 6.56e7, 1e3, 1e3)
        );
    }
    assert_eq!(p.gravity, 9.81);
    assert_eq!((p.pinion.eccentricity, p.gear.eccentricity), (0.0, 0.0));
    let s = &case.simulation;
    assert_eq!(
        (s.transient, s.duration, s.samples_per_mesh_period),
        (0.02, 0.08, 100)
    );
    assert_eq!(s.initial_state, InitialState::Static);
    assert_eq!((s.rtol, s.atol, s.max_steps), (1e-8, 1e-12, 50_000_000));
    assert_eq!(s.method, Method::Auto);
    assert_eq!(case.output_samples(), 9200);
}

/// The written-out paper file and the bare required keys resolve to the same pair: the file's
/// explicit values are exactly the defaults.
#[test]
fn minimal_case_takes_the_model_defaults_of_the_paper_file() {
    let minimal = "[pinion]\nteeth = 23\nmass = 0.21\n[gear]\nteeth = 47\nmass = 0.37\n\
                   [geometry]\nmodule = 2.5e-3\npressure_angle_deg = 20\n";
    let case = CaseFile::parse(minimal, "cases/paper.toml")
        .unwrap()
        .resolve()
        .unwrap();
    assert_eq!(case, Case::paper());
}

#[test]
fn set_accepts_quoted_and_bare_strings_alike() {
    let mut quoted = CaseFile::paper();
    quoted.set(r#"mesh.model="constant""#).unwrap();
    let mut bare = CaseFile::paper();
    bare.set("mesh.model=constant").unwrap();
    let mut spaced = CaseFile::paper();
    spaced.set("mesh.model = constant").unwrap();
    assert_eq!(quoted, bare);
    assert_eq!(quoted, spaced);
    let case = bare.resolve().unwrap();
    let kbar = pair(&Case::paper()).stiffness.mean();
    assert_eq!(
        pair(&case).stiffness,
        StiffnessModel::Constant { stiffness: kbar }
    );
}

#[test]
fn set_takes_numbers_and_derived_defaults_follow() {
    let mut file = CaseFile::paper();
    file.set("load.input_torque=80").unwrap();
    file.set("load.input_speed_rpm=1.5e3").unwrap();
    file.set("pinion.eccentricity=3e-3").unwrap();
    file.set("gear.eccentricity_phase_deg=60").unwrap();
    file.set("mesh.model=constant").unwrap();
    file.set("mesh.stiffness=0").unwrap(); // zero stiffness: mesh removed, bearings only
    file.set("simulation.method=rk4").unwrap();
    file.set("simulation.rk4_steps_per_mesh_period=400")
        .unwrap();
    let case = file.resolve().unwrap();
    let p = pair(&case);
    assert_eq!(p.input_torque, 80.0);
    assert!(close(p.output_torque, 80.0 * 47.0 / 23.0, 1e-13));
    assert!(close(p.input_speed, 50.0 * PI, 1e-15));
    assert_eq!(p.pinion.eccentricity, 3e-3);
    assert!(close(p.gear.eccentricity_phase, PI / 3.0, 1e-15));
    assert_eq!(p.stiffness, StiffnessModel::Constant { stiffness: 0.0 });
    assert_eq!(
        case.simulation.method,
        Method::Rk4 {
            steps_per_mesh_period: 400
        }
    );
}

/// Long addenda give ε ≥ 2: the rectangular wave cannot represent it, a constant mesh can.
#[test]
fn contact_ratio_two_or_more_is_only_for_the_constant_model() {
    let mut file = CaseFile::paper();
    file.set("geometry.addendum_coefficient=2").unwrap();
    assert!(file.resolve().is_err());
    file.set("mesh.model=constant").unwrap();
    let case = file.resolve().unwrap();
    assert!(pair(&case).geometry.contact_ratio > 2.0);
    file.set("geometry.contact_ratio=2.5").unwrap();
    assert_eq!(pair(&file.resolve().unwrap()).geometry.contact_ratio, 2.5);
}

#[test]
fn per_axis_bearing_overrides_replace_only_their_axis() {
    let mut file = CaseFile::paper();
    file.set("bearings.gear_stiffness_y=1e8").unwrap();
    file.set("bearings.pinion_damping_x=0").unwrap();
    let p = file.resolve().unwrap().pair.unwrap();
    assert_eq!(p.gear_bearing.stiffness_y, 1e8);
    assert_eq!(p.gear_bearing.stiffness_x, 6.56e7);
    assert_eq!(p.pinion_bearing.damping_x, 0.0);
    assert_eq!(p.pinion_bearing.damping_y, 1e3);
}

#[test]
fn get_f64_reads_given_values_and_resolved_defaults() {
    let mut file = CaseFile::paper();
    assert_eq!(file.get_f64("pinion.teeth"), Some(23.0));
    assert_eq!(file.get_f64("load.input_speed_rpm"), Some(3000.0));
    let inertia = file.get_f64("pinion.inertia").unwrap();
    assert!(close(inertia, 0.5 * 0.21 * 0.028_75 * 0.028_75, 1e-14));
    file.set_value("load.input_speed_rpm", toml::Value::Float(4500.0))
        .unwrap();
    assert_eq!(file.get_f64("load.input_speed_rpm"), Some(4500.0));
    assert_eq!(file.get_f64("mesh.model"), None);
    assert_eq!(file.get_f64("load.speed"), None);
    assert!(matches!(
        file.set_value("load.speed", toml::Value::Float(1.0)),
        Err(CaseError::UnknownKey { .. })
    ));
}

fn round_trip(file: &CaseFile) {
    let case = file.resolve().unwrap();
    let table = file.resolved_table().unwrap();
    let text = toml::to_string(&table).unwrap();
    let again = CaseFile::parse(&text, "summary").unwrap();
    assert_eq!(again.resolve().unwrap(), case, "{text}");
    assert_eq!(again.resolved_table().unwrap(), table);
}

#[test]
fn resolved_table_round_trips_to_the_same_case() {
    round_trip(&CaseFile::paper());
    let mut file = CaseFile::paper();
    for a in [
        "pinion.eccentricity=1e-3",
        "pinion.eccentricity_phase_deg=300",
        "gear.inertia=7e-4",
        "geometry.contact_ratio=1.5",
        "mesh.phase=angle",
        "bearings.gear_damping_x=250",
        "load.output_torque=-3",
        "simulation.initial_state=rest",
        "simulation.method=rk4",
        "case.name=\"sweep point 3\"",
    ] {
        file.set(a).unwrap();
    }
    round_trip(&file);
    file.set("mesh.model=constant").unwrap();
    file.set("mesh.stiffness=1.7e8").unwrap();
    round_trip(&file);
}

/// Keys only some stiffness models read (the rest of the schema is read by every model).
const MODEL_SPECIFIC: &[&str] = &[
    "mesh.stiffness",
    "mesh.fourier_mean",
    "mesh.fourier_amplitudes",
    "mesh.fourier_phases_deg",
    "mesh.fourier_fit_harmonics",
    "mesh.fourier_fit_model",
    "mesh.table_file",
    "mesh.table_switches",
    "geometry.contact_ratio",
    "geometry.dedendum_coefficient",
    "pinion.face_width",
    "pinion.youngs_modulus",
    "pinion.poissons_ratio",
    "pinion.bore_diameter",
    "pinion.profile_shift",
    "pinion.cutter_tip_radius_coefficient",
    "gear.face_width",
    "gear.youngs_modulus",
    "gear.poissons_ratio",
    "gear.bore_diameter",
    "gear.profile_shift",
    "gear.cutter_tip_radius_coefficient",
    // Local tooth faults: `fault` is recorded ("none") by the energy model itself, the others
    // only with a fault of their type.
    "pinion.fault",
    "pinion.fault_tooth",
    "pinion.crack_depth",
    "pinion.crack_angle_deg",
    "pinion.spall_start",
    "pinion.spall_end",
    "pinion.spall_width",
    "pinion.spall_depth",
    "pinion.tip_loss",
    "pinion.faults",
    "gear.fault",
    "gear.fault_tooth",
    "gear.crack_depth",
    "gear.crack_angle_deg",
    "gear.spall_start",
    "gear.spall_end",
    "gear.spall_width",
    "gear.spall_depth",
    "gear.tip_loss",
    // Manufacturing errors (case/pairs.rs): the energy model records the relief and the
    // tooth-pair switch; the deviations, grade and seed only when given.
    "mesh.tooth_pairs",
    "pinion.tip_relief",
    "pinion.tip_relief_length",
    "pinion.tip_relief_shape",
    "pinion.pitch_deviations",
    "pinion.accuracy_grade",
    "pinion.error_seed",
    "gear.tip_relief",
    "gear.tip_relief_length",
    "gear.tip_relief_shape",
    "gear.pitch_deviations",
    "gear.accuracy_grade",
    "gear.error_seed",
    "gear.faults",
    // The measured-signal keys that exist only with their feature (output/signal.rs).
    "simulation.signal_sample_rate",
    "simulation.housing_frequencies",
    "simulation.housing_damping_ratios",
    "simulation.housing_gains",
    "simulation.housing_input",
    "simulation.housing_direction_deg",
    "simulation.speed_fluctuation_hz",
];

const ENERGY_KEYS: &[&str] = &[
    "geometry.dedendum_coefficient",
    "pinion.face_width",
    "pinion.youngs_modulus",
    "pinion.poissons_ratio",
    "pinion.bore_diameter",
    "pinion.profile_shift",
    "pinion.cutter_tip_radius_coefficient",
    "gear.face_width",
    "gear.youngs_modulus",
    "gear.poissons_ratio",
    "gear.bore_diameter",
    "gear.profile_shift",
    "gear.cutter_tip_radius_coefficient",
];

/// The paper pair with the energy-model keys of cases/paper-energy.toml.
fn energy_file() -> CaseFile {
    CaseFile::parse(PAPER_ENERGY_TOML, "cases/paper-energy.toml").unwrap()
}

const PAPER_ENERGY_TOML: &str = include_str!("../../../../cases/paper-energy.toml");

/// A stiffness CSV in a temporary folder, and the paper case pointing at it.
fn table_file(csv: &str, switches: &str) -> (tempfile::TempDir, CaseFile) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("k.csv"), csv).unwrap();
    let text = PAPER_TOML
        .replace(
            "model = \"rectangular\"",
            "model = \"table\"\ntable_file = \"k.csv\"",
        )
        .replace(
            "double_tooth_stiffness = 2.5e8",
            &format!("double_tooth_stiffness = 2.5e8\ntable_switches = {switches}"),
        );
    let path = dir.path().join("case.toml");
    std::fs::write(&path, text).unwrap();
    let file = CaseFile::read(&path).unwrap();
    (dir, file)
}

/// Every stiffness model's resolved table holds every key that model reads and nothing else
/// (the schema and the resolver agree), and re-runs the same case.
#[test]
fn resolved_table_covers_exactly_the_schema_for_every_stiffness_model() {
    let with = |sets: &[&str]| {
        let mut f = CaseFile::paper();
        for a in sets {
            f.set(a).unwrap();
        }
        f
    };
    let mut fit_energy = energy_file();
    fit_energy.set("mesh.model=fourier").unwrap();
    fit_energy.set("mesh.fourier_fit_harmonics=6").unwrap();
    fit_energy.set("mesh.fourier_fit_model=energy").unwrap();
    let (_dir, table) = table_file(
        "mesh_fraction,stiffness\n0,2.5e8\n0.6,1.3e8\n",
        "[0.0, 0.6]",
    );
    let rect_keys = ["geometry.contact_ratio"];
    let configs: Vec<(&str, CaseFile, Vec<&str>)> = vec![
        ("rectangular", CaseFile::paper(), rect_keys.to_vec()),
        (
            "constant",
            with(&["mesh.model=constant"]),
            [&rect_keys[..], &["mesh.stiffness"]].concat(),
        ),
        (
            "fourier",
            with(&["mesh.model=fourier", "mesh.fourier_amplitudes=[1e7, 2e6]"]),
            [
                &rect_keys[..],
                &[
                    "mesh.fourier_mean",
                    "mesh.fourier_amplitudes",
                    "mesh.fourier_phases_deg",
                ],
            ]
            .concat(),
        ),
        (
            "fourier fit rectangular",
            with(&["mesh.model=fourier", "mesh.fourier_fit_harmonics=5"]),
            [
                &rect_keys[..],
                &["mesh.fourier_fit_harmonics", "mesh.fourier_fit_model"],
            ]
            .concat(),
        ),
        (
            "fourier fit energy",
            fit_energy,
            [
                ENERGY_KEYS,
                &["mesh.fourier_fit_harmonics", "mesh.fourier_fit_model"],
            ]
            .concat(),
        ),
        (
            "energy",
            energy_file(),
            [
                ENERGY_KEYS,
                &["pinion.fault", "gear.fault", "mesh.tooth_pairs"],
                &[
                    "pinion.tip_relief",
                    "pinion.tip_relief_length",
                    "pinion.tip_relief_shape",
                ],
                &[
                    "gear.tip_relief",
                    "gear.tip_relief_length",
                    "gear.tip_relief_shape",
                ],
            ]
            .concat(),
        ),
        (
            "signals",
            with(&[
                "simulation.signal_sample_rate=20000",
                "simulation.housing_frequencies=[3000]",
                "simulation.housing_damping_ratios=[0.05]",
                "simulation.housing_gains=[0.2]",
            ]),
            [
                &rect_keys[..],
                &[
                    "simulation.signal_sample_rate",
                    "simulation.housing_frequencies",
                    "simulation.housing_damping_ratios",
                    "simulation.housing_gains",
                    "simulation.housing_input",
                    "simulation.housing_direction_deg",
                ],
            ]
            .concat(),
        ),
        (
            "table",
            table,
            vec![
                "mesh.table_file",
                "mesh.table_switches",
                "geometry.contact_ratio",
            ],
        ),
    ];
    for (name, file, used) in &configs {
        let resolved = file
            .resolved_table()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut count = 0;
        let pair_keys = schema::KEYS.iter().filter(|k| {
            let s = schema::section(k.section).unwrap();
            s.format != schema::Format::Drivetrain && k.format != schema::Format::Drivetrain
        });
        for key in pair_keys {
            let full = format!("{}.{}", key.section, key.name);
            let expected =
                !MODEL_SPECIFIC.contains(&full.as_str()) || used.contains(&full.as_str());
            let has = resolved
                .get(key.section)
                .and_then(|s| s.get(key.name))
                .is_some();
            assert_eq!(has, expected, "{name}: {full}");
            count += expected as usize;
        }
        let total: usize = resolved.values().map(|s| s.as_table().unwrap().len()).sum();
        assert_eq!(total, count, "{name}");
        round_trip(file);
    }
}

/// The energy case: switches at 0 and ε − 1 of the energy model's own geometry, which is the
/// contact ratio the dynamics reports; profile shift changes it (operating centre distance).
#[test]
fn energy_model_feeds_its_contact_ratio_and_switches_to_the_dynamics() {
    let case = energy_file().resolve().unwrap();
    let input = case.energy.expect("energy input kept");
    let model = crate::mesh::EnergyModel::new(input).unwrap();
    let eps = model.mesh.contact_ratio;
    assert_eq!(pair(&case).geometry.contact_ratio, eps);
    assert!(
        (eps - pair(&Case::paper()).geometry.contact_ratio).abs() < 1e-9,
        "unshifted: same ε"
    );
    let StiffnessModel::Table(t) = &pair(&case).stiffness else {
        panic!("energy → table")
    };
    assert_eq!(t.switches(), &[0.0, eps - 1.0]);
    let rel = (pair(&case).stiffness.mean() - model.tvms(64).mean).abs() / model.tvms(64).mean;
    assert!(rel < 1e-5, "table mean vs quadrature mean: {rel}");
    let mut shifted = energy_file();
    shifted.set("pinion.profile_shift=0.3").unwrap();
    shifted.set("gear.profile_shift=-0.3").unwrap();
    let s = shifted.resolve().unwrap();
    assert!((pair(&s).geometry.contact_ratio - eps).abs() > 1e-3);
    let mut positive = energy_file();
    positive.set("pinion.profile_shift=0.4").unwrap();
    let p = positive.resolve().unwrap();
    let pm = crate::mesh::EnergyModel::new(p.energy.unwrap()).unwrap();
    assert_eq!(pair(&p).geometry.contact_ratio, pm.mesh.contact_ratio);
    assert!(
        pm.mesh.contact_ratio < eps,
        "x1 + x2 > 0 widens the centre distance: ε falls"
    );
}

#[test]
fn table_file_is_read_relative_to_the_case_and_may_close_the_period() {
    let (_d, file) = table_file(
        "# TVMS\nmesh_fraction, stiffness\n0, 2e8\n0.5, 3e8 # peak\n\n1.0, 2e8\n",
        "[]",
    );
    let case = file.resolve().unwrap();
    let k = &pair(&case).stiffness;
    assert_eq!(k.stiffness(0.25), 2.5e8);
    assert_eq!(k.stiffness(0.75), 2.5e8);
    assert!((k.mean() - 2.5e8).abs() < 1.0);
    // With a switch at 0, the row at 1 is the left limit of the last piece.
    let (_d, file) = table_file("mesh_fraction,stiffness\n0,1e8\n1,2e8\n", "[0.0]");
    let k = file.resolve().unwrap().pair.unwrap().stiffness;
    assert!((k.stiffness(0.5) - 1.5e8).abs() < 1.0);
}

#[test]
fn read_uses_the_file_stem_as_default_name_and_reports_missing_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("my_pair.toml");
    let text = PAPER_TOML.replace("name = \"paper\"", "");
    std::fs::write(&path, text).unwrap();
    let file = CaseFile::read(&path).unwrap();
    assert_eq!(file.source(), path.display().to_string());
    assert_eq!(file.resolve().unwrap().name, "my_pair");
    let missing = dir.path().join("nope.toml");
    let err = CaseFile::read(&missing).unwrap_err();
    assert!(matches!(err, CaseError::Read { .. }));
    assert!(err.to_string().contains("nope.toml"), "{err}");
}

/// What a bad input is: `--set` assignments applied to the paper case, or a whole case text.
enum Bad {
    Set(&'static [&'static str]),
    Text(&'static str),
}

const MINIMAL: &str = "[pinion]\nteeth = 23\nmass = 0.21\n[gear]\nteeth = 47\nmass = 0.37\n[geometry]\nmodule = 2.5e-3\n";

fn error_of(bad: &Bad) -> CaseError {
    match bad {
        Bad::Set(assignments) => {
            let mut file = CaseFile::paper();
            for a in *assignments {
                if let Err(e) = file.set(a) {
                    return e;
                }
            }
            file.resolve().map(|_| ()).unwrap_err()
        }
        Bad::Text(text) => match CaseFile::parse(text, "bad.toml") {
            Err(e) => e,
            Ok(file) => file.resolve().map(|_| ()).unwrap_err(),
        },
    }
}

#[test]
fn bad_inputs_name_the_key_and_the_value_given() {
    use Bad::{Set, Text};
    // (input, full key that the message must name, value (or other text) it must show)
    let cases: &[(Bad, &str, &str)] = &[
        (Set(&["mesh.damping_ratio=1.5"]), "mesh.damping_ratio", "= 1.5 is not allowed"),
        (Set(&["mesh.damping_ratio=-0.1"]), "mesh.damping_ratio", "-0.1"),
        (Set(&["pinion.teeth=4"]), "pinion.teeth", "= 4 is not allowed"),
        (Set(&["gear.teeth=10001"]), "gear.teeth", "10001"),
        (Set(&["pinion.teeth=23.0"]), "pinion.teeth", "23.0"),
        (Set(&["pinion.teeth=[23]"]), "pinion.teeth", "[23]"),
        (Set(&["pinion.mass=0"]), "pinion.mass", "= 0 is not allowed"),
        (Set(&[r#"pinion.mass="heavy""#]), "pinion.mass", r#""heavy""#),
        (Set(&["gear.mass=abc"]), "gear.mass", r#""abc""#),
        (Set(&["gear.mass=true"]), "gear.mass", "true"),
        (Set(&["pinion.inertia=-1e-5"]), "pinion.inertia", "-1e-5"),
        (Set(&["pinion.eccentricity=0.03"]), "pinion.eccentricity", "0.03"),
        (Set(&["gear.eccentricity=-0.001"]), "gear.eccentricity", "-0.001"),
        (Set(&["pinion.eccentricity_phase_deg=nan"]), "pinion.eccentricity_phase_deg", "nan"),
        (Set(&["geometry.module=0"]), "geometry.module", "= 0 "),
        (Set(&["geometry.pressure_angle_deg=45"]), "geometry.pressure_angle_deg", "45"),
        (Set(&["geometry.addendum_coefficient=2.5"]), "geometry.addendum_coefficient", "2.5"),
        (Set(&["geometry.addendum_coefficient=0.3"]), "geometry.addendum_coefficient", "0.3"),
        (Set(&["geometry.addendum_coefficient=2"]), "geometry.addendum_coefficient", "≥ 2"),
        (Set(&["geometry.contact_ratio=2.1"]), "geometry.contact_ratio", "2.1"),
        (Set(&["geometry.contact_ratio=0.9"]), "geometry.contact_ratio", "0.9"),
        (Set(&["mesh.model=parabolic"]), "mesh.model", r#""parabolic""#),
        (Set(&["mesh.model=3"]), "mesh.model", "= 3 "),
        (Set(&["mesh.stiffness=200000000"]), "mesh.stiffness", "200000000"),
        (Set(&["mesh.model=constant", "mesh.stiffness=-1"]), "mesh.stiffness", "-1"),
        (Set(&["mesh.single_tooth_stiffness=0"]), "mesh.single_tooth_stiffness", "= 0 "),
        (Set(&["mesh.backlash=-0.00001"]), "mesh.backlash", "-1e-5"),
        (Set(&["mesh.phase=space"]), "mesh.phase", r#""space""#),
        (Set(&["bearings.stiffness=0"]), "bearings.stiffness", "= 0 "),
        (Set(&["bearings.gear_damping_y=-1"]), "bearings.gear_damping_y", "-1"),
        (Set(&["bearings.pinion_stiffness_x=inf"]), "bearings.pinion_stiffness_x", "inf"),
        (Set(&["load.input_speed_rpm=0"]), "load.input_speed_rpm", "= 0 "),
        (Set(&["load.input_torque=-5"]), "load.input_torque", "-5"),
        (Set(&["load.output_torque=-inf"]), "load.output_torque", "-inf"),
        (Set(&["load.gravity=-9.81"]), "load.gravity", "-9.81"),
        (Set(&["simulation.duration=0"]), "simulation.duration", "= 0 "),
        (Set(&["simulation.duration=1000"]), "simulation.duration", "1000"),
        (Set(&["simulation.transient=-0.01"]), "simulation.transient", "-0.01"),
        (Set(&["simulation.samples_per_mesh_period=0"]), "simulation.samples_per_mesh_period", "= 0 "),
        (Set(&["simulation.rtol=0.1"]), "simulation.rtol", "0.1"),
        (Set(&["simulation.atol=0"]), "simulation.atol", "= 0 "),
        (Set(&["simulation.initial_state=moving"]), "simulation.initial_state", r#""moving""#),
        (Set(&["simulation.method=euler"]), "simulation.method", r#""euler""#),
        (Set(&["simulation.rk4_steps_per_mesh_period=0"]), "simulation.rk4_steps_per_mesh_period", "= 0 "),
        (Set(&["simulation.max_steps=1.5"]), "simulation.max_steps", "1.5"),
        (Set(&[r#"case.name="""#]), "case.name", r#""""#),
        (Set(&["mesh.dampingratio=0.1"]), "mesh.dampingratio", "damping_ratio"),
        (Set(&["gears.teeth=3"]), "gears.teeth", "gears.NAME.teeth"),
        (Set(&["gears.pinion.teeth=3"]), "gears.pinion.teeth", "pair format ([pinion]"),
        (Set(&["nosuch.teeth=3"]), "[nosuch]", "[pinion]"),
        (Set(&["mesh.damping_ratio"]), "mesh.damping_ratio", "section.key=value"),
        (Set(&["damping_ratio=0.1"]), "damping_ratio=0.1", "section.key=value"),
        (Set(&["=0.1"]), "=0.1", "section.key=value"),
        (Text(MINIMAL), "geometry.pressure_angle_deg", "is missing"),
        (Text("[pinion]\nteeth = 23\n[gear]\nteeth = 47\nmass = 0.37\n[geometry]\nmodule = 2.5e-3\npressure_angle_deg = 20\n"), "pinion.mass", "is missing"),
        (Text("[mesh\nmodel = 1\n"), "bad.toml", "TOML"),
        (Text("[mesh]\nmodel = \"rectangular\"\nmodel = \"constant\"\n"), "bad.toml", "model"),
        (Text("pinion = 5\n"), "pinion", "= 5 has the wrong type"),
        (Text("[load]\ntorque = 5\n"), "load.torque", "input_torque"),
        (Text("[pinion.extra]\nx = 1\n"), "pinion.extra", "teeth"),
        // Stiffness models and their keys.
        (Set(&["pinion.face_width=0.02"]), "pinion.face_width", "applies only with mesh.model = \"energy\""),
        (Set(&["gear.profile_shift=0.2"]), "gear.profile_shift", "0.2"),
        (Set(&["mesh.fourier_mean=2e8"]), "mesh.fourier_mean", "\"fourier\""),
        (Set(&["mesh.table_file=k.csv"]), "mesh.table_file", "\"table\""),
        (Set(&["mesh.model=fourier", "mesh.fourier_mean=0"]), "mesh.fourier_mean", "= 0 "),
        (Set(&["mesh.model=fourier", "mesh.fourier_amplitudes=[3e8]"]), "mesh.fourier_amplitudes", "[3e8]"),
        (Set(&["mesh.model=fourier", "mesh.fourier_amplitudes=[1e7, nan]"]), "mesh.fourier_amplitudes", "element 2"),
        (Set(&["mesh.model=fourier", "mesh.fourier_amplitudes=1e7"]), "mesh.fourier_amplitudes", "array"),
        (Set(&["mesh.model=fourier", "mesh.fourier_amplitudes=[1e7]", "mesh.fourier_phases_deg=[0, 1]"]), "mesh.fourier_phases_deg", "2 phases"),
        (Set(&["mesh.model=fourier", "mesh.fourier_fit_harmonics=0"]), "mesh.fourier_fit_harmonics", "= 0 "),
        (Set(&["mesh.model=fourier", "mesh.fourier_fit_harmonics=3", "mesh.fourier_fit_model=table"]), "mesh.fourier_fit_model", "\"table\""),
        (Set(&["mesh.model=fourier", "mesh.fourier_fit_model=energy"]), "mesh.fourier_fit_model", "with mesh.fourier_fit_harmonics"),
        (Set(&["mesh.model=fourier", "mesh.fourier_fit_harmonics=3", "mesh.fourier_amplitudes=[1]"]), "mesh.fourier_amplitudes", "without mesh.fourier_fit_harmonics"),
        (Set(&["mesh.model=table"]), "mesh.table_file", "is missing"),
        (Set(&["mesh.model=table", "mesh.table_file=no-such.csv"]), "mesh.table_file", "cannot read"),
        (Set(&["mesh.model=energy"]), "pinion.face_width", "is missing"),
    ];
    assert!(cases.len() >= 20);
    for (bad, key, needle) in cases {
        let message = error_of(bad).to_string();
        assert!(
            message.contains(key),
            "message does not name {key}: {message}"
        );
        assert!(
            message.contains(needle),
            "message does not show {needle}: {message}"
        );
    }
}

#[test]
fn range_errors_say_what_is_allowed() {
    let err = error_of(&Bad::Set(&["mesh.damping_ratio=1.5"]));
    assert_eq!(
        err.to_string(),
        "mesh.damping_ratio = 1.5 is not allowed: the mesh damping ratio ξ_m [-] must satisfy 0 ≤ value < 1"
    );
    assert_eq!(err.key(), Some("mesh.damping_ratio"));
    let err = error_of(&Bad::Set(&["pinion.teeth=23.5"])).to_string();
    assert!(err.contains("expected an integer"), "{err}");
    let err = error_of(&Bad::Set(&["pinion.eccentricity=0.03"])).to_string();
    assert!(err.contains("0.027016"), "names the base radius: {err}");
}

/// Bad tooth geometry and bad tables: the message names the key, the value and the limit.
#[test]
fn bad_energy_and_table_inputs_name_the_key() {
    let energy = |sets: &[&str]| {
        let mut f = energy_file();
        for a in sets {
            f.set(a).unwrap();
        }
        f.resolve().map(|_| ()).unwrap_err()
    };
    let cases: &[(&[&str], &str, &str)] = &[
        (
            &[
                "pinion.teeth=8",
                "pinion.profile_shift=-1.2",
                "pinion.bore_diameter=0.005",
            ],
            "pinion.profile_shift",
            "leaves the 8-tooth pinion no root",
        ),
        (
            &["pinion.cutter_tip_radius_coefficient=0.5"],
            "pinion.cutter_tip_radius_coefficient",
            "0 ≤ value ≤ (π/4 − h_f·tan α)·cos α/(1 − sin α) = 0.4719",
        ),
        (
            &["gear.cutter_tip_radius_coefficient=-0.1"],
            "gear.cutter_tip_radius_coefficient",
            "value ≥ 0",
        ),
        (
            &["geometry.addendum_coefficient=1.2"],
            "pinion.profile_shift",
            "interference",
        ),
        (
            &["pinion.profile_shift=1.5"],
            "pinion.profile_shift",
            "pointed",
        ),
        (
            &["gear.bore_diameter=0.12"],
            "gear.bore_diameter",
            "root diameter",
        ),
        (&["pinion.bore_diameter=0"], "pinion.bore_diameter", "= 0 "),
        (&["pinion.face_width=nan"], "pinion.face_width", "finite"),
        (
            &["gear.youngs_modulus=-2e11"],
            "gear.youngs_modulus",
            "-2e11",
        ),
        (&["gear.poissons_ratio=0.5"], "gear.poissons_ratio", "0.5"),
        (
            &["geometry.dedendum_coefficient=0.9"],
            "geometry.dedendum_coefficient",
            "≥ geometry.addendum_coefficient",
        ),
        (
            &["geometry.contact_ratio=1.6"],
            "geometry.contact_ratio",
            "computes ε from the tooth geometry",
        ),
        (&["mesh.stiffness=1e8"], "mesh.stiffness", "\"constant\""),
        (&["pinion.profile_shift=inf"], "pinion.profile_shift", "inf"),
    ];
    for (sets, key, needle) in cases {
        let e = energy(sets);
        let message = e.to_string();
        assert_eq!(e.key(), Some(*key), "{message}");
        assert!(
            message.contains(key) && message.contains(needle),
            "{sets:?}: {message}"
        );
    }
    let tables: &[(&str, &str, &str)] = &[
        (
            "mesh_fraction,stiffness\n0,2e8\n0.5,3e8\n1,2.2e8\n",
            "[]",
            "not periodic",
        ),
        (
            "mesh_fraction,stiffness\n0,2e8\n0.5,3e8\n0.4,2e8\n",
            "[]",
            "line 4: mesh_fraction = 0.4",
        ),
        (
            "mesh_fraction,stiffness\n0,2e8\n0.5,inf\n",
            "[]",
            "line 3: stiffness = \"inf\"",
        ),
        (
            "mesh_fraction,stiffness\n0,2e8\n0.5,-1\n",
            "[]",
            "stiffness = -1",
        ),
        (
            "mesh_fraction,stiffness\n0,2e8\n1.5,2e8\n",
            "[]",
            "in [0, 1]",
        ),
        ("u,k\n0,2e8\n0.5,3e8\n", "[]", "header"),
        ("mesh_fraction,stiffness\n0,2e8\n", "[]", "at least 2"),
        (
            "mesh_fraction,stiffness\n0,2e8\n0.5,3e8,1\n",
            "[]",
            "3 columns",
        ),
        (
            "mesh_fraction,stiffness\n0,2e8\n0.5,3e8\n",
            "[1.5]",
            "mesh.table_switches",
        ),
        (
            "mesh_fraction,stiffness\n0,2e8\n0.1,3e8\n",
            "[0.0, 0.5]",
            "no point between",
        ),
    ];
    for (csv, switches, needle) in tables {
        let (_d, file) = table_file(csv, switches);
        let message = file.resolve().map(|_| ()).unwrap_err().to_string();
        assert!(
            message.contains("mesh.table_") && message.contains(needle),
            "{csv:?}: {message}"
        );
    }
}

/// Short runs of the paper pair for model-equivalence checks.
fn short_run(file: &CaseFile) -> (crate::simulation::Simulation, crate::simulation::Recorder) {
    let mut file = file.clone();
    file.set("simulation.transient=0.005").unwrap();
    file.set("simulation.duration=0.01").unwrap();
    let case = file.resolve().unwrap();
    let sim = case.simulation().unwrap();
    let mut rec = crate::simulation::Recorder::default();
    sim.run(&mut rec).unwrap();
    (sim, rec)
}

/// A Fourier series with only its mean is the constant stiffness: the same force at every
/// instant, so the whole simulated DTE is bit-for-bit the same.
#[test]
fn fourier_mean_only_run_is_the_constant_stiffness_run_exactly() {
    // Both with Dormand–Prince ("auto" would take the exact method for the constant mesh).
    let mut constant = CaseFile::paper();
    constant.set("simulation.method=dopri5").unwrap();
    constant.set("mesh.model=constant").unwrap();
    constant.set("mesh.stiffness=2.2e8").unwrap();
    let mut fourier = CaseFile::paper();
    fourier.set("simulation.method=dopri5").unwrap();
    fourier.set("mesh.model=fourier").unwrap();
    fourier.set("mesh.fourier_mean=2.2e8").unwrap();
    let (_, a) = short_run(&constant);
    let (_, b) = short_run(&fourier);
    assert!(a.len() > 100);
    assert_eq!(a.dte(), b.dte());
    // An explicit all-zero harmonic list is the same series.
    fourier.set("mesh.fourier_amplitudes=[0.0, 0.0]").unwrap();
    assert_eq!(short_run(&fourier).1.dte(), a.dte());
}

/// The rectangular wave written as a table (k_d from u = 0, k_s from ε − 1, switches declared
/// there) is the same piecewise-constant stiffness with the same switch instants: the run is the
/// rectangular run, sample for sample.
#[test]
fn table_of_the_rectangular_wave_reproduces_the_rectangular_run() {
    let eps = pair(&Case::paper()).geometry.contact_ratio;
    let d = eps - 1.0;
    let (_dir, mut table) = table_file(
        &format!("mesh_fraction,stiffness\n0,2.5e8\n{d},1.3e8\n"),
        "[0.0]",
    );
    table
        .set_value(
            "mesh.table_switches",
            toml::Value::Array(vec![0.0.into(), d.into()]),
        )
        .unwrap();
    let (_, rect) = short_run(&CaseFile::paper());
    let (_, tab) = short_run(&table);
    let worst = rect
        .dte()
        .iter()
        .zip(tab.dte())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-12, "largest DTE difference {worst:e} m");
}

/// With the mesh tied to the pinion's angle, the stiffness at every sample is the one of the
/// segment that contains the actual mesh position u = z1(ω1t + θ1)/2π: the switches were located
/// where u crosses 0 and ε − 1, not at the nominal instants. The static twist θ1 shifts the
/// cycle by z1·θ1/2π ≈ 0.008 cycles, so some samples near switches differ from the time-driven
/// mesh, while the response as a whole differs only slightly.
#[test]
fn angle_driven_mesh_switches_where_the_pinion_angle_crosses_the_switch_positions() {
    let mut angle = CaseFile::paper();
    angle.set("mesh.phase=angle").unwrap();
    let (_, rec) = short_run(&angle);
    let paper = Case::paper();
    let p = pair(&paper);
    let model = &p.stiffness;
    let z1 = p.pinion.teeth as f64;
    // u = z1·(ω1·t + θ1)/2π for the angle-driven mesh, z1·ω1·t/2π for the time-driven one.
    let angle_u = |t: f64, y: &[f64]| z1 * (p.input_speed * t + y[2]) / (2.0 * PI);
    let time_u = |t: f64| z1 * p.input_speed * t / (2.0 * PI);
    let (mut differ, mut checked) = (0, 0);
    for s in rec.samples() {
        let u = angle_u(s.t, s.state);
        let near_switch = [0.0, p.geometry.contact_ratio - 1.0, 1.0]
            .iter()
            .any(|&w| (u.fract() - w).abs() < 1e-9);
        if near_switch {
            continue;
        }
        checked += 1;
        assert_eq!(s.mesh.stiffness, model.stiffness(u), "t = {}, u = {u}", s.t);
        if model.stiffness(time_u(s.t)) != s.mesh.stiffness {
            differ += 1;
        }
    }
    assert!(
        checked > 1000 && differ > 10,
        "{checked} samples, {differ} differ from the time-driven mesh"
    );
    let (_, time) = short_run(&CaseFile::paper());
    let (a, b) = (rec.dte(), time.dte());
    let p2p =
        b.iter().copied().fold(f64::MIN, f64::max) - b.iter().copied().fold(f64::MAX, f64::min);
    let mean_a = a.iter().sum::<f64>() / a.len() as f64;
    let mean_b = b.iter().sum::<f64>() / b.len() as f64;
    assert!(
        (mean_a - mean_b).abs() < 0.05 * p2p,
        "means {mean_a:e} vs {mean_b:e}, p2p {p2p:e}"
    );
    assert!(a != b, "the angle drive must change the response");
}

/// `fourier_fit_harmonics` fits the chosen model; the fitted mean is that model's mean.
#[test]
fn fourier_fit_keeps_the_mean_of_the_model_it_fits() {
    let mut file = CaseFile::paper();
    file.set("mesh.model=fourier").unwrap();
    file.set("mesh.fourier_fit_harmonics=8").unwrap();
    let k = file.resolve().unwrap().pair.unwrap().stiffness;
    assert!((k.mean() - pair(&Case::paper()).stiffness.mean()).abs() < 1e-6 * k.mean());
    let StiffnessModel::Fourier { harmonics, .. } = &k else {
        panic!()
    };
    assert_eq!(harmonics.len(), 8);
    let mut e = energy_file();
    e.set("mesh.model=fourier").unwrap();
    e.set("mesh.fourier_fit_harmonics=4").unwrap();
    e.set("mesh.fourier_fit_model=energy").unwrap();
    let fe = e.resolve().unwrap().pair.unwrap().stiffness;
    let table = energy_file().resolve().unwrap().pair.unwrap().stiffness;
    assert!((fe.mean() - table.mean()).abs() < 1e-9 * table.mean());
}

// ---------------------------------------------------------------------------------------------
// The drivetrain format (the README's case-file table), the key table, warnings.

const CASE_FILES: &[(&str, &str)] = &[
    (
        "cases/paper.toml",
        include_str!("../../../../cases/paper.toml"),
    ),
    (
        "cases/paper-energy.toml",
        include_str!("../../../../cases/paper-energy.toml"),
    ),
    (
        "cases/paper-drivetrain.toml",
        include_str!("../../../../cases/paper-drivetrain.toml"),
    ),
    (
        "cases/pair-17-38.toml",
        include_str!("../../../../cases/pair-17-38.toml"),
    ),
    (
        "cases/paper-pi.toml",
        include_str!("../../../../cases/paper-pi.toml"),
    ),
    (
        "cases/two-stage.toml",
        include_str!("../../../../cases/two-stage.toml"),
    ),
    (
        "cases/runup.toml",
        include_str!("../../../../cases/runup.toml"),
    ),
];

fn case_file(name: &str) -> CaseFile {
    let (source, text) = CASE_FILES
        .iter()
        .find(|(s, _)| s.ends_with(&format!("/{name}.toml")))
        .unwrap_or_else(|| panic!("no case {name}"));
    CaseFile::parse(text, source).unwrap()
}

/// `name` with the `--set` assignments applied.
fn case_with(name: &str, sets: &[&str]) -> CaseFile {
    let mut f = case_file(name);
    for a in sets {
        f.set(a).unwrap_or_else(|e| panic!("{a}: {e}"));
    }
    f
}

/// A run of `mesh_periods` mesh periods (transient `transient` periods) of `file`.
fn periods_run(
    file: &CaseFile,
    transient: f64,
    mesh_periods: f64,
) -> (crate::simulation::Simulation, crate::simulation::Recorder) {
    let mut case = file.resolve().unwrap();
    let tm = case.mesh_period();
    case.simulation.transient = transient * tm;
    case.simulation.duration = mesh_periods * tm;
    let sim = case.simulation().unwrap();
    let mut rec = crate::simulation::Recorder::default();
    sim.run(&mut rec)
        .unwrap_or_else(|e| panic!("{}: {e}", case.name));
    (sim, rec)
}

/// Every case file resolves without a warning (but the 17-tooth pinion's undercut, which is
/// what that case is for), round-trips through its resolved table, and runs a few mesh periods
/// to finite DTE.
#[test]
fn every_case_file_resolves_round_trips_and_runs_a_few_mesh_periods() {
    for (source, text) in CASE_FILES {
        let file = CaseFile::parse(text, source).unwrap();
        let (case, warnings) = file
            .resolve_with_warnings()
            .unwrap_or_else(|e| panic!("{source}: {e}"));
        let expected: &[&str] = match *source {
            "cases/pair-17-38.toml" => &["pinion.profile_shift"],
            _ => &[],
        };
        let keys: Vec<&str> = warnings.iter().map(|w| w.key.as_str()).collect();
        assert_eq!(keys, expected, "{source}: {warnings:?}");
        if let Some(w) = warnings.first() {
            assert!(w.message.contains("undercuts the 17-tooth pinion"), "{w}");
            assert!(w.message.contains("contact ratio is unchanged"), "{w}");
        }
        round_trip(&file);
        let (_, rec) = periods_run(&file, 1.0, 4.0);
        let n = case.simulation.samples_per_mesh_period as usize;
        assert_eq!(rec.len(), 4 * n, "{source}");
        assert!(rec.dte().iter().all(|d| d.is_finite()), "{source}");
    }
}

/// Full runs of every case, with their wall times (`cargo test --lib case_runs -- --ignored
/// --nocapture`).
#[test]
#[ignore]
fn case_runs_report_their_wall_times() {
    for (source, text) in CASE_FILES {
        let case = CaseFile::parse(text, source).unwrap().resolve().unwrap();
        let sim = case.simulation().unwrap();
        let mut rec = crate::simulation::Recorder::default();
        let started = std::time::Instant::now();
        let end = sim.run(&mut rec).unwrap();
        let d = rec.dte();
        let (lo, hi) = d
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        println!(
            "{source}: {:.3} s simulated, {} samples, {} steps, {} contact events, DTE {lo:.4e} … {hi:.4e} m in {:.3} s",
            end.end.time,
            rec.len(),
            end.statistics.accepted_steps,
            rec.events.len(),
            started.elapsed().as_secs_f64()
        );
    }
}

/// For the pair format, `Case::simulation` is exactly `Simulation::new` of the pair.
#[test]
fn pair_case_simulation_is_the_pair_simulation() {
    let mut file = CaseFile::paper();
    file.set("pinion.eccentricity=1e-3").unwrap();
    file.set("simulation.duration=0.01").unwrap();
    let case = file.resolve().unwrap();
    assert_eq!(case.format, CaseFormat::Pair);
    assert_eq!(case.drivetrain, Drivetrain::from_pair(pair(&case)));
    let via_case = case.simulation().unwrap();
    let via_pair = crate::simulation::Simulation::new(pair(&case), &case.simulation);
    let (mut a, mut b) = (
        crate::simulation::Recorder::default(),
        crate::simulation::Recorder::default(),
    );
    via_case.run(&mut a).unwrap();
    via_pair.run(&mut b).unwrap();
    assert_eq!(a.dte(), b.dte());
    assert_eq!(case.mesh_period(), pair(&case).mesh_period());
    assert_eq!(case.output_samples(), a.len() as u64);
    // "rest" in the pair format is the nominal rotation undeflected.
    file.set("simulation.initial_state=rest").unwrap();
    assert_eq!(file.resolve().unwrap().start, StartKind::Nominal);
}

/// cases/paper-drivetrain.toml is cases/paper.toml: the same gears and mesh, the balanced load
/// is T1·R2/R1, and the whole DTE agrees to 1e-12 m.
#[test]
fn paper_in_the_drivetrain_format_gives_the_paper_dte() {
    let paper = Case::paper();
    let dt = case_file("paper-drivetrain").resolve().unwrap();
    assert_eq!(dt.format, CaseFormat::Drivetrain);
    assert!(dt.pair.is_none());
    let from_pair = &paper.drivetrain;
    assert_eq!(dt.drivetrain.gears, from_pair.gears);
    assert_eq!(dt.drivetrain.meshes, from_pair.meshes);
    assert_eq!(dt.drivetrain.motors, from_pair.motors);
    let LoadLaw::Balanced { torque } = dt.drivetrain.loads[0].law else {
        panic!("balanced load")
    };
    assert!(close(torque, pair(&paper).output_torque, 1e-14), "{torque}");
    assert_eq!(
        (dt.reference, dt.time_speed),
        (paper.reference, paper.time_speed)
    );
    assert_eq!(dt.start, StartKind::Static);
    assert_eq!(dt.simulation, paper.simulation);
    let run = |c: &Case| {
        let mut rec = crate::simulation::Recorder::default();
        c.simulation().unwrap().run(&mut rec).unwrap();
        rec.dte()
    };
    let (a, b) = (run(&paper), run(&dt));
    assert_eq!(a.len(), 9200);
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-12, "largest DTE difference {worst:e} m");
}

/// Senses, ratios, shafts from diameter/length/G and the balanced torque of the two-stage box.
#[test]
fn two_stage_senses_ratios_shafts_and_balanced_load() {
    let case = case_file("two-stage").resolve().unwrap();
    let a = case.assembly().unwrap();
    let dt = &case.drivetrain;
    let k = &a.kinematics;
    let gear = |n: &str| BodyRef::Gear(dt.gears.iter().position(|g| g.name == n).unwrap());
    // Elements in file order, not alphabetical: the first motor drives, the first mesh is the grid's.
    let names: Vec<&str> = dt.gears.iter().map(|g| g.name.as_str()).collect();
    assert_eq!(names, ["pinion1", "gear1", "pinion2", "gear2"]);
    assert_eq!(dt.rotors[0].name, "motor_rotor");
    assert_eq!(k.root, BodyRef::Rotor(0));
    let (i1, i2) = (21.0 / 67.0, 19.0 / 71.0);
    for (body, sense, ratio) in [
        (gear("pinion1"), 1, 1.0),
        (gear("gear1"), -1, i1),
        (gear("pinion2"), -1, i1),
        (gear("gear2"), 1, i1 * i2),
        (BodyRef::Rotor(1), 1, i1 * i2),
    ] {
        assert_eq!(k.sense(body), sense, "{body:?}");
        assert!(close(k.ratio(body), ratio, 1e-14), "{body:?}");
    }
    let s = &dt.shafts[1];
    let expected = 80e9 * PI * 0.055f64.powi(4) / (32.0 * 0.12);
    assert!(close(s.stiffness, expected, 1e-14), "{}", s.stiffness);
    assert_eq!(dt.shafts[0].stiffness, 8.0e4);
    assert!(matches!(dt.motors[0].law, MotorLaw::Pi { .. }));
    assert_eq!(case.time_speed, rad_per_s(1480.0));
    // A constant-torque motor with a balanced load: the torque through both stages.
    let balanced = case_with(
        "two-stage",
        &[
            "motors.drive.model=constant_torque",
            "loads.process.model=balanced",
        ],
    );
    let mut table = balanced.table().clone();
    let motor = table["motors"]["drive"].as_table_mut().unwrap();
    for key in ["speed_rpm", "kp", "ki", "torque_limit"] {
        motor.remove(key);
    }
    motor.insert("torque".into(), Value::Float(126.0));
    motor.insert("initial_speed_rpm".into(), Value::Float(1480.0));
    table["loads"]["process"]
        .as_table_mut()
        .unwrap()
        .remove("torque");
    let text = toml::to_string(&table).unwrap();
    let c = CaseFile::parse(&text, "balanced.toml")
        .unwrap()
        .resolve()
        .unwrap();
    let LoadLaw::Balanced { torque } = c.drivetrain.loads[0].law else {
        panic!()
    };
    assert!(close(torque, 126.0 / (i1 * i2), 1e-13), "{torque}");
    assert_eq!(c.time_speed, rad_per_s(1480.0));
}

/// An induction motor: from rest the reference is 0 (or `initial_speed_rpm`); a static start
/// runs at the operating point, where the motor torque balances the reflected load.
#[test]
fn induction_motor_reference_is_the_operating_point_of_a_static_start() {
    let rest = case_file("runup").resolve().unwrap();
    assert_eq!(rest.start, StartKind::Rest);
    assert_eq!(rest.reference.speed, 0.0);
    let given = case_with("runup", &["motors.motor.initial_speed_rpm=1400"]);
    assert_eq!(given.resolve().unwrap().reference.speed, rad_per_s(1400.0));
    let static_start = case_with("runup", &["simulation.initial_state=static"]);
    let case = static_start.resolve().unwrap();
    assert_eq!(case.start, StartKind::Static);
    let w = case.reference.speed;
    let dt = &case.drivetrain;
    let q = 20.0 / 41.0;
    let load = q * dt.loads[0].law.torque_at(q * w);
    let motor = dt.motors[0].law.torque_at(w).unwrap();
    assert!((motor - load).abs() < 1e-9 * load, "{motor} vs {load}");
    let rpm = w * 60.0 / (2.0 * PI);
    assert!((1450.0..1500.0).contains(&rpm), "{rpm} rpm");
    // The static start is static: a short run stays at the operating point.
    let (sim, rec) = periods_run(&static_start, 0.0, 20.0);
    let y = &rec.sample(rec.len() - 1).state;
    let speed = sim.assembly.body_speed(0, rec.times()[rec.len() - 1], y);
    assert!((speed - w).abs() < 1e-3 * w, "{speed} vs {w}");
    // The run-up from rest ends at the same operating point.
    let mut rec = crate::simulation::Recorder::default();
    let sim = rest.simulation().unwrap();
    sim.run(&mut rec).unwrap();
    let last = rec.len() - 1;
    let speed = sim
        .assembly
        .body_speed(0, rec.times()[last], rec.sample(last).state);
    assert!(
        (speed - w).abs() < 2e-3 * w,
        "run-up ends at {speed}, operating point {w}"
    );
}

/// A drivetrain mesh with the energy model reads the two gears' blanks: the paper pair gives
/// the stiffness of cases/paper-energy.toml; tooth-geometry errors name the drivetrain's keys.
#[test]
fn drivetrain_energy_mesh_reads_the_gear_blanks() {
    let sets = [
        "meshes.mesh.model=energy",
        "gears.pinion.face_width=0.020",
        "gears.pinion.bore_diameter=0.020",
        "gears.gear.face_width=0.020",
        "gears.gear.bore_diameter=0.040",
    ];
    let dt = case_with("paper-drivetrain", &sets).resolve().unwrap();
    let energy = energy_file().resolve().unwrap();
    assert_eq!(dt.drivetrain.meshes[0].stiffness, pair(&energy).stiffness);
    assert_eq!(dt.drivetrain.meshes[0].geometry, pair(&energy).geometry);
    assert_eq!(dt.energy, energy.energy);
    let bad = |extra: &str| {
        let mut all = sets.to_vec();
        all.push(extra);
        case_with("paper-drivetrain", &all)
            .resolve()
            .map(|_| ())
            .unwrap_err()
    };
    let e = bad("gears.pinion.cutter_tip_radius_coefficient=0.5");
    assert_eq!(e.key(), Some("gears.pinion.cutter_tip_radius_coefficient"));
    assert!(
        e.to_string()
            .starts_with("in meshes.mesh (\"pinion\" is its driver gears.pinion"),
        "{e}"
    );
    let e = bad("gears.gear.dedendum_coefficient=1.3").to_string();
    assert!(
        e.contains("gears.gear.dedendum_coefficient")
            && e.contains("gears.pinion.dedendum_coefficient = 1.25"),
        "{e}"
    );
    let e = bad("gears.gear.bore_diameter=0.12");
    assert_eq!(e.key(), Some("gears.gear.bore_diameter"));
}

/// A table load: CSV `speed_rpm,torque` relative to the case file, speeds in rad/s.
#[test]
fn load_table_is_read_relative_to_the_case_file() {
    let dir = tempfile::tempdir().unwrap();
    let text = drivetrain_text(&[
        (
            "model = \"balanced\"",
            "model = \"table\"\ntable_file = \"torque.csv\"",
        ),
        ("phase = \"time\"", "phase = \"angle\""),
    ]);
    let path = dir.path().join("case.toml");
    std::fs::write(&path, text).unwrap();
    let write = |csv: &str| std::fs::write(dir.path().join("torque.csv"), csv).unwrap();
    write("# brake\nspeed_rpm, torque\n0, 90\n1500, 100 # rated\n3000,120\n");
    let case = CaseFile::read(&path).unwrap().resolve().unwrap();
    let LoadLaw::Table { speeds, torques } = &case.drivetrain.loads[0].law else {
        panic!("a table load")
    };
    assert_eq!(speeds, &[0.0, rad_per_s(1500.0), rad_per_s(3000.0)]);
    assert_eq!(torques, &[90.0, 100.0, 120.0]);
    for (csv, needle) in [
        ("speed_rpm,torque\n0,90\n0,100\n", "line 3"),
        ("rpm,torque\n0,90\n", "header"),
        ("speed_rpm,torque\n", "no rows"),
        ("speed_rpm,torque\n0,x\n", "two numbers"),
    ] {
        write(csv);
        let e = CaseFile::read(&path).unwrap().resolve().unwrap_err();
        assert_eq!(e.key(), Some("loads.load.table_file"), "{e}");
        assert!(e.to_string().contains(needle), "{e}");
    }
}

/// `--set` and sweeps address element keys as `table.NAME.key`; integer keys stay integers.
#[test]
fn set_and_sweeps_address_element_keys() {
    let mut f = case_file("paper-drivetrain");
    f.set("gears.pinion.eccentricity=3e-3").unwrap();
    f.set("motors.motor.torque=60").unwrap();
    let c = f.resolve().unwrap();
    assert_eq!(c.drivetrain.gears[0].eccentricity, 3e-3);
    assert_eq!(
        c.drivetrain.motors[0].law,
        MotorLaw::ConstantTorque { torque: 60.0 }
    );
    f.set_number("gears.pinion.teeth", 25.0).unwrap();
    assert_eq!(f.table()["gears"]["pinion"]["teeth"], Value::Integer(25));
    assert_eq!(f.resolve().unwrap().drivetrain.gears[0].teeth, 25);
    f.set_number("gears.pinion.mass", 1.0).unwrap();
    assert_eq!(f.table()["gears"]["pinion"]["mass"], Value::Float(1.0));
    let inertia = f.get_f64("gears.gear.inertia").unwrap();
    assert!(close(inertia, 0.5 * 0.37 * 0.058_75 * 0.058_75, 1e-14));
    assert_eq!(f.get_f64("meshes.mesh.damping_ratio"), Some(0.1));
    assert_eq!(f.get_f64("meshes.mesh.model"), None);
    let mut pi = case_file("paper-pi");
    pi.set("motors.drive.speed_rpm=20000").unwrap();
    assert_eq!(pi.resolve().unwrap().reference.speed, rad_per_s(20000.0));
    let mut two = case_file("two-stage");
    two.set("shafts.input.stiffness=1e5").unwrap();
    assert_eq!(two.resolve().unwrap().drivetrain.shafts[0].stiffness, 1e5);
    // pair-format sweeps keep integer teeth too.
    let mut p = CaseFile::paper();
    p.set_number("pinion.teeth", 24.0).unwrap();
    assert_eq!(p.table()["pinion"]["teeth"], Value::Integer(24));
}

/// A value outside its usual range resolves, with a warning naming the key, the value and the
/// range.
#[test]
fn implausible_values_resolve_with_a_warning() {
    let mut f = CaseFile::paper();
    f.set("geometry.module=2.5").unwrap();
    let (_, warnings) = f.resolve_with_warnings().unwrap();
    assert_eq!(
        warnings.iter().map(|w| w.message.as_str()).collect::<Vec<_>>(),
        ["geometry.module = 2.5 m is outside the usual range 0.0002 … 0.05 m for gears (did you mean millimetres?)"]
    );
    assert_eq!(warnings[0].key, "geometry.module");
    let mut f = CaseFile::paper();
    f.set("geometry.pressure_angle_deg=0.35").unwrap();
    f.set("mesh.model=constant").unwrap(); // ε > 2 at so small an angle
    f.set("mesh.damping_ratio=0.5").unwrap();
    let (_, w) = f.resolve_with_warnings().unwrap();
    let text: Vec<String> = w.iter().map(|w| w.to_string()).collect();
    assert!(
        text[0].contains("geometry.pressure_angle_deg = 0.35 deg")
            && text[0].contains("not radians"),
        "{text:?}"
    );
    assert_eq!(
        text[1],
        "mesh.damping_ratio = 0.5 is outside the usual range 0 … 0.2 for gear meshes"
    );
    let drivetrain = case_with(
        "paper-drivetrain",
        &[
            "gears.pinion.module=2.5",
            "gears.gear.module=2.5",
            "gears.pinion.teeth=600",
        ],
    );
    let (_, w) = drivetrain.resolve_with_warnings().unwrap();
    let keys: Vec<&str> = w.iter().map(|w| w.key.as_str()).collect();
    assert_eq!(
        keys,
        [
            "gears.pinion.teeth",
            "gears.pinion.module",
            "gears.gear.module"
        ]
    );
    assert!(Case::paper().pair_for("x").is_ok());
}

/// A drivetrain-format case where a pair-format one is needed: the command says so.
#[test]
fn pair_commands_refuse_a_drivetrain_case() {
    let c = case_file("two-stage").resolve().unwrap();
    let e = c.pair_for("geardyn paper").unwrap_err().to_string();
    assert!(e.contains("geardyn paper needs a pair-format case"), "{e}");
}

/// The paper drivetrain with `edit` applied to its text (a replacement, or text appended).
fn drivetrain_text(edits: &[(&str, &str)]) -> String {
    let mut text = include_str!("../../../../cases/paper-drivetrain.toml").to_string();
    for (from, to) in edits {
        if from.is_empty() {
            text.push_str(to);
        } else {
            assert!(text.contains(from), "{from:?}");
            text = text.replacen(from, to, 1);
        }
    }
    text
}

/// Bad drivetrain inputs: each error names the key (and the value or the rule).
#[test]
fn bad_drivetrain_inputs_name_the_key() {
    let idler = "\n[gears.idler]\nteeth = 31\nmass = 0.3\nmodule = 2.5e-3\npressure_angle_deg = 20\nbearing_stiffness = 1e8\nbearing_damping = 1e3\n";
    let loop3 = "\n[meshes.m2]\ndriver = \"gear\"\ndriven = \"idler\"\n[meshes.m3]\ndriver = \"idler\"\ndriven = \"pinion\"\n";
    let induction = "model = \"induction\"\nsynchronous_speed_rpm = 3000.0\nbreakdown_torque = 200.0\nbreakdown_slip = 0.2\n";
    #[rustfmt::skip]
    let cases: Vec<(String, &str, &str)> = vec![
        // References to a missing element or one of the wrong kind.
        (drivetrain_text(&[("on = \"pinion\"", "on = \"nope\"")]), "motors.motor.on", "names no element; it must name a body (a gear or a rotor) of this case: gears pinion, gear; no rotors"),
        (drivetrain_text(&[("driver = \"pinion\"", "driver = \"motor\"")]), "meshes.mesh.driver", "it names [motors.motor]; it must name a gear"),
        (drivetrain_text(&[("on = \"gear\"", "on = \"mesh\"")]), "loads.load.on", "[meshes.mesh]"),
        (drivetrain_text(&[("", "\n[shafts.s]\nbetween = [\"pinion\"]\nstiffness = 1e3\n")]), "shafts.s.between", "exactly two"),
        (drivetrain_text(&[("", "\n[shafts.s]\nbetween = [\"pinion\", \"pinion\"]\nstiffness = 1e3\n")]), "shafts.s.between", "same body twice"),
        (drivetrain_text(&[("[simulation]\ntransient", "[simulation]\ngrid_mesh = \"load\"\ntransient")]), "simulation.grid_mesh", "it must name a mesh"),
        // Names.
        (drivetrain_text(&[("", "\n[rotors.pinion]\ninertia = 1e-3\n")]), "rotors.pinion", "must be unique across all elements"),
        (drivetrain_text(&[("[loads.load]", "[loads.\"a b\"]")]), "loads.\"a b\"", "A–Z, a–z, 0–9, _ and -"),
        // Formats.
        (drivetrain_text(&[("", "\n[bearings]\nstiffness = 1e8\n")]), "[bearings]", "drivetrain-format sections ([system], [gears.pinion]"),
        (drivetrain_text(&[("", "\n[mesh]\nbacklash = 1e-5\n")]), "pair-format sections ([mesh])", "write it in one format"),
        (CaseFile::paper().table().to_string() + "[simulation.x]\n", "simulation.x", "unknown key"),
        (PAPER_TOML.replace("[simulation]", "[simulation]\ngrid_mesh = \"mesh\""), "simulation.grid_mesh", "drivetrain-format key"),
        // Senses and topology.
        (drivetrain_text(&[("", idler), ("", loop3)]), "meshes.m2", "closes a loop that contradicts the senses"),
        (drivetrain_text(&[("", idler)]), "gears.idler", "is not connected to gears.pinion"),
        (drivetrain_text(&[("", "\n[shafts.s]\nbetween = [\"pinion\", \"gear\"]\nstiffness = 1e3\n")]), "gears.gear", "closes a loop"),
        (drivetrain_text(&[("driven = \"gear\"", "driven = \"pinion\"")]), "meshes.mesh.driven", "two different gears"),
        // One involute pair per mesh.
        (drivetrain_text(&[("module = 2.5e-3                     # the same", "module = 3e-3 #")]), "gears.gear.module", "differs from gears.pinion.module = 0.0025"),
        (drivetrain_text(&[("pressure_angle_deg = 20.0\naddendum_coefficient = 1.0\neccentricity = 0.0                  # ρ2", "pressure_angle_deg = 25.0\naddendum_coefficient = 1.0\neccentricity = 0.0 #")]), "gears.gear.pressure_angle_deg", "gears.pinion.pressure_angle_deg"),
        // Mesh phase and motors.
        (drivetrain_text(&[("model = \"constant_torque\"\ntorque = 50.0                       # T1 [N·m], Table 1\ninitial_speed_rpm = 3000.0", induction), ("model = \"balanced\"", "model = \"constant\"\ntorque = 102.0")]), "meshes.mesh.phase", "use phase = \"angle\""),
        (drivetrain_text(&[("torque = 50.0", "torque = 50.0\nramp_to_rpm = 4000.0\nramp_time = 0.1")]), "motors.motor.ramp_to_rpm", "applies only with motors.motor.model = \"constant_speed\" or \"pi\"; this case has motors.motor.model = \"constant_torque\""),
        (drivetrain_text(&[("initial_speed_rpm = 3000.0", "")]), "motors.motor.initial_speed_rpm", "no speed of its own"),
        (drivetrain_text(&[("model = \"constant_torque\"", "model = \"pi\"\nspeed_rpm = 3000.0\nkp = 0.1\nki = 1.0\ntorque_limit = 100.0"), ("torque = 50.0                       # T1 [N·m], Table 1\ninitial_speed_rpm = 3000.0", "")]), "loads.load.model", "needs constant_torque motors"),
        (drivetrain_text(&[("model = \"constant_torque\"", "model = \"pi\"\nspeed_rpm = 3000.0\nki = 1.0\ntorque_limit = 100.0"), ("torque = 50.0                       # T1 [N·m], Table 1\ninitial_speed_rpm = 3000.0", "")]), "motors.motor.kp", "is missing"),
        (drivetrain_text(&[("model = \"constant_torque\"", "model = \"diesel\"")]), "motors.motor.model", "\"constant_torque\" | \"constant_speed\" | \"induction\" | \"dc\" | \"pi\""),
        (drivetrain_text(&[("model = \"constant_torque\"\ntorque = 50.0                       # T1 [N·m], Table 1\ninitial_speed_rpm = 3000.0", "model = \"induction\"\nsynchronous_speed_rpm = 3000.0\nbreakdown_torque = 20.0\nbreakdown_slip = 0.2\n"), ("model = \"balanced\"", "model = \"constant\"\ntorque = 102.0"), ("phase = \"time\"", "phase = \"angle\"")]), "motors.motor.breakdown_torque", "has no operating point"),
        // Gears.
        (drivetrain_text(&[("teeth = 23", "lateral = false\nteeth = 23")]), "gears.pinion.bearing_stiffness", "applies only with gears.pinion.lateral = true"),
        (drivetrain_text(&[("bearing_stiffness = 6.56e7          # k [N/m] on x and y, Table 1\n", "")]), "gears.pinion.bearing_stiffness", "is missing"),
        (drivetrain_text(&[("teeth = 23", "teeths = 23")]), "gears.pinion.teeths", "allowed keys in [gears.NAME]: teeth, mass"),
        (drivetrain_text(&[("teeth = 23", "teeth = 23\nface_width = 0.02")]), "gears.pinion.face_width", "no mesh of gears.pinion uses the energy model"),
        (drivetrain_text(&[("damping_ratio = 0.10", "damping_ratio = 1.5")]), "meshes.mesh.damping_ratio", "= 1.5 is not allowed: the mesh damping ratio ξ_m [-] must satisfy 0 ≤ value < 1"),
        (drivetrain_text(&[("model = \"rectangular\"", "model = \"constant\"\nfourier_mean = 2e8")]), "meshes.mesh.fourier_mean", "applies only with meshes.mesh.model = \"fourier\" without meshes.mesh.fourier_fit_harmonics"),
        (drivetrain_text(&[("model = \"balanced\"", "model = \"table\"\ntable_file = \"no-such.csv\"")]), "loads.load.table_file", "cannot read"),
        (drivetrain_text(&[("", "\n[shafts.s]\nbetween = [\"pinion\", \"pinion\"]\n")]), "shafts.s.between", "same body"),
        (drivetrain_text(&[("", "\n[rotors.r]\ninertia = 1e-3\n[shafts.s]\nbetween = [\"pinion\", \"r\"]\n")]), "shafts.s.stiffness", "or give diameter, length and shear_modulus"),
        (drivetrain_text(&[("", "\n[rotors.r]\ninertia = 1e-3\n[shafts.s]\nbetween = [\"pinion\", \"r\"]\nstiffness = 1e3\ndiameter = 0.01\n")]), "shafts.s.diameter", "give either shafts.s.stiffness or diameter"),
    ];
    for (text, key, needle) in &cases {
        let message = match CaseFile::parse(text, "bad.toml") {
            Err(e) => e.to_string(),
            Ok(f) => f.resolve().map(|_| ()).unwrap_err().to_string(),
        };
        assert!(
            message.contains(key) && message.contains(needle),
            "expected {key} and {needle:?} in: {message}"
        );
    }
    // --set of a missing element, of an unknown key, of the other format.
    let mut f = case_file("paper-drivetrain");
    let e = f.set("gears.nope.mass=1").unwrap_err();
    assert_eq!(e.key(), Some("gears.nope.mass"));
    assert_eq!(
        e.to_string(),
        "gears.nope.mass addresses [gears.nope], which this case does not have; its gears are: pinion, gear"
    );
    let e = f.set("gears.pinion.massa=1").unwrap_err().to_string();
    assert!(
        e.contains("gears.pinion.massa") && e.contains("[gears.NAME]"),
        "{e}"
    );
    let e = f.set("pinion.mass=1").unwrap_err().to_string();
    assert!(e.contains("pinion.mass is a pair-format key"), "{e}");
    let e = f.set("meshes.mesh=1").unwrap_err().to_string();
    assert!(e.contains("meshes.NAME.mesh"), "{e}");
}

/// The README's key table is the one the key table generates.
#[test]
fn readme_key_table_is_generated_from_the_key_table() {
    let readme = include_str!("../../../../README.md");
    let begin = "<!-- keys:begin -->";
    let end = "<!-- keys:end -->";
    let (_, rest) = readme
        .split_once(begin)
        .expect("README has <!-- keys:begin -->");
    let (table, _) = rest.split_once(end).expect("README has <!-- keys:end -->");
    assert_eq!(
        table.trim(),
        key_table_markdown().trim(),
        "README.md is stale: replace the text between the markers with case::key_table_markdown()"
    );
}

/// Rewrites the README's key table from the key table (`cargo test --lib
/// write_readme_key_table -- --ignored`).
#[test]
#[ignore]
fn write_readme_key_table() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let (head, rest) = readme.split_once("<!-- keys:begin -->").unwrap();
    let (_, tail) = rest.split_once("<!-- keys:end -->").unwrap();
    let text = format!(
        "{head}<!-- keys:begin -->\n\n{}\n\n<!-- keys:end -->{tail}",
        key_table_markdown().trim()
    );
    std::fs::write(path, text).unwrap();
}

/// The key table is consistent: keys unique per section, defaults allowed and usual, choices'
/// defaults among the choices, usual ranges inside the allowed ones.
#[test]
fn key_table_is_consistent() {
    use schema::{Default as D, Kind};
    for (i, k) in schema::KEYS.iter().enumerate() {
        let name = k.pattern();
        assert!(schema::section(k.section).is_some(), "{name}: section");
        assert!(
            schema::KEYS[..i]
                .iter()
                .all(|o| (o.section, o.name) != (k.section, k.name)),
            "{name} twice"
        );
        assert!(!k.what.is_empty() && !k.unit.is_empty(), "{name}");
        if let Some(u) = k.usual {
            assert!(u.lo < u.hi, "{name}: usual range");
            if let Kind::Real(r) = k.kind {
                assert!(
                    r.contains(u.hi) || u.hi == f64::INFINITY,
                    "{name}: usual above allowed"
                );
            }
        }
        match (k.kind, k.default) {
            (Kind::Real(r), D::Real(v)) => {
                assert!(r.contains(v), "{name}: default {v} not allowed");
                if let Some(u) = k.usual {
                    assert!((u.lo..=u.hi).contains(&v), "{name}: default {v} not usual");
                }
            }
            (Kind::Integer(lo, hi), D::Integer(v)) => assert!((lo..=hi).contains(&v), "{name}"),
            (Kind::Choice(c), D::Text(t)) => assert!(c.contains(&t), "{name}"),
            (Kind::Choice(_), D::Required) | (Kind::Bool, D::Bool(_)) => {}
            (Kind::Reals | Kind::Tables(_), D::Empty | D::Derived(_)) => {}
            (_, D::Required | D::Derived(_) | D::Absent(_)) => {}
            (kind, default) => panic!("{name}: {kind:?} with default {default:?}"),
        }
    }
    // The pair file's and docs/model.md's shared meaning: the same damping rule in both formats.
    let a = schema::key_def("mesh", "damping_ratio").unwrap();
    let b = schema::key_def("meshes.m", "damping_ratio").unwrap();
    assert_eq!((a.what, a.kind, a.usual), (b.what, b.kind, b.usual));
}

/// A shaft is given either by its stiffness or by diameter, length and shear modulus; `--set`
/// of one form replaces the other (G·π·d⁴/(32·L) for the derived one).
#[test]
fn set_replaces_a_shafts_other_stiffness_form() {
    let shaft = |f: &CaseFile, name: &str| {
        let case = f.resolve().unwrap();
        let dt = &case.drivetrain;
        dt.shafts.iter().find(|s| s.name == name).unwrap().stiffness
    };
    let given = case_file("two-stage");
    let derived = 80e9 * std::f64::consts::PI * 0.055f64.powi(4) / (32.0 * 0.12);
    assert!((shaft(&given, "intermediate") / derived - 1.0).abs() < 1e-12);
    let set = case_with("two-stage", &["shafts.intermediate.stiffness=1e5"]);
    assert_eq!(shaft(&set, "intermediate"), 1e5);
    assert_eq!(set.get_f64("shafts.intermediate.stiffness"), Some(1e5));
    // The other way: a stiffness-given shaft set by diameter needs its length and modulus too.
    let mut partial = case_with("two-stage", &["shafts.input.diameter=0.04"]);
    let err = partial.resolve().unwrap_err().to_string();
    assert!(err.contains("shafts.input.length"), "{err}");
    partial.set("shafts.input.length=0.25").unwrap();
    partial.set("shafts.input.shear_modulus=80e9").unwrap();
    let k = 80e9 * std::f64::consts::PI * 0.04f64.powi(4) / (32.0 * 0.25);
    assert!((shaft(&partial, "input") / k - 1.0).abs() < 1e-12);
}

/// The keys of an array fault table are the single fault keys, each defined once: the schema's
/// list is exactly `fault`, `fault_tooth` and the keys of each fault type.
#[test]
fn fault_table_keys_are_the_single_fault_keys() {
    let mut by_type: Vec<&str> = vec!["fault", "fault_tooth"];
    by_type.extend(
        super::fault::TYPE_KEYS
            .iter()
            .flat_map(|(_, keys)| keys.iter().copied()),
    );
    assert_eq!(by_type, schema::FAULT_KEYS);
    for section in ["pinion", "gear", "gears"] {
        let d = schema::key_def(section, "faults").unwrap();
        assert_eq!(d.kind, schema::Kind::Tables(schema::FAULT_KEYS));
        for k in schema::FAULT_KEYS {
            assert!(schema::key_def(section, k).is_some(), "{section}.{k}");
        }
    }
}

/// cases/paper-energy.toml with `text` appended (`[[gear.faults]]` tables).
fn energy_with(text: &str) -> CaseFile {
    CaseFile::parse(
        &format!("{PAPER_ENERGY_TOML}\n{text}"),
        "cases/paper-energy.toml",
    )
    .unwrap()
}

fn energy_stiffness(f: &CaseFile) -> StiffnessModel {
    f.resolve().unwrap().pair.unwrap().stiffness
}

/// One `[[gear.faults]]` table is the fault of the single keys, bit for bit; the single keys
/// beside an array are one more fault (the model of the array with both); the resolved table
/// records each table's resolved keys and re-runs the same case.
#[test]
fn fault_array_tables_are_read_as_the_single_keys() {
    let mut single = energy_file();
    for s in [
        "gear.fault=crack",
        "gear.crack_depth=2e-3",
        "gear.fault_tooth=7",
    ] {
        single.set(s).unwrap();
    }
    let array =
        energy_with("[[gear.faults]]\nfault = \"crack\"\ncrack_depth = 2e-3\nfault_tooth = 7\n");
    let k = energy_stiffness(&array);
    assert!(matches!(&k, StiffnessModel::Period(p) if p.period() == 47));
    assert!(k == energy_stiffness(&single));
    let resolved = array.resolved_table().unwrap();
    let t = &resolved["gear"]["faults"][0];
    assert_eq!(t["crack_angle_deg"].as_float(), Some(45.0));
    assert_eq!(t["fault_tooth"].as_integer(), Some(7));
    round_trip(&array);
    let spall = "[[gear.faults]]\nfault = \"spall\"\nfault_tooth = 20\nspall_start = 0.2\nspall_end = 0.7\nspall_width = 4e-3\nspall_depth = 1e-4\n";
    let mut mixed = energy_with(spall);
    for s in [
        "gear.fault=crack",
        "gear.crack_depth=2e-3",
        "gear.fault_tooth=7",
    ] {
        mixed.set(s).unwrap();
    }
    let listed = energy_with(&format!(
        "{spall}[[gear.faults]]\nfault = \"crack\"\ncrack_depth = 2e-3\nfault_tooth = 7\n"
    ));
    assert!(energy_stiffness(&mixed) == energy_stiffness(&listed));
    assert!(energy_stiffness(&mixed) != energy_stiffness(&single));
    round_trip(&mixed);
}

/// Bad keys inside an array table are named with the table's index, the value and what is
/// allowed; the same rules as for the single keys apply.
#[test]
fn bad_fault_array_tables_name_the_table_and_the_key() {
    let crack = "[[gear.faults]]\nfault = \"crack\"\ncrack_depth = 1e-3\n";
    let err = |text: &str| match CaseFile::parse(&format!("{PAPER_ENERGY_TOML}\n{text}"), "c.toml")
    {
        Err(e) => e.to_string(),
        Ok(f) => f.resolve().unwrap_err().to_string(),
    };
    let cases: &[(String, &[&str])] = &[
        (
            format!(
                "{crack}[[gear.faults]]\nfault = \"crack\"\ncrack_depth = -1e-3\nfault_tooth = 3\n"
            ),
            &["gear.faults[1].crack_depth = -0.001", "value ≥ 0"],
        ),
        (
            format!("{crack}[[gear.faults]]\nfault = \"crack\"\ncrak_depth = 1e-3\n"),
            &["unknown key gear.faults[1].crak_depth", "crack_depth"],
        ),
        (
            format!(
                "{crack}[[gear.faults]]\nfault = \"crack\"\ncrack_depth = 9e-3\nfault_tooth = 3\n"
            ),
            &["gear.faults[1].crack_depth = 0.009", "centre line"],
        ),
        (
            format!("{crack}[[gear.faults]]\nfault = \"crack\"\ncrack_depth = 2e-3\n"),
            &[
                "gear.faults[1].fault_tooth = 0",
                "at most one crack",
                "gear.faults[0].fault = \"crack\" is on tooth 0",
            ],
        ),
        (
            format!("{crack}[[gear.faults]]\nfault_tooth = 3\n"),
            &["gear.faults[1].fault is missing"],
        ),
        (
            format!("{crack}[[gear.faults]]\nfault = \"spall\"\ncrack_depth = 1e-3\n"),
            &[
                "gear.faults[1].crack_depth",
                "gear.faults[1].fault = \"crack\"",
            ],
        ),
        (
            format!(
                "{crack}[[gear.faults]]\nfault = \"crack\"\ncrack_depth = 1e-3\nfault_tooth = 47\n"
            ),
            &["gear.faults[1].fault_tooth = 47", "< 47"],
        ),
        (
            "[gear.faults]\nfault = \"crack\"\n".to_string(),
            &["gear.faults", "an array of tables [[gear.faults]]"],
        ),
    ];
    for (text, wants) in cases {
        let e = err(text);
        for want in *wants {
            assert!(e.contains(want), "{text}: expected {want:?} in: {e}");
        }
    }
    // The shorthand and an array table with a crack on one tooth: the error names both.
    let mut f = energy_with(crack);
    f.set("gear.fault=crack").unwrap();
    f.set("gear.crack_depth=2e-3").unwrap();
    let e = f.resolve().unwrap_err().to_string();
    assert!(e.contains("gear.faults[0].fault_tooth = 0"), "{e}");
    assert!(e.contains("gear.fault = \"crack\" is on tooth 0"), "{e}");
    // With a model that has no teeth the array is refused as the single keys are.
    let rect = CaseFile::parse(&format!("{PAPER_TOML}\n{crack}"), "c.toml").unwrap();
    let e = rect.resolve().unwrap_err().to_string();
    assert!(e.contains("gear.faults = [{ fault = \"crack\""), "{e}");
    assert!(e.contains("no mesh") || e.contains("mesh.model"), "{e}");
}

/// `[[gears.NAME.faults]]` acts on the gear's energy mesh as the pair format's array does.
#[test]
fn drivetrain_gear_fault_arrays_act_on_their_energy_mesh() {
    let mut f = case_file("paper-drivetrain");
    for s in [
        "meshes.mesh.model=\"energy\"",
        "gears.pinion.face_width=0.02",
        "gears.pinion.bore_diameter=0.02",
        "gears.gear.face_width=0.02",
        "gears.gear.bore_diameter=0.04",
    ] {
        f.set(s).unwrap();
    }
    let faults: toml::Value = "faults = [{ fault = \"crack\", crack_depth = 2e-3, fault_tooth = 4 }, { fault = \"chipped_tip\", tip_loss = 3e-4, fault_tooth = 30 }]"
        .parse::<toml::Table>()
        .unwrap()["faults"]
        .clone();
    f.set_value("gears.gear.faults", faults).unwrap();
    let dt = f.resolve().unwrap();
    let k = &dt.drivetrain.meshes[0].stiffness;
    let pair = energy_with("[[gear.faults]]\nfault = \"crack\"\ncrack_depth = 2e-3\nfault_tooth = 4\n[[gear.faults]]\nfault = \"chipped_tip\"\ntip_loss = 3e-4\nfault_tooth = 30\n");
    let kp = energy_stiffness(&pair);
    assert!(matches!(k, StiffnessModel::Period(p) if p.period() == 47));
    for i in 0..47 * 40 {
        let u = i as f64 / 40.0;
        assert_eq!(k.stiffness(u), kp.stiffness(u), "u = {u}");
    }
    round_trip(&f);
}

/// `Assembly::state_rate` runs the right-hand side on the smallest of 16, 32 and MAX_STATES
/// entries that holds the state: at states around the static state of every case file (12 to
/// 58 states), its values are bit for bit those on MAX_STATES-entry arrays.
#[test]
fn state_rate_is_the_same_at_every_array_size() {
    use crate::drivetrain::MAX_STATES;
    let planetary = (
        "cases/planetary-train.toml",
        include_str!("../../../../cases/planetary-train.toml"),
    );
    let mut sizes = Vec::new();
    for (source, text) in CASE_FILES.iter().chain([&planetary]) {
        let case = CaseFile::parse(text, source).unwrap().resolve().unwrap();
        let a = case.assembly().unwrap();
        let n = a.n_states;
        sizes.push(n);
        let y0 = a.static_state().unwrap();
        for j in 0..20 {
            // Coordinates and rates nudged off the static state by a few parts in 1e6.
            let y: Vec<f64> = (0..n)
                .map(|i| {
                    y0[i] + 1e-6 * (((i * 7 + j * 13) % 11) as f64 - 5.0) * (1.0 + y0[i].abs())
                })
                .collect();
            let t = 1e-4 * j as f64;
            let mut padded = [0.0; MAX_STATES];
            padded[..n].copy_from_slice(&y);
            let mut want = [0.0; MAX_STATES];
            a.derivatives_into::<MAX_STATES>(t, &padded, &a.modes_at(t, &y), &mut want);
            let got = a.state_rate(t, &y);
            assert_eq!(
                got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                want[..n].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "{source} at state {j}"
            );
        }
    }
    // The cases reach each of the three array sizes.
    assert!(sizes.iter().any(|&n| n <= 16), "{sizes:?}");
    assert!(sizes.iter().any(|&n| (17..=32).contains(&n)), "{sizes:?}");
    assert!(sizes.iter().any(|&n| n > 32), "{sizes:?}");
}

/// DTE of the paper case with `sets` on a short window, and the run's statistics.
fn paper_dte(sets: &[&str]) -> (Vec<f64>, crate::integrator::Statistics, Method) {
    let mut file = CaseFile::paper();
    for s in ["simulation.transient=0.01", "simulation.duration=0.01"]
        .iter()
        .chain(sets)
    {
        file.set(s).unwrap();
    }
    let sim = file.resolve().unwrap().simulation().unwrap();
    let mut rec = crate::simulation::Recorder::with_capacity(0);
    let end = sim.run(&mut rec).unwrap();
    (rec.dte(), end.statistics, sim.settings.method)
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The paper's pair at ρ = 0 is linear between switches: the exact method's DTE equals
/// Dormand–Prince at rtol 1e-12 (atol 1e-17 m) to 1e-15 m — a thousandth of the default
/// tolerances' error — in contact (3000 rpm) and with a separation and re-engagement in every
/// mesh period (25 000 rpm, on the separating branch above the backlash-softened resonance),
/// where the located crossings are the same in number.
#[test]
fn exact_method_equals_tight_dormand_prince_on_the_paper_pair() {
    for speed in ["load.input_speed_rpm=3000", "load.input_speed_rpm=25000"] {
        let (exact, st_exact, m) = paper_dte(&[speed, "simulation.method=exact"]);
        assert_eq!(m, Method::Exact);
        let tight = ["simulation.rtol=1e-12", "simulation.atol=1e-17"];
        let dp5 = "simulation.method=dopri5";
        let (reference, st_ref, _) = paper_dte(&[speed, dp5, tight[0], tight[1]]);
        let (default, _, _) = paper_dte(&[speed, dp5]);
        let err = max_difference(&exact, &reference);
        let err_default = max_difference(&default, &reference);
        assert!(err < 1e-15, "{speed}: exact {err:e}");
        assert!(
            err < 1e-3 * err_default,
            "{speed}: {err:e} vs {err_default:e}"
        );
        assert_eq!(st_exact.events_located, st_ref.events_located, "{speed}");
        assert_eq!(st_exact.rejected_steps, 0);
    }
    let (_, st, _) = paper_dte(&["load.input_speed_rpm=25000", "simulation.method=exact"]);
    assert!(st.events_located >= 90, "{st:?}"); // 2 per mesh period over 96 periods
}

/// `simulation.method = "exact"` on a case that is not linear between switches is refused,
/// naming the key and the reason; `"auto"` takes the exact method where it applies.
#[test]
fn exact_needs_a_linear_case_and_auto_takes_it_where_it_applies() {
    let mut file = CaseFile::paper();
    file.set("simulation.method=exact").unwrap();
    file.set("pinion.eccentricity=3e-3").unwrap();
    let err = file.resolve().unwrap().simulation().unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("simulation.method") && text.contains("eccentricity"),
        "{text}"
    );
    for (sets, want) in [
        (vec![], Method::Exact),
        (vec!["pinion.eccentricity=3e-3"], Method::Dopri5),
        (vec!["mesh.phase=angle"], Method::Dopri5),
        (vec!["mesh.model=constant"], Method::Exact),
    ] {
        let mut file = CaseFile::paper();
        file.set("simulation.method=auto").unwrap();
        for s in &sets {
            file.set(s).unwrap();
        }
        let sim = file.resolve().unwrap().simulation().unwrap();
        assert_eq!(sim.settings.method, want, "{sets:?}");
    }
}

/// `cases/two-stage.toml` with a constant motor torque and a balanced load instead of the PI
/// motor and the constant load torque: a train of a motor rotor, three shafts and two
/// rectangular-wave meshes that is linear between switches (28 states, run in 32-entry arrays).
/// The exact method's DTE equals Dormand–Prince at rtol 1e-11 to 2e-15 m (the default
/// tolerances' error is ~1e-13 m), and its end state the reference's to 1e-8 of each state's size
/// (the reference's own error in the slowest rates is ~1e-9 of them).
#[test]
fn exact_method_equals_tight_dormand_prince_on_a_two_stage_train() {
    let text = include_str!("../../../../cases/two-stage.toml");
    let (head, rest) = text.split_once("[motors.drive]").unwrap();
    let (_, tail) = rest.split_once("[simulation]").unwrap();
    let linear = format!(
        "{head}[motors.drive]\non = \"motor_rotor\"\nmodel = \"constant_torque\"\ntorque = 130.0\n\
         initial_speed_rpm = 1480.0\n\n[loads.process]\non = \"drum\"\nmodel = \"balanced\"\n\n\
         [simulation]{tail}"
    );
    let run = |sets: &[&str]| {
        let mut file = CaseFile::parse(&linear, "two-stage-linear.toml").unwrap();
        for s in ["simulation.transient=0.01", "simulation.duration=0.02"]
            .iter()
            .chain(sets)
        {
            file.set(s).unwrap();
        }
        let sim = file.resolve().unwrap().simulation().unwrap();
        let mut rec = crate::simulation::Recorder::default();
        let end = sim.run(&mut rec).unwrap();
        (
            rec.dte(),
            end.end.state,
            sim.settings.method,
            sim.n_states(),
        )
    };
    let (exact, end_exact, method, n) = run(&[]);
    assert_eq!((method, n), (Method::Exact, 28));
    let tight = ["simulation.rtol=1e-11", "simulation.atol=1e-16"];
    let (reference, end_ref, ..) = run(&["simulation.method=dopri5", tight[0], tight[1]]);
    assert!(exact.len() > 500);
    let err = max_difference(&exact, &reference);
    assert!(err < 2e-15, "{err:e}");
    for (i, (a, b)) in end_exact.iter().zip(&end_ref).enumerate() {
        assert!(
            (a - b).abs() <= 1e-8 * b.abs().max(1e-6),
            "state {i}: {a} vs {b}"
        );
    }
}
