//! `timeseries.csv` (or `timeseries.npy`): one row per output-grid sample of the kept window,
//! SI units.
//!
//! Columns of a gear pair ([`PairColumns`]): `t` [s], `dte` [m], `dte_rate` [m/s], the 12
//! states (`x1` [m], `y1` [m], `theta1` [rad], `x2`, `y2`, `theta2`, `vx1` [m/s], `vy1`,
//! `omega_t1` [rad/s], `vx2`, `vy2`, `omega_t2`), `mesh_force` [N], `mesh_stiffness` [N/m],
//! `contact` (+1 drive flank, 0 separated, −1 back flank), and the bearing forces
//! `bearing_fx1`, `bearing_fy1`, `bearing_fx2`, `bearing_fy2` [N] (spring + damper force each
//! bearing exerts on its shaft, with the sign of the displacement).
//!
//! The writers are generic over the columns: a [`Columns`] names them and writes one row's
//! values into a [`Cells`] sink, so a model with other degrees of freedom (per-mesh `dte.<mesh>`,
//! per-body `speed.<body>`, …) only supplies its own `Columns`.
//!
//! * CSV: numbers in Rust's shortest round-trip `{:e}` form ([`super::float`]), so a file is
//!   identical from run to run and every value parses back to the same f64.
//! * NPY ([`write_npy_header`], [`NpyCells`]): one little-endian float64 2-D array of shape
//!   (rows, columns), C order — `numpy.load("timeseries.npy")` — with the column names one per
//!   line in `timeseries.columns.txt`. About 8 bytes a number instead of 20, and no formatting:
//!   the fast path for long runs.

use super::float::{push_exp, push_int};
use crate::dynamics::{Equations, STATE_NAMES};
use crate::simulation::Sample;
use std::io::{self, Write};

/// Where one row's values go.
pub trait Cells {
    /// A real number.
    fn num(&mut self, x: f64);
    /// An integer (a code such as the contact state).
    fn int(&mut self, i: i64);
}

/// The columns of a time series of `T`: their names, and the values of one row.
pub trait Columns<T>: Sync {
    /// Column names, in order.
    fn names(&self) -> Vec<String>;
    /// Writes the values of `item`, one per column, in order.
    fn row<C: Cells>(&self, item: &T, cells: &mut C);
}

/// The columns of a gear pair's samples (see the [module docs](self)).
#[derive(Debug, Clone, Copy)]
pub struct PairColumns<'a> {
    /// The equations, for the bearing forces.
    pub equations: &'a Equations,
}

impl Columns<Sample> for PairColumns<'_> {
    fn names(&self) -> Vec<String> {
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
        cols.into_iter().map(String::from).collect()
    }

    #[inline]
    fn row<C: Cells>(&self, s: &Sample, c: &mut C) {
        c.num(s.t);
        c.num(s.mesh.dte);
        c.num(s.mesh.dte_rate);
        for &v in &s.state {
            c.num(v);
        }
        c.num(s.mesh.force);
        c.num(s.mesh.stiffness);
        c.int(s.contact.code() as i64);
        for f in self.equations.bearing_forces(&s.state) {
            c.num(f);
        }
    }
}

/// CSV cells: comma-separated, shortest round-trip `{:e}` numbers.
#[derive(Debug, Default)]
pub struct CsvCells {
    /// The text written so far.
    pub buf: Vec<u8>,
    first: bool,
}

impl CsvCells {
    /// An empty buffer of `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            buf: Vec::with_capacity(capacity),
            first: true,
        }
    }

    #[inline]
    fn sep(&mut self) {
        if !self.first {
            self.buf.push(b',');
        }
        self.first = false;
    }

    /// Ends the row.
    #[inline]
    pub fn end_row(&mut self) {
        self.buf.push(b'\n');
        self.first = true;
    }
}

impl Cells for CsvCells {
    #[inline]
    fn num(&mut self, x: f64) {
        self.sep();
        push_exp(&mut self.buf, x);
    }
    #[inline]
    fn int(&mut self, i: i64) {
        self.sep();
        push_int(&mut self.buf, i);
    }
}

/// NPY cells: little-endian float64 values.
#[derive(Debug, Default)]
pub struct NpyCells {
    /// The bytes written so far.
    pub buf: Vec<u8>,
}

