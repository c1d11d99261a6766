//! The tooth profiles the energy model used, one panel per gear: the involute flanks, the
//! trochoid fillets the cutter's tip radius generates (undercut included), and the base, root,
//! tip and form circles, drawn to scale (equal millimetres along x and y) with the tooth's centre
//! line vertical and its two neighbours.

use crate::mesh::energy::ToothGeometry;
use crate::output::plot::{Figure, Legend, Series};
use std::f64::consts::PI;

/// Points of one tooth turned by `turn` [rad] about the gear centre, in mm: the right flank
/// `flank` (fillet then involute) and its mirror image.
fn turned(flank: &[[f64; 2]], turn: f64, mirror: bool) -> (Vec<f64>, Vec<f64>) {
    let (s, c) = turn.sin_cos();
    flank
        .iter()
        .map(|&[x, y]| {
            let x = if mirror { -x } else { x };
            (1e3 * (x * c + y * s), 1e3 * (-x * s + y * c))
        })
        .unzip()
}

/// A circle of radius `r` [m] over the polar angles `lo … hi` from the centre line, in mm.
fn arc(r: f64, lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    (0..=200)
        .map(|i| lo + (hi - lo) * i as f64 / 200.0)
        .map(|a| (1e3 * r * a.sin(), 1e3 * r * a.cos()))
        .unzip()
}

/// Appends `part` to `(xs, ys)` after a break (NaN) so that pieces stay separate.
fn append(to: &mut (Vec<f64>, Vec<f64>), part: (Vec<f64>, Vec<f64>)) {
    if !to.0.is_empty() {
        to.0.push(f64::NAN);
        to.1.push(f64::NAN);
    }
    to.0.extend(part.0);
    to.1.extend(part.1);
}

/// The panel of one gear's tooth, `aspect` = plot width / plot height [px/px] of its panel.
pub(super) fn figure(name: &str, t: &ToothGeometry, module: f64, aspect: f64) -> Figure {
    let p = &t.profile;
    let y_lo = 1e3 * (t.root_radius - 0.6 * module);
    let y_hi = 1e3 * (t.tip_radius + 1.0 * module);
    let half_x = 0.5 * (y_hi - y_lo) * aspect;
    // Only what lies inside the window: a point outside would be drawn on its border.
    let clip = |(x, y): (Vec<f64>, Vec<f64>)| -> (Vec<f64>, Vec<f64>) {
        x.into_iter()
            .zip(y)
            .map(|(x, y)| {
                if x.abs() <= half_x {
                    (x, y)
                } else {
                    (f64::NAN, f64::NAN)
                }
            })
            .unzip()
    };
    let pitch = 2.0 * PI / t.teeth as f64;
    let flank = p.flank(t.tip_radius, 200);
    let n = flank.len() / 2 + 1; // the fillet's points, then the involute's
    let (mut fillet, mut involute) = ((vec![], vec![]), (vec![], vec![]));
    for k in [-1.0, 0.0, 1.0] {
        for mirror in [false, true] {
            append(&mut fillet, turned(&flank[..n], k * pitch, mirror));
            append(&mut involute, turned(&flank[n - 1..], k * pitch, mirror));
        }
    }
    let tip_half = p.involute_angle(t.tip_radius);
    let (lo, hi) = (-1.6 * pitch, 1.6 * pitch);
    let mut lands = (vec![], vec![]);
    for k in [-1.0, 0.0, 1.0] {
        append(
            &mut lands,
            arc(t.tip_radius, k * pitch - tip_half, k * pitch + tip_half),
        );
        let foot = p.root_half_angle;
        append(
            &mut lands,
            arc(t.root_radius, k * pitch + foot, (k + 1.0) * pitch - foot),
        );
    }
    let circle = |label: String, r: f64, colour: usize| {
        let (x, y) = clip(arc(r, lo, hi));
        Series::line(label, x, y).color(colour)
    };
    let line = |label: &str, pts, colour| {
        let (x, y) = clip(pts);
        Series::line(label, x, y).color(colour)
    };
    let mm = |r: f64| format!("{:.3} mm", 2e3 * r);
    let undercut = match p.undercut {
        Some(u) => format!(
            ", undercut: {:.2} µm of involute height lost",
            u.lost_height * 1e6
        ),
        None => String::new(),
    };

    Figure::new(
        format!(
            "{name}: z = {}, ρ_fP = {:.3} mm{undercut}",
            t.teeth,
            1e3 * p.cutter_tip_radius
        ),
        "x [mm] (across the tooth)",
        "y [mm] (from the gear centre, along the tooth's centre line)",
    )
    .with_series(circle(
        format!("tip circle ⌀ {}", mm(t.tip_radius)),
        t.tip_radius,
        7,
    ))
    .with_series(circle(
        format!("form circle ⌀ {} (involute starts)", mm(p.form_radius)),
        p.form_radius,
        3,
    ))
    .with_series(circle(
        format!("base circle ⌀ {}", mm(t.base_radius)),
        t.base_radius,
        2,
    ))
    .with_series(circle(
        format!("root circle ⌀ {}", mm(t.root_radius)),
        t.root_radius,
        4,
    ))
    .with_series(line("", lands, 0))
    .with_series(line("involute flank", involute, 0))
    .with_series(line("trochoid fillet", fillet, 1))
    .with_x_range(-half_x, half_x)
    .with_y_range(y_lo, y_hi)
    .with_legend(Legend::UpperRight)
}
