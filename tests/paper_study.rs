//! The paper study end to end: it writes every promised file, and its verdicts follow the
//! numbers — a window of partial gear revolutions breaks claim 3, a start-up transient left in
//! the window breaks claim 2.

use geardyn::case::CaseFile;
use geardyn::study::paper::{run_study, Eccentric, StudyConfig, Verdict, WindowPolicy};
use geardyn::study::report::{write_figures_and_data, write_report, CSVS, FIGURES};

/// A short study: one pinion revolution (the gear family rounds up to one gear revolution),
/// three fit levels, three phases.
fn short(sets: &[&str], window: WindowPolicy) -> StudyConfig {
    let mut base = CaseFile::paper();
    base.set("simulation.duration=0.02").unwrap();
    for s in sets {
        base.set(s).unwrap();
    }
    let mut c = StudyConfig::paper(base);
    c.window = window;
    c.fit_levels = vec![1e-3, 3e-3];
    c
}

#[test]
fn study_writes_every_promised_file_and_figures_render_headless() {
    let config = short(&[], WindowPolicy::WholeRevolutions);
    let result = run_study(&config, &|| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    write_figures_and_data(&result, dir.path(), &|| {}).unwrap();
    write_report(&result, dir.path(), Some(1.0)).unwrap();
    for stem in FIGURES {
        for ext in ["svg", "png"] {
            let p = dir.path().join(format!("{stem}.{ext}"));
            let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} missing or empty", p.display());
        }
        let png = std::fs::read(dir.path().join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
    for csv in CSVS
        .iter()
        .chain(&["study.json", "report.md", "report.html"])
    {
        assert!(dir.path().join(csv).is_file(), "{csv} missing");
    }
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    for stem in ["fig3", "fig4", "fig5", "fig6", "spectrum", "eccentric_part"] {
        assert!(
            html.contains(&format!("<img src=\"{stem}.png\"")),
            "{stem} not embedded"
        );
    }
    // The verdict text in the report is the computed one.
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains(result.claims[2].verdict.text()));
    // Whole revolutions: one pinion and one gear revolution.
    let f = &result.families;
    assert_eq!((f[0].revolutions, f[1].revolutions), (1.0, 1.0));
    assert_eq!(f[1].levels[0].dte.len(), 47 * 100);
}

#[test]
fn claim3_fails_for_gear_eccentricity_over_a_partial_revolution() {
    // Whole gear revolutions: β does not move the extremes.
    let whole = run_study(&short(&[], WindowPolicy::WholeRevolutions), &|| {}).unwrap();
    let gear = |r: &geardyn::study::paper::StudyResult| {
        r.families
            .iter()
            .find(|f| f.family == Eccentric::Gear)
            .unwrap()
            .claim3
            .clone()
    };
    assert_ne!(
        gear(&whole).verdict,
        Verdict::DoesNotHold,
        "{}",
        gear(&whole).reason
    );
    // 0.02 s is 0.49 of a gear revolution: the eccentric extremes fall in or out with β.
    let partial = run_study(&short(&[], WindowPolicy::AsGiven), &|| {}).unwrap();
    assert_eq!(
        gear(&partial).verdict,
        Verdict::DoesNotHold,
        "{}",
        gear(&partial).reason
    );
    assert_eq!(partial.claims[2].verdict, Verdict::DoesNotHold);
}

#[test]
fn claim2_fails_when_the_start_up_transient_is_kept() {
    // Start at rest and keep the start-up: the ρ = 0 response is not yet periodic.
    let config = short(
        &["simulation.transient=0", "simulation.initial_state=rest"],
        WindowPolicy::WholeRevolutions,
    );
    let r = run_study(&config, &|| {}).unwrap();
    assert_eq!(
        r.claims[1].verdict,
        Verdict::DoesNotHold,
        "{}",
        r.claims[1].reason
    );
}

#[test]
fn claim2_holds_for_a_constant_mesh_stiffness_through_the_cli() {
    // A constant DTE: its p2p is integration noise (~1e-11 m), so a residual relative to it is
    // of order 1; the absolute floor of 100 × simulation.atol judges it periodic.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(["paper", "--out", out.to_str().unwrap()])
        .args(["--set", "mesh.model=constant"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let study: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let claim2 = &study["claims"][1];
    assert_eq!(claim2["verdict"], "holds", "{}", claim2["reason"]);
    for fam in study["families"].as_array().unwrap() {
        let zero = &fam["levels"][0];
        let residual = zero["mesh_period_residual_m"].as_f64().unwrap();
        assert!(residual < 100.0 * 1e-12, "{residual}");
        assert_eq!(fam["claim2"]["verdict"], "holds");
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("× `simulation.atol`"), "the rule is stated");
}