impl Cells for NpyCells {
    #[inline]
    fn num(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    #[inline]
    fn int(&mut self, i: i64) {
        self.num(i as f64);
    }
}

/// The header row of a CSV with these columns.
pub fn header<T>(columns: &impl Columns<T>) -> String {
    columns.names().join(",")
}

/// Writes `items` as CSV: the header row, then one row per item.
pub fn write_csv<T>(w: &mut dyn Write, columns: &impl Columns<T>, items: &[T]) -> io::Result<()> {
    writeln!(w, "{}", header(columns))?;
    let mut cells = CsvCells::with_capacity(1 << 16);
    for chunk in items.chunks(256) {
        cells.buf.clear();
        for item in chunk {
            columns.row(item, &mut cells);
            cells.end_row();
        }
        w.write_all(&cells.buf)?;
    }
    Ok(())
}

/// The NPY 1.0 header of a float64 C-order array of `rows` × `columns`.
pub fn write_npy_header(w: &mut dyn Write, rows: usize, columns: usize) -> io::Result<()> {
    let dict =
        format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {columns}), }}");
    // Magic (6) + version (2) + length (2) + dict + padding + '\n', a multiple of 64 bytes.
    let len = (10 + dict.len() + 1).div_ceil(64) * 64 - 10;
    let mut header = dict.into_bytes();
    header.resize(len - 1, b' ');
    header.push(b'\n');
    w.write_all(b"\x93NUMPY\x01\x00")?;
    w.write_all(&(len as u16).to_le_bytes())?;
    w.write_all(&header)
}

/// Writes `items` as one NPY float64 array (rows × columns).
pub fn write_npy<T>(w: &mut dyn Write, columns: &impl Columns<T>, items: &[T]) -> io::Result<()> {
    write_npy_header(w, items.len(), columns.names().len())?;
    let mut cells = NpyCells::default();
    for chunk in items.chunks(1024) {
        cells.buf.clear();
        for item in chunk {
            columns.row(item, &mut cells);
        }
        w.write_all(&cells.buf)?;
    }
    Ok(())
}

/// `timeseries.columns.txt` next to an NPY file: the column names, one per line.
pub fn column_names_text<T>(columns: &impl Columns<T>) -> String {
    columns.names().iter().map(|n| format!("{n}\n")).collect()
}

/// Characters per number in `timeseries.csv`, separator included: 19.9 on average in the paper
/// case (4 016 363 bytes for 9200 rows of 22 columns), rounded up.
pub const BYTES_PER_NUMBER: u64 = 20;

/// Estimated size [bytes] of a `timeseries.csv` of `rows` rows and `columns` columns.
pub fn estimated_csv_bytes(rows: u64, columns: usize) -> u64 {
    rows.saturating_mul(columns as u64 * BYTES_PER_NUMBER + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Two;
    impl Columns<(f64, i64)> for Two {
        fn names(&self) -> Vec<String> {
            vec!["x".into(), "code".into()]
        }
        fn row<C: Cells>(&self, item: &(f64, i64), c: &mut C) {
            c.num(item.0);
            c.int(item.1);
        }
    }

    #[test]
    fn csv_rows_use_the_exp_form_and_npy_is_a_valid_float64_array() {
        let items = [(5.271504518063e-5, 1), (0.0, 0), (1e8, -1)];
        let mut csv = Vec::new();
        write_csv(&mut csv, &Two, &items).unwrap();
        assert_eq!(
            String::from_utf8(csv).unwrap(),
            "x,code\n5.271504518063e-5,1\n0e0,0\n1e8,-1\n"
        );
        let mut npy = Vec::new();
        write_npy(&mut npy, &Two, &items).unwrap();
        assert_eq!(&npy[..8], b"\x93NUMPY\x01\x00");
        let hlen = u16::from_le_bytes([npy[8], npy[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&npy[10..10 + hlen]).unwrap();
        assert!(
            header.contains("'shape': (3, 2)") && header.ends_with('\n'),
            "{header}"
        );
        let data: Vec<f64> = npy[10 + hlen..]
            .chunks(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect();
        assert_eq!(data, [5.271504518063e-5, 1.0, 0.0, 0.0, 1e8, -1.0]);
    }
}
