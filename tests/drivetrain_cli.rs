//! `geardyn check` on drivetrain-format cases (the README's case-file table): valid cases, warnings for
//! implausible values, and bad input (exit code 2, the key named).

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

/// `cases/paper-drivetrain.toml` with `from` replaced by `to`, written to `dir/file`.
fn edited(dir: &Path, file: &str, from: &str, to: &str) -> String {
    let original = std::fs::read_to_string(case("paper-drivetrain")).unwrap();
    assert!(original.contains(from), "{from:?}");
    let path = dir.join(file);
    std::fs::write(&path, original.replacen(from, to, 1)).unwrap();
    path.display().to_string()
}

#[test]
fn check_describes_every_drivetrain_case() {
    for name in ["paper-drivetrain", "paper-pi", "two-stage", "runup"] {
        let o = geardyn(&["check", &case(name)]);
        let out = text(&o.stdout);
        assert!(o.status.success(), "{name}: {}", text(&o.stderr));
        assert!(out.contains("drivetrain format) is valid"), "{name}: {out}");
        assert!(out.contains("natural freq."), "{name}: {out}");
        assert!(text(&o.stderr).is_empty(), "{name}: {}", text(&o.stderr));
    }
    // A static start of the induction motor runs at its operating point, which check reports.
    let o = geardyn(&[
        "check",
        &case("runup"),
        "--set",
        "simulation.initial_state=static",
    ]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        out.contains("operating point, where the motor torque balances the loads"),
        "{out}"
    );
}

#[test]
fn implausible_values_warn_but_the_case_is_valid() {
    let o = geardyn(&["check", &case("paper"), "--set", "geometry.module=2.5"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains(
        "warning: geometry.module = 2.5 m is outside the usual range 0.0002 … 0.05 m for gears (did you mean millimetres?)"
    ));
    let o = geardyn(&[
        "check",
        &case("two-stage"),
        "--set",
        "meshes.stage1.damping_ratio=0.5",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("warning: meshes.stage1.damping_ratio = 0.5"));
}

#[test]
fn bad_drivetrains_exit_with_code_2_and_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            edited(
                dir.path(),
                "reference.toml",
                "on = \"pinion\"",
                "on = \"nope\"",
            ),
            "error: motors.motor.on = \"nope\" is not allowed: it names no element",
        ),
        (
            edited(
                dir.path(),
                "mixed.toml",
                "[simulation]",
                "[bearings]\nstiffness = 1e8\n[simulation]",
            ),
            "error: the case mixes pair-format sections ([bearings])",
        ),
        (
            edited(
                dir.path(),
                "unused.toml",
                "phase = \"time\"",
                "phase = \"time\"\nstiffness = 2e8",
            ),
            "error: meshes.mesh.stiffness = 2e8 is not allowed",
        ),
    ];
    for (path, needle) in &cases {
        let o = geardyn(&["check", path]);
        assert_eq!(o.status.code(), Some(2), "{needle}");
        assert!(text(&o.stderr).contains(needle), "{}", text(&o.stderr));
    }
    let o = geardyn(&["check", &case("two-stage"), "--set", "gears.nope.mass=1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("gears.nope.mass addresses [gears.nope], which this case does not have; its gears are: pinion1, gear1, pinion2, gear2"),
        "{}",
        text(&o.stderr)
    );
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Each mesh's steady-state analysis (`meshes.<mesh>.steady_state`) is computed from that
/// mesh's own record; for the one-mesh paper pair it must agree with the grid mesh's streamed
/// analysis (`steady_state`, a separate code path): regime, impacts, dynamic factor, period and
/// the amplitudes at the mesh orders.
#[test]
fn each_mesh_has_its_own_steady_state_analysis() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = geardyn(&[
        "run",
        &case("paper-drivetrain"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = summary(&out);
    let (grid, mesh) = (&s["steady_state"], &s["meshes"]["mesh"]["steady_state"]);
    for key in [
        "regime",
        "impacts",
        "drive_impacts",
        "back_impacts",
        "separated_fraction",
    ] {
        assert_eq!(grid["contact"][key], mesh["contact"][key], "{key}");
    }
    let close = |a: &serde_json::Value, b: &serde_json::Value| {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
    };
    assert!(close(&grid["dynamic_factor"], &mesh["dynamic_factor"]));
    assert_eq!(
        grid["period_mesh_periods"].as_u64().map(|p| p as f64),
        mesh["period_mesh_periods"].as_f64()
    );
    let orders = grid["mesh_orders"].as_array().unwrap();
    assert_eq!(orders.len(), 6);
    for (g, m) in orders.iter().zip(mesh["mesh_orders"].as_array().unwrap()) {
        assert!(close(&g["amplitude_m"], &m["amplitude_m"]), "{g} vs {m}");
    }
    // In the two-stage reducer each mesh's orders are of its own mesh frequency.
    let out2 = dir.path().join("two");
    let o = geardyn(&["run", &case("two-stage"), "--out", out2.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = summary(&out2);
    for m in ["stage1", "stage2"] {
        let fm = s["meshes"][m]["mesh_frequency_hz"].as_f64().unwrap();
        let st = &s["meshes"][m]["steady_state"];
        let first = &st["mesh_orders"][1];
        assert_eq!(first["mesh_order"], 1.0);
        let df = s["steady_state"]["spectrum_resolution_hz"]
            .as_f64()
            .unwrap();
        assert!(
            (first["frequency_hz"].as_f64().unwrap() - fm).abs() <= 0.5 * df + 1e-9,
            "{m}"
        );
    }
}

/// `run --plots` of a run whose speed changes (the induction run-up) adds the speed and torque
/// plot and one order map per mesh; a steady run (the paper pair) does not.
#[test]
fn a_speed_changing_run_gets_speed_torque_and_order_map_plots() {
    let dir = tempfile::tempdir().unwrap();
    for (name, expected) in [("runup", true), ("paper", false)] {
        let out = dir.path().join(name);
        let o = geardyn(&[
            "run",
            &case(name),
            "--out",
            out.to_str().unwrap(),
            "--plots",
        ]);
        assert!(o.status.success(), "{name}: {}", text(&o.stderr));
        assert!(out.join("time_history.png").is_file(), "{name}");
        for f in [
            "speed_torque.png",
            "speed_torque.svg",
            "order_map.stage.png",
        ] {
            assert_eq!(out.join(f).is_file(), expected, "{name}: {f}");
        }
    }
}
