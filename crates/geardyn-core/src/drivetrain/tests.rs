//! Checks of the assembled right-hand side: the paper's pair against docs/model.md's closed-form
//! equations (concentric and eccentric gears, every contact state), and [`Unrolled`] against the
//! assembly it unrolls, bit for bit.

use super::{Assembly, Unrolled};
use crate::case::CaseFile;
use crate::dynamics::GearPair;
use crate::integrator::{HybridSystem, MAX_GUARDS};
use crate::mesh::Contact;

/// The paper's pair with `--set`-style overrides.
fn pair(sets: &[&str]) -> GearPair {
    let mut file = CaseFile::paper();
    for s in sets {
        file.set(s).expect("valid --set");
    }
    file.resolve()
        .expect("valid case")
        .pair
        .expect("a pair-format case")
}

/// Deterministic states around the static state: coordinates spread over ±1e-4 (δ then spans
/// the clearance, so every contact state occurs), rates over ±0.3.
fn states(a: &Assembly) -> Vec<[f64; 12]> {
    let y0 = a.static_state().expect("static state");
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..300)
        .map(|_| {
            let mut y = [0.0; 12];
            for (i, v) in y.iter_mut().enumerate() {
                let scale = if i < 6 { 2e-4 } else { 0.6 };
                *v = y0[i] + scale * uniform();
            }
            y
        })
        .collect()
}

/// docs/model.md §2–3 for the pair as written by hand (the former `dynamics::Equations`), mesh force
/// `fm` given.
fn model_md(p: &GearPair, t: f64, y: &[f64; 12], fm: f64) -> [f64; 12] {
    let (sa, ca) = p.line_of_action_angle().sin_cos();
    let (g1, g2) = (&p.pinion, &p.gear);
    let (b1, b2) = (&p.pinion_bearing, &p.gear_bearing);
    let (w1, w2) = (p.input_speed, p.output_speed());
    let mut fx1 = -fm * sa - b1.damping_x * y[6] - b1.stiffness_x * y[0];
    let mut fy1 = -fm * ca - g1.mass * p.gravity - b1.damping_y * y[7] - b1.stiffness_y * y[1];
    let mut q1 = p.input_torque - fm * g1.base_radius;
    let mut fx2 = fm * sa - b2.damping_x * y[9] - b2.stiffness_x * y[3];
    let mut fy2 = fm * ca - g2.mass * p.gravity - b2.damping_y * y[10] - b2.stiffness_y * y[4];
    let mut q2 = -p.output_torque + fm * g2.base_radius;
    let (s1, c1) = (w1 * t + y[2] + g1.eccentricity_phase).sin_cos();
    let (s2, c2) = (w2 * t + y[5] + g2.eccentricity_phase).sin_cos();
    let (r1, r2) = (g1.eccentricity, g2.eccentricity);
    let cent1 = g1.mass * r1 * (w1 + y[8]).powi(2);
    let cent2 = g2.mass * r2 * (w2 + y[11]).powi(2);
    fx1 += cent1 * c1;
    fy1 += cent1 * s1;
    q1 -= g1.mass * p.gravity * r1 * c1;
    fx2 += cent2 * c2;
    fy2 -= cent2 * s2;
    q2 += g2.mass * p.gravity * r2 * c2;
    let th1 = (q1 + r1 * (s1 * fx1 - c1 * fy1)) / g1.inertia;
    let th2 = (q2 + r2 * (s2 * fx2 + c2 * fy2)) / g2.inertia;
    let mut dy = [0.0; 12];
    dy[..6].copy_from_slice(&y[6..]);
    dy[6] = fx1 / g1.mass + r1 * s1 * th1;
    dy[7] = fy1 / g1.mass - r1 * c1 * th1;
    dy[8] = th1;
    dy[9] = fx2 / g2.mass + r2 * s2 * th2;
    dy[10] = fy2 / g2.mass + r2 * c2 * th2;
    dy[11] = th2;
    dy
}

/// docs/model.md's mesh force: δ, δ̇ by hand, stiffness of the mode's segment.
fn model_md_force(p: &GearPair, y: &[f64; 12], contact: Contact, k: f64) -> f64 {
    let (sa, ca) = p.line_of_action_angle().sin_cos();
    let (r1, r2) = (p.pinion.base_radius, p.gear.base_radius);
    let dte = (y[0] - y[3]) * sa + (y[1] - y[4]) * ca + r1 * y[2] - r2 * y[5];
    let rate = (y[6] - y[9]) * sa + (y[7] - y[10]) * ca + r1 * y[8] - r2 * y[11];
    p.mesh.force(contact, dte, rate, k, p.mesh.damping(k))
}

