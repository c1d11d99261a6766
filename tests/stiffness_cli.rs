//! `geardyn run` and `geardyn stiffness` on the energy-model case, end to end through the binary.

mod common;

use std::path::Path;
use std::process::Command;

fn geardyn(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("geardyn runs")
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The energy case runs through `geardyn run`; its stiffer mesh (k̄ ≈ 4.0e8 against the paper's
/// 2.1e8 N/m; 3.4e8 before the tooth root followed the generated trochoid fillet) gives a
/// smaller mean elastic deflection: mean DTE − b0 ≈ F/k̄ within 10 %, k̄ as the run reports it.
#[test]
fn energy_case_runs_end_to_end_and_its_mean_deflection_is_load_over_mean_stiffness() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("energy");
    let o = geardyn(&[
        "run",
        "cases/paper-energy.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "simulation.duration=0.02",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    let mean = s["dte"]["mean"].as_f64().unwrap();
    let force = 50.0 / (28.75e-3 * 20f64.to_radians().cos());
    let deflection = mean - 5e-5;
    let k_mean = s["derived"]["mean_mesh_stiffness"].as_f64().unwrap();
    assert!((3.5e8..4.5e8).contains(&k_mean), "{k_mean}");
    let expected = force / k_mean;
    assert!(
        (deflection / expected - 1.0).abs() < 0.1,
        "deflection {deflection:e}, F/k̄ = {expected:e}"
    );
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.lines().count() > 2000);
}

#[test]
fn stiffness_command_writes_the_curve_its_components_and_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("k");
    let o = geardyn(&[
        "stiffness",
        "cases/paper-energy.toml",
        "--out",
        out.to_str().unwrap(),
        "--samples",
        "200",
        "--compare",
        "cases/paper.toml",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("stiffness.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..3], &["mesh_fraction", "k_total", "pair1_k"]);
    assert_eq!(header.len(), 2 + 2 * 10);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 201);
    let k2 = header.iter().position(|h| *h == "pair2_k").unwrap();
    for r in &rows {
        let v = |i: usize| r[i].parse::<f64>().unwrap();
        // k_total is the sum of the pairs in contact.
        assert!((v(1) - v(2) - v(k2)).abs() <= 1e-6 * v(1), "{r:?}");
    }
    assert_eq!(rows[0][1], rows[200][1], "u = 1 closes the cycle");
    for f in ["stiffness.svg", "stiffness.png"] {
        assert!(out.join(f).metadata().unwrap().len() > 1000, "{f}");
    }
    // A rectangular case: only the two curve columns.
    let o = geardyn(&[
        "stiffness",
        "cases/paper.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let csv = std::fs::read_to_string(out.join("stiffness.csv")).unwrap();
    assert!(
        csv.starts_with("mesh_fraction,k_total\n0,2.5e8\n"),
        "{}",
        &csv[..60]
    );
}

#[test]
fn bad_tooth_geometry_exits_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let o = geardyn(&[
        "stiffness",
        "cases/paper-energy.toml",
        "--out",
        dir.path().to_str().unwrap(),
        "--set",
        "gear.bore_diameter=0.2",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("gear.bore_diameter") && err.contains("0.2"),
        "{err}"
    );
    assert!(!dir.path().join("stiffness.csv").exists());
}

/// A cutter tip radius that does not fit, or a tooth its undercut cuts through: exit 2, the key,
/// the value and what is allowed in the message, no output folder.
#[test]
fn bad_cutter_and_too_thin_tooth_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("k");
    for (sets, key, needle) in [
        (
            &["pinion.cutter_tip_radius_coefficient=0.5"][..],
            "pinion.cutter_tip_radius_coefficient = 0.5",
            "0 ≤ value ≤",
        ),
        (
            &["gear.cutter_tip_radius_coefficient=-0.2"][..],
            "gear.cutter_tip_radius_coefficient",
            "value ≥ 0",
        ),
        (
            &[
                "pinion.teeth=8",
                "pinion.profile_shift=-1.2",
                "pinion.bore_diameter=0.005",
            ][..],
            "pinion.profile_shift = -1.2",
            "no root",
        ),
    ] {
        let mut args = vec!["stiffness", "cases/pair-17-38.toml", "--out"];
        args.push(out.to_str().unwrap());
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = geardyn(&args);
        assert_eq!(o.status.code(), Some(2), "{sets:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(key) && err.contains(needle), "{err}");
        assert!(!out.exists(), "{sets:?}");
    }
}

/// The standard 17/38 pair and a 12-tooth pinion compute, each with its undercut warning; the
/// 12-tooth pinion's path of contact is shortened to its usable involute (ε below the tip-circle
/// value) and the run keeps the flanks in contact.
#[test]
fn undercut_pinions_compute_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    for (teeth, shortened) in [("17", false), ("12", true)] {
        let out = dir.path().join(teeth);
        let set = format!("pinion.teeth={teeth}");
        let o = geardyn(&[
            "run",
            "cases/pair-17-38.toml",
            "--out",
            out.to_str().unwrap(),
            "--set",
            &set,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!(
                "warning: pinion.profile_shift = 0.0 undercuts the {teeth}-tooth pinion"
            )),
            "{err}"
        );
        assert_eq!(err.contains("contact ratio drops"), shortened, "{err}");
        let s = summary(&out);
        let d = &s["derived"];
        let (eps, inv) = (
            d["contact_ratio"].as_f64().unwrap(),
            d["involute_contact_ratio"].as_f64().unwrap(),
        );
        assert!(eps > 1.0 && eps <= inv + 1e-12, "{eps} {inv}");
        assert_eq!(eps < inv - 0.1, shortened, "{eps} {inv}");
        assert_eq!(s["steady_state"]["contact"]["regime"], "no_impact");
    }
}

/// `--mesh NAME` draws one mesh of a drivetrain-format case: here the ring–planet mesh of
/// `cases/planetary-train.toml` with the internal energy model, whose `stiffness.csv` is the
/// model itself to the integrator table's 1e-6; without `--mesh`, or with a name the case does
/// not have, the command exits 2 naming the flag and the meshes, and writes nothing.
#[test]
fn a_drivetrain_mesh_is_drawn_by_name() {
    let energy = [
        "planetary.stage.ring_mesh_model=\"energy\"",
        "planetary.stage.ring.face_width=0.02",
        "planetary.stage.ring.addendum_coefficient=0.85",
        "planetary.stage.planet.face_width=0.02",
        "planetary.stage.planet.bore_diameter=0.015",
    ];
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rp1");
    let mut args = vec![
        "stiffness",
        "cases/planetary-train.toml",
        "--mesh",
        "stage.rp1",
    ];
    args.extend(["--out", out.to_str().unwrap(), "--samples", "200"]);
    for s in &energy {
        args.extend(["--set", s]);
    }
    let o = geardyn(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("stiffness.png").exists() && out.join("stiffness.svg").exists());
    let model = common::train_ring_mesh();
    let csv = std::fs::read_to_string(out.join("stiffness.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("mesh_fraction,k_total"));
    let mut rows = 0;
    for line in lines {
        let (u, k) = line.split_once(',').unwrap();
        let (u, k): (f64, f64) = (u.parse().unwrap(), k.parse().unwrap());
        let want = model.stiffness(u);
        if u < 1.0 {
            assert!((k - want).abs() < 1e-6 * want, "u = {u}: {k} vs {want}");
        }
        rows += 1;
    }
    assert_eq!(rows, 201);

    for (mesh, needle) in [
        (None, "--mesh (not given): case \"planetary-train\" is in the drivetrain format"),
        (Some("stage.rp9"), "--mesh stage.rp9: case \"planetary-train\": there is no mesh \"stage.rp9\"; the meshes are: parallel, stage.sp1"),
    ] {
        let out = dir.path().join("refused");
        let mut args = vec!["stiffness", "cases/planetary-train.toml", "--out", out.to_str().unwrap()];
        if let Some(m) = mesh {
            args.extend(["--mesh", m]);
        }
        let o = geardyn(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "{err}");
        assert!(!out.exists(), "nothing is written");
    }
}
