//! Planetary sets on the command line (docs/drivetrain.md §5): `check`, `modes --json` with mode
//! types, `run` with per-mesh columns and load sharing, `phasing`, and bad input (exit code 2,
//! the key named, nothing written).

use std::path::Path;
use std::process::{Command, Output};

fn case(name: &str) -> String {
    format!("{}/cases/{name}.toml", env!("CARGO_MANIFEST_DIR"))
}

fn geardyn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(args)
        .output()
        .expect("cannot start geardyn")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn a_set_alone_has_modes_with_their_types_and_no_time_response() {
    let o = geardyn(&["check", &case("planetary")]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("natural freq. [Hz] 727.3, 727.3"));
    let o = geardyn(&["modes", &case("planetary")]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    let row = table.lines().find(|l| l.contains("1808.")).unwrap();
    assert!(row.contains(" planet "), "{row}");
    let o = geardyn(&["modes", &case("planetary"), "--json"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 21);
    let count = |t: &str| modes.iter().filter(|m| m["type"] == t).count();
    assert_eq!(
        (count("rotational"), count("translational"), count("planet")),
        (6, 12, 3)
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = geardyn(&["run", &case("planetary"), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("[motors.NAME]"),
        "{}",
        text(&o.stderr)
    );
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn a_train_run_writes_every_planet_mesh_and_the_load_sharing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("train");
    let o = geardyn(&[
        "run",
        &case("planetary-train"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let header = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = header.lines().next().unwrap().to_string();
    for col in [
        "dte.stage.sp1",
        "mesh_force.stage.rp4",
        "speed.stage.carrier",
        "x.stage.p2",
        "shaft_torque.carrier",
    ] {
        assert!(header.split(',').any(|c| c == col), "{col} in {header}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let lsf = s["planetary"]["stage"]["load_sharing_factor"]
        .as_f64()
        .unwrap();
    assert!((1.0..1.001).contains(&lsf), "{lsf}");
    // The carrier turns at 1500·z_s/(z_s + z_r) = 300 rpm; the planets at 500 rpm backwards.
    let rpm =
        |b: &str| s["bodies"][b]["speed"]["mean"].as_f64().unwrap() * 60.0 / std::f64::consts::TAU;
    assert!((rpm("stage.carrier") - 300.0).abs() < 2.0);
    assert!((rpm("stage.p1") - 500.0).abs() < 4.0);
}

#[test]
fn phasing_writes_the_harmonics_and_their_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("phasing");
    let o = geardyn(&[
        "phasing",
        &case("planetary-phasing"),
        "--out",
        out.to_str().unwrap(),
        "--harmonics",
        "4",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("harmonics 1, 3 reach the sun's translation"));
    let csv = std::fs::read_to_string(out.join("phasing.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    assert!(
        csv.lines().nth(2).unwrap().starts_with("2,8.295e2,planet,"),
        "{csv}"
    );
    assert!(out.join("phasing.png").exists() && out.join("phasing.svg").exists());
}

#[test]
fn bad_planetary_sets_exit_with_code_2_and_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let no_carrier = {
        let text = std::fs::read_to_string(case("planetary")).unwrap();
        let start = text.find("[planetary.stage.carrier]").unwrap();
        let end = text.find("[planetary.stage.planet]").unwrap();
        let path = dir.path().join("no-carrier.toml");
        std::fs::write(&path, format!("{}{}", &text[..start], &text[end..])).unwrap();
        path.display().to_string()
    };
    let cases: [(&str, &[&str], &str); 11] = [
        (
            "planetary",
            &["planetary.stage.planets=1"],
            "planetary.stage.planets = 1 is not allowed",
        ),
        (
            "planetary",
            &["planetary.stage.ring.base_radius=0.03"],
            "planetary.stage.ring.base_radius = 0.03 is not allowed: the ring's base radius",
        ),
        (
            "planetary-train",
            &["planetary.stage.planets=5"],
            "planetary.stage.planets = 5 is not allowed: neighbouring planets overlap",
        ),
        (
            "planetary-train",
            &["planetary.stage.ring.teeth=81"],
            "planetary.stage.ring.teeth = 81 is not allowed: the set does not close",
        ),
        (
            "planetary-train",
            &["planetary.stage.planets=3"],
            "planetary.stage.planets = 3 is not allowed: equally spaced planets mesh only when",
        ),
        (
            "planetary-train",
            &["loads.brake.on=\"stage.ring\""],
            "which its torsional support holds as the reaction member",
        ),
        (
            "planetary-train",
            &["planetary.stage.carrier_speed_rpm=100"],
            "planetary.stage.carrier_speed_rpm = 100 is not allowed: motors.drive drives the case",
        ),
        (
            "planetary",
            &["planetary.stage.planet_angles_deg=[0, 90, 180]"],
            "planetary.stage.planet_angles_deg = [0, 90, 180] is not allowed: it has 3 values",
        ),
        (
            "planetary",
            &["planetary.stage.sun_mesh_model=\"energy\""],
            "planetary.stage.sun.teeth is missing",
        ),
        (
            "planetary-train",
            &[
                "planetary.stage.ring_mesh_model=\"energy\"",
                "planetary.stage.ring.face_width=0.02",
                "planetary.stage.planet.face_width=0.02",
                "planetary.stage.planet.bore_diameter=0.015",
            ],
            "planetary.stage.ring.addendum_coefficient = 1 is not allowed: in the ring–planet mesh of planetary.stage (\"pinion\" is planetary.stage.ring, \"gear\" planetary.stage.planet): the ring's tip reaches the planet's flank at radius 2.843248e-2 m, below its usable involute (form radius 2.853412e-2 m, where its fillet begins): interference; shorten the ring's teeth to addendum_coefficient ≤ 0.9033",
        ),
        (
            "planetary-train",
            &[
                "planetary.stage.ring_mesh_model=\"energy\"",
                "planetary.stage.ring.bore_diameter=0.3",
            ],
            "planetary.stage.ring.bore_diameter = 0.3 is not allowed: the ring's tooth in the energy model",
        ),
    ];
    for (name, sets, needle) in cases {
        let out = dir.path().join("out");
        let mut args = vec!["run".to_string(), case(name), "--out".into()];
        args.push(out.display().to_string());
        for s in sets {
            args.push("--set".into());
            args.push(s.to_string());
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = geardyn(&args);
        assert_eq!(o.status.code(), Some(2), "{needle}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains(needle),
            "{needle}: {}",
            text(&o.stderr)
        );
        assert!(!Path::new(&out).exists(), "{needle}: nothing is written");
    }
    let o = geardyn(&["check", &no_carrier]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("planetary.stage.carrier.mass"),
        "{}",
        text(&o.stderr)
    );
}