fn assert_close(what: &str, got: &[f64; 12], want: &[f64; 12]) {
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..12 {
        let tol = 1e-11 * scale + 1e-12 * want[i].abs();
        assert!(
            (got[i] - want[i]).abs() <= tol,
            "{what}: component {i}: {} vs docs/model.md {} (tolerance {tol:e})",
            got[i],
            want[i]
        );
    }
}

#[test]
fn the_assembled_pair_is_model_md() {
    for sets in [
        &[][..],
        &["pinion.eccentricity=1e-3", "gear.eccentricity=3e-3"][..],
        &[
            "pinion.eccentricity=2e-3",
            "gear.eccentricity=1e-3",
            "pinion.eccentricity_phase_deg=40",
            "gear.eccentricity_phase_deg=-75",
            "mesh.phase=angle",
        ][..],
    ] {
        let p = pair(sets);
        let a = Assembly::of_pair(&p);
        let mut seen = [0; 3];
        for (j, y) in states(&a).iter().enumerate() {
            let t = 1e-4 * j as f64;
            let modes = a.modes_at(t, y);
            let mode = &modes.meshes()[0];
            seen[(mode.contact.code() + 1) as usize] += 1;
            let mut dy = [0.0; 12];
            HybridSystem::<12>::derivatives(&a, t, y, &modes, &mut dy);
            let fm = model_md_force(&p, y, mode.contact, mode.segment.constant_stiffness);
            assert_close(
                &format!("{sets:?} at state {j}"),
                &dy,
                &model_md(&p, t, y, fm),
            );
        }
        assert!(seen.iter().all(|&n| n > 0), "every contact state: {seen:?}");
    }
}

/// [`Unrolled`] with `P` plain and `L` other gears gives the assembly's derivatives, guards and
/// mode end, bit for bit, for the pair with `sets`.
fn check_unrolled<const P: usize, const L: usize>(sets: &[&str]) {
    let a = Assembly::of_pair(&pair(sets));
    let u = Unrolled::<1, P, L>::new(&a).expect("the pair unrolls");
    for (j, y) in states(&a).iter().enumerate() {
        let t = 3e-5 * j as f64;
        let modes = a.modes_at(t, y);
        let (mut dy_a, mut dy_u) = ([0.0; 12], [0.0; 12]);
        HybridSystem::<12>::derivatives(&a, t, y, &modes, &mut dy_a);
        u.derivatives(t, y, &modes, &mut dy_u);
        assert_eq!(
            dy_a.map(f64::to_bits),
            dy_u.map(f64::to_bits),
            "{sets:?} {j}"
        );
        let (mut g_a, mut g_u) = ([0.0; MAX_GUARDS], [0.0; MAX_GUARDS]);
        let n = HybridSystem::<12>::guards(&a, t, y, &modes, &mut g_a);
        assert_eq!(n, u.guards(t, y, &modes, &mut g_u));
        assert_eq!(g_a[..n], g_u[..n]);
        assert_eq!(
            HybridSystem::<12>::mode_end_time(&a, &modes).to_bits(),
            HybridSystem::<12>::mode_end_time(&u, &modes).to_bits()
        );
    }
}

#[test]
fn unrolled_is_the_assembly_bit_for_bit() {
    check_unrolled::<2, 0>(&[]);
    check_unrolled::<2, 0>(&["mesh.phase=angle"]);
    check_unrolled::<2, 0>(&["mesh.model=fourier", "mesh.fourier_fit_harmonics=4"]);
    check_unrolled::<2, 0>(&["mesh.model=constant", "load.input_torque=0.5"]);
    check_unrolled::<1, 1>(&["pinion.eccentricity=1e-3", "mesh.phase=angle"]);
    check_unrolled::<1, 1>(&["gear.eccentricity=3e-3", "gear.eccentricity_phase_deg=60"]);
    check_unrolled::<0, 2>(&["pinion.eccentricity=1e-3", "gear.eccentricity=3e-3"]);
}

#[test]
fn only_the_pair_shape_unrolls() {
    let plain = Assembly::of_pair(&pair(&[]));
    assert!(Unrolled::<1, 2, 0>::new(&plain).is_some());
    assert!(Unrolled::<2, 2, 0>::new(&plain).is_none());
    assert!(Unrolled::<1, 1, 1>::new(&plain).is_none());
    let eccentric = Assembly::of_pair(&pair(&["gear.eccentricity=1e-3"]));
    assert!(Unrolled::<1, 2, 0>::new(&eccentric).is_none());
    assert!(Unrolled::<1, 1, 1>::new(&eccentric).is_some());
}
