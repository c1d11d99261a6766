//! Acceleration signals (`simulation.accelerations`): the columns equal the derivative of the
//! velocity columns, and drivetrain cases name them per gear.

use geardyn::case::CaseFile;
use geardyn::output::timeseries::{value, Columns};
use geardyn::simulation::Recorder;

fn case(name: &str, sets: &[&str]) -> geardyn::case::Case {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name);
    let mut f = CaseFile::read(&path).unwrap();
    for s in sets {
        f.set(s).unwrap();
    }
    f.resolve().unwrap()
}

/// With an eccentric pinion (a rotating unbalance, plus the ringing of the start) and a constant
/// mesh stiffness the teeth stay in contact and the motion is smooth, so the acceleration column ax1 (one
/// right-hand-side evaluation per sample) equals the central difference of the velocity column
/// vx1 to its truncation error (Δt²/6 of the third derivative: ~4e-4 of the amplitude for the
/// 10.6 kHz mesh mode at 400 samples per mesh period); likewise ay2 and vy2.
#[test]
fn acceleration_columns_are_the_derivative_of_the_velocities() {
    let c = case(
        "paper.toml",
        &[
            "mesh.model=\"constant\"",
            "simulation.accelerations=true",
            "simulation.samples_per_mesh_period=400",
            "simulation.duration=0.01",
            "simulation.transient=0",
            "pinion.eccentricity=3e-3",
        ],
    );
    let sim = c.simulation().unwrap();
    let columns = Columns::with(c.format, &sim.assembly, c.simulation.accelerations);
    let mut rec = Recorder::default();
    sim.run(&mut rec).unwrap();
    let col = |name: &str| -> Vec<f64> {
        let q = columns.0.iter().find(|x| x.name == name).unwrap().quantity;
        rec.samples().map(|s| value(&sim.assembly, &s, q)).collect()
    };
    let dt = sim.grid(0.0).interval;
    for (a, v) in [("ax1", "vx1"), ("ay2", "vy2")] {
        let (a, v) = (col(a), col(v));
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 1.0, "{scale} m/s²");
        let worst = (1..v.len() - 1)
            .map(|k| ((v[k + 1] - v[k - 1]) / (2.0 * dt) - a[k]).abs())
            .fold(0.0f64, f64::max);
        assert!(worst < 2e-3 * scale, "worst {worst:e} of {scale:e} m/s²");
    }
}

#[test]
fn drivetrain_accelerations_are_named_per_gear_and_off_by_default() {
    let plain = case("two-stage.toml", &[]);
    let a = plain.assembly().unwrap();
    let names = |c: Columns| c.0.into_iter().map(|x| x.name).collect::<Vec<_>>();
    let off = names(Columns::with(
        plain.format,
        &a,
        plain.simulation.accelerations,
    ));
    assert!(!off.iter().any(|n| n.starts_with("ax.")));
    let on = names(Columns::with(plain.format, &a, true));
    for g in a.drivetrain.gears.iter().filter(|g| g.bearing.is_some()) {
        assert!(on.contains(&format!("ax.{}", g.name)), "{on:?}");
        assert!(on.contains(&format!("ay.{}", g.name)), "{on:?}");
    }
    assert_eq!(
        on.len(),
        off.len()
            + 2 * a
                .drivetrain
                .gears
                .iter()
                .filter(|g| g.bearing.is_some())
                .count()
    );
}
