//! `timeseries.csv`: one row per output-grid sample of the kept window, SI units.
//!
//! Columns: `t` [s], `dte` [m], `dte_rate` [m/s], the 12 states (`x1` [m], `y1` [m],
//! `theta1` [rad], `x2`, `y2`, `theta2`, `vx1` [m/s], `vy1`, `omega_t1` [rad/s], `vx2`, `vy2`,
//! `omega_t2`), `mesh_force` [N], `mesh_stiffness` [N/m], `contact` (+1 drive flank,
//! 0 separated, −1 back flank), and the bearing forces `bearing_fx1`, `bearing_fy1`,
//! `bearing_fx2`, `bearing_fy2` [N] (spring + damper force each bearing exerts on its shaft,
//! with the sign of the displacement). Numbers are written in Rust's shortest round-trip form.

use crate::dynamics::{Equations, STATE_NAMES};
use crate::simulation::Sample;
use std::io::{self, Write};

/// Header row of `timeseries.csv`.
pub fn header() -> String {
    let mut cols = vec!["t", "dte", "dte_rate"];
    cols.extend(STATE_NAMES);
    cols.extend([
        "mesh_force",
        "mesh_stiffness",
        "contact",
        "bearing_fx1",
        "bearing_fy1",
        "bearing_fx2",
        "bearing_fy2",
    ]);
    cols.join(",")
}

/// Writes the samples as CSV.
pub fn write_csv(w: &mut dyn Write, samples: &[Sample], equations: &Equations) -> io::Result<()> {
    writeln!(w, "{}", header())?;
    let mut line = String::with_capacity(512);
    for s in samples {
        use std::fmt::Write as _;
        line.clear();
        let _ = write!(line, "{:e},{:e},{:e}", s.t, s.mesh.dte, s.mesh.dte_rate);
        for v in &s.state {
            let _ = write!(line, ",{v:e}");
        }
        let _ = write!(
            line,
            ",{:e},{:e},{}",
            s.mesh.force,
            s.mesh.stiffness,
            s.contact.code()
        );
        for f in equations.bearing_forces(&s.state) {
            let _ = write!(line, ",{f:e}");
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// Characters per number in `timeseries.csv`, separator included: 19.9 on average in the paper
/// case (4 016 363 bytes for 9200 rows of 22 columns), rounded up.
pub const BYTES_PER_NUMBER: u64 = 20;

/// Estimated size [bytes] of a `timeseries.csv` of `rows` rows and `columns` columns.
pub fn estimated_csv_bytes(rows: u64, columns: usize) -> u64 {
    rows.saturating_mul(columns as u64 * BYTES_PER_NUMBER + 1)
}
