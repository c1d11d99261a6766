//! Cross-check against an independent implementation: the NumPy/SciPy model of
//! `bench/scipy_baseline.py` (its own right-hand side, `solve_ivp` DOP853 piecewise between the
//! stiffness switches, rtol 1e-13 / atol 1e-16). The committed reference
//! `tests/data/scipy_rho1_3mm_dte.csv` is the paper case with ρ1 = 3 mm (every 8th sample of the
//! 9200-sample output grid). geardyn's DTE at its default tolerances must agree to 1e-9 m;
//! measured agreement is ~1e-12 m, the level of geardyn's own tolerance (rtol 1e-8, atol 1e-12).
//!
//! Regenerate the reference with
//! `python3 bench/scipy_baseline.py --reference --rho1 3e-3 --out ref.csv` and keep every 8th row.

mod common;

use geardyn::case::CaseFile;
use geardyn::simulation::{Recorder, Simulation};

fn reference() -> Vec<(usize, f64, f64)> {
    common::reference_rows(include_str!("data/scipy_rho1_3mm_dte.csv"), "k")
}

fn geardyn_dte(sets: &[&str]) -> Recorder {
    let mut file = CaseFile::paper();
    for s in sets {
        file.set(s).unwrap();
    }
    let case = file.resolve().unwrap();
    let mut rec = Recorder::default();
    Simulation::new(case.pair.as_ref().unwrap(), &case.simulation)
        .run(&mut rec)
        .unwrap();
    rec
}

fn max_error(rec: &Recorder, reference: &[(usize, f64, f64)]) -> f64 {
    assert_eq!(rec.len(), 9200);
    reference
        .iter()
        .map(|&(k, t, d)| {
            assert!((rec.sample(k).t - t).abs() < 1e-15, "grid time {k} differs");
            (rec.sample(k).mesh.dte - d).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn eccentric_paper_case_dte_matches_scipy_reference_to_1e_9_m() {
    let reference = reference();
    assert_eq!(reference.len(), 1150);
    let rec = geardyn_dte(&["pinion.eccentricity=3e-3"]);
    let err = max_error(&rec, &reference);
    eprintln!("max |DTE_geardyn - DTE_scipy| = {err:.3e} m (rho1 = 3 mm, default tolerances)");
    assert!(err < 1e-9, "geardyn and SciPy disagree by {err:e} m");
    // At the default tolerances the agreement is far better than required.
    assert!(err < 1e-11, "agreement degraded to {err:e} m");
}

#[test]
fn tight_tolerance_agreement_converges_to_the_scipy_reference() {
    // At rtol 1e-11 the two independent implementations agree to the reference's own accuracy:
    // this would expose a model difference hidden below the default tolerance.
    let reference = reference();
    let rec = geardyn_dte(&[
        "pinion.eccentricity=3e-3",
        "simulation.rtol=1e-11",
        "simulation.atol=1e-15",
    ]);
    let err = max_error(&rec, &reference);
    eprintln!("max |DTE_geardyn - DTE_scipy| = {err:.3e} m (rho1 = 3 mm, rtol 1e-11)");
    assert!(
        err < 1e-13,
        "geardyn and SciPy differ by {err:e} m at tight tolerance"
    );
}
