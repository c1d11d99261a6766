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
