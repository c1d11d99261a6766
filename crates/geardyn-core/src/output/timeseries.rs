//! `timeseries.csv` (or `timeseries.npy`): one row per output-grid sample of the kept window,
//! SI units.
//!
//! The columns are a list of [`Column`]s, each naming one quantity of one element.
//!
//! A pair-format case keeps its columns ([`Columns::pair`]): `t` [s], `dte` [m],
//! `dte_rate` [m/s], the 12 states (`x1` [m], `y1` [m], `theta1` [rad], `x2`, `y2`, `theta2`,
//! `vx1` [m/s], `vy1`, `omega_t1` [rad/s], `vx2`, `vy2`, `omega_t2`), `mesh_force` [N],
//! `mesh_stiffness` [N/m], `contact` (+1 drive flank, 0 separated, −1 back flank), and the
//! bearing forces `bearing_fx1`, `bearing_fy1`, `bearing_fx2`, `bearing_fy2` [N] (spring +
//! damper force each bearing exerts on its shaft, with the sign of the displacement).
//!
//! A drivetrain case ([`Columns::drivetrain`], docs/drivetrain.md §3) writes `t`, then per mesh
//! `dte.<mesh>`, `dte_rate.<mesh>`, `mesh_force.<mesh>`, `mesh_stiffness.<mesh>`,
//! `contact.<mesh>`; per body `speed.<body>` [rad/s, total ψ̇] and `theta.<body>` [rad, the
//! vibration angle ψ − r(t)]; per gear with bearings `x.<gear>`, `y.<gear>` [m] and
//! `bearing_fx.<gear>`, `bearing_fy.<gear>` [N] (for a planet of a planetary set: its bearing
//! on the carrier pin, in the carrier's turning axes); `torque.<motor>`, `torque.<load>`,
//! `shaft_torque.<shaft>` [N·m].
//!
//! * CSV: numbers in Rust's shortest round-trip `{:e}` form ([`super::float`]), so a file is
//!   identical from run to run and every value parses back to the same f64.
//! * NPY ([`write_npy_header`], [`NpyCells`]): one little-endian float64 2-D array of shape
//!   (rows, columns), C order — `numpy.load("timeseries.npy")` — with the column names one per
//!   line in `timeseries.columns.txt`. About 8 bytes a number instead of 20, and no formatting:
//!   the fast path for long runs.

use super::float::{push_exp, push_int};
use crate::drivetrain::Assembly;
use crate::dynamics::STATE_NAMES;
use crate::simulation::{Recorder, SampleRef};
use std::io::{self, Write};

/// One column of `timeseries.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantity {
    /// Time [s].
    Time,
    /// State component `i`.
    State(usize),
    /// DTE of mesh `k` [m].
    Dte(usize),
    /// DTE rate of mesh `k` [m/s].
    DteRate(usize),
    /// Transmission error R_a·θ_a − R_b·θ_b of mesh `k` [m] (written for cases with runout).
    Te(usize),
    /// Mesh force of mesh `k` [N].
    MeshForce(usize),
    /// Mesh stiffness of mesh `k` [N/m].
    MeshStiffness(usize),
    /// Contact code of mesh `k` (+1, 0, −1).
    Contact(usize),
    /// Bearing force along x of body `i` [N].
    BearingX(usize),
    /// Bearing force along y of body `i` [N].
    BearingY(usize),
    /// Acceleration of the centre of body `i` along x [m/s²] (`simulation.accelerations`).
    AccelX(usize),
    /// Acceleration of the centre of body `i` along y [m/s²].
    AccelY(usize),
    /// Housing acceleration `accel.housing` [m/s²] (`simulation.housing_frequencies`): the
    /// output of a filter with state, so [`value`] gives NaN and a
    /// [`super::signal::SignalChain`] fills it in, row after row.
    Housing,
    /// Total speed of body `i` [rad/s].
    Speed(usize),
    /// Torque of motor `k` [N·m].
    MotorTorque(usize),
    /// Torque of load `k` [N·m].
    LoadTorque(usize),
    /// Torque of shaft `k` [N·m].
    ShaftTorque(usize),
}

/// A named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Header name.
    pub name: String,
    /// What it holds.
    pub quantity: Quantity,
}

/// The columns of a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns(pub Vec<Column>);

impl Columns {
    fn push(&mut self, name: impl Into<String>, quantity: Quantity) {
        self.0.push(Column {
            name: name.into(),
            quantity,
        });
    }

    /// The columns of a case in `format` assembled as `a`: [`Columns::pair`] or
    /// [`Columns::drivetrain`], with the transmission error `te` (`te.<mesh>`) after each
    /// mesh's DTE rate when a gear has runout.
    pub fn of(format: crate::case::CaseFormat, a: &Assembly) -> Columns {
        Self::with(format, a, false)
    }

    /// [`Columns::of`], and with `accelerations` the acceleration of every gear centre on
    /// bearings at the end: `ax1, ay1, ax2, ay2` (pair format), `ax.<gear>, ay.<gear>`.
    pub fn with(format: crate::case::CaseFormat, a: &Assembly, accelerations: bool) -> Columns {
        let mut c = Self::without_accelerations(format, a);
        if accelerations {
            for (i, body) in a.drivetrain.bodies().enumerate() {
                if a.body_coordinates(i).1.is_none() {
                    continue;
                }
                let (x, y) = match format {
                    crate::case::CaseFormat::Pair => {
                        (format!("ax{}", i + 1), format!("ay{}", i + 1))
                    }
                    crate::case::CaseFormat::Drivetrain => {
                        let label = a.drivetrain.body_label(body);
                        (format!("ax.{label}"), format!("ay.{label}"))
                    }
                };
                c.push(x, Quantity::AccelX(i));
                c.push(y, Quantity::AccelY(i));
            }
        }
        c
    }

    /// The columns of a run of `case` assembled as `a`: [`Columns::with`] its
    /// `simulation.accelerations`, and `accel.housing` last when it has a housing path.
    pub fn for_case(case: &crate::case::Case, a: &Assembly) -> Columns {
        let mut c = Self::with(case.format, a, case.simulation.accelerations);
        if case.simulation.signal.housing.is_some() {
            c.push(super::signal::HOUSING_COLUMN, Quantity::Housing);
        }
        c
    }

    fn without_accelerations(format: crate::case::CaseFormat, a: &Assembly) -> Columns {
        let mut c = match format {
            crate::case::CaseFormat::Pair => Columns::pair(),
            crate::case::CaseFormat::Drivetrain => Columns::drivetrain(a),
        };
        if a.has_runout() {
            for k in (0..a.drivetrain.meshes.len()).rev() {
                let at = c.0.iter().position(|x| x.quantity == Quantity::DteRate(k));
                let name = match format {
                    crate::case::CaseFormat::Pair => "te".to_string(),
                    crate::case::CaseFormat::Drivetrain => {
                        format!("te.{}", a.drivetrain.meshes[k].name)
                    }
                };
                let column = Column {
                    name,
                    quantity: Quantity::Te(k),
                };
                c.0.insert(at.expect("every mesh has a DTE rate") + 1, column);
            }
        }
        c
    }

    /// The pair-format columns of the pair.
    pub fn pair() -> Columns {
        let mut c = Columns(Vec::new());
        c.push("t", Quantity::Time);
        c.push("dte", Quantity::Dte(0));
        c.push("dte_rate", Quantity::DteRate(0));
        for (i, name) in STATE_NAMES.iter().enumerate() {
            c.push(*name, Quantity::State(i));
        }
        c.push("mesh_force", Quantity::MeshForce(0));
        c.push("mesh_stiffness", Quantity::MeshStiffness(0));
        c.push("contact", Quantity::Contact(0));
        c.push("bearing_fx1", Quantity::BearingX(0));
        c.push("bearing_fy1", Quantity::BearingY(0));
        c.push("bearing_fx2", Quantity::BearingX(1));
        c.push("bearing_fy2", Quantity::BearingY(1));
        c
    }

    /// The per-element columns of a drivetrain.
    pub fn drivetrain(a: &Assembly) -> Columns {
        let dt = &a.drivetrain;
        let mut c = Columns(Vec::new());
        c.push("t", Quantity::Time);
        for (k, m) in dt.meshes.iter().enumerate() {
            let n = &m.name;
            c.push(format!("dte.{n}"), Quantity::Dte(k));
            c.push(format!("dte_rate.{n}"), Quantity::DteRate(k));
            c.push(format!("mesh_force.{n}"), Quantity::MeshForce(k));
            c.push(format!("mesh_stiffness.{n}"), Quantity::MeshStiffness(k));
            c.push(format!("contact.{n}"), Quantity::Contact(k));
        }
        let names = a.dof_names();
        for (i, body) in dt.bodies().enumerate() {
            let label = dt.body_label(body);
            c.push(format!("speed.{label}"), Quantity::Speed(i));
            let (psi, lateral) = a.body_coordinates(i);
            c.push(names[psi].clone(), Quantity::State(psi));
            if let Some((x, y)) = lateral {
                c.push(names[x].clone(), Quantity::State(x));
                c.push(names[y].clone(), Quantity::State(y));
                c.push(format!("bearing_fx.{label}"), Quantity::BearingX(i));
                c.push(format!("bearing_fy.{label}"), Quantity::BearingY(i));
            }
        }
        for (k, m) in dt.motors.iter().enumerate() {
            c.push(format!("torque.{}", m.name), Quantity::MotorTorque(k));
        }
        for (k, l) in dt.loads.iter().enumerate() {
            c.push(format!("torque.{}", l.name), Quantity::LoadTorque(k));
        }
        for (k, s) in dt.shafts.iter().enumerate() {
            c.push(format!("shaft_torque.{}", s.name), Quantity::ShaftTorque(k));
        }
        c
    }

    /// Header row.
    pub fn header(&self) -> String {
        self.0
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// The value of `q` in sample `s` of assembly `a`.
pub fn value(a: &Assembly, s: &SampleRef<'_>, q: Quantity) -> f64 {
    match q {
        Quantity::Time => s.t,
        Quantity::State(i) => s.state[i],
        Quantity::Dte(k) => s.meshes[k].dte,
        Quantity::DteRate(k) => s.meshes[k].dte_rate,
        Quantity::Te(k) => a.transmission_error(k, s.state),
        Quantity::MeshForce(k) => s.meshes[k].force,
        Quantity::MeshStiffness(k) => s.meshes[k].stiffness,
        Quantity::Contact(k) => s.meshes[k].contact.code() as f64,
        Quantity::BearingX(i) => a.bearing_force(i, s.state).0,
        Quantity::BearingY(i) => a.bearing_force(i, s.state).1,
        Quantity::AccelX(i) => a.centre_acceleration(i, s.t, s.state).0,
        Quantity::AccelY(i) => a.centre_acceleration(i, s.t, s.state).1,
        Quantity::Housing => f64::NAN,
        Quantity::Speed(i) => a.body_speed(i, s.t, s.state),
        Quantity::MotorTorque(k) => a.motor_torque(k, s.t, s.state, s.meshes),
        Quantity::LoadTorque(k) => a.load_torque(k, s.t, s.state),
        Quantity::ShaftTorque(k) => a.shaft_torque(k, s.state),
    }
}

/// Where one row's values go.
pub trait Cells {
    /// A real number.
    fn num(&mut self, x: f64);
    /// An integer (a code such as the contact state).
    fn int(&mut self, i: i64);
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

    /// Appends to `buf` (cleared first).
    pub fn from_buffer(mut buf: Vec<u8>) -> Self {
        buf.clear();
        Self { buf, first: true }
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

/// The NPY 1.0 header of a float64 C-order array of `rows` × `columns`.
pub fn write_npy_header(w: &mut dyn Write, rows: usize, columns: usize) -> io::Result<()> {
    write_npy_header_of(w, "<f8", &[rows, columns])
}

/// The NPY 1.0 header of a C-order array of NumPy type `descr` (`<f8`, `<f4`, …) and `shape`
/// (`(n,)` for one dimension, as NumPy writes it).
pub fn write_npy_header_of(w: &mut dyn Write, descr: &str, shape: &[usize]) -> io::Result<()> {
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let shape = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // Magic (6) + version (2) + length (2) + dict + padding + '\n', a multiple of 64 bytes.
    let len = (10 + dict.len() + 1).div_ceil(64) * 64 - 10;
    let mut header = dict.into_bytes();
    header.resize(len - 1, b' ');
    header.push(b'\n');
    w.write_all(b"\x93NUMPY\x01\x00")?;
    w.write_all(&(len as u16).to_le_bytes())?;
    w.write_all(&header)
}

impl Columns {
    /// Writes the values of sample `s` into `cells`, one per column (the contact code as an
    /// integer).
    #[inline]
    pub fn row<C: Cells>(&self, a: &Assembly, s: &SampleRef<'_>, cells: &mut C) {
        for c in &self.0 {
            match c.quantity {
                Quantity::Contact(k) => cells.int(s.meshes[k].contact.code() as i64),
                q => cells.num(value(a, s, q)),
            }
        }
    }

    /// Whether each column holds an integer code.
    pub fn integer_columns(&self) -> Vec<bool> {
        self.0
            .iter()
            .map(|c| matches!(c.quantity, Quantity::Contact(_)))
            .collect()
    }

    /// `timeseries.columns.txt` next to an NPY file: the column names, one per line.
    pub fn names_text(&self) -> String {
        self.0.iter().map(|c| format!("{}\n", c.name)).collect()
    }
}

/// Writes the recorded samples as CSV with columns `columns`.
pub fn write_csv(
    w: &mut dyn Write,
    rec: &Recorder,
    assembly: &Assembly,
    columns: &Columns,
) -> io::Result<()> {
    writeln!(w, "{}", columns.header())?;
    let mut cells = CsvCells::with_capacity(1 << 16);
    for s in rec.samples() {
        columns.row(assembly, &s, &mut cells);
        cells.end_row();
        if cells.buf.len() > 1 << 15 {
            w.write_all(&cells.buf)?;
            cells.buf.clear();
        }
    }
    w.write_all(&cells.buf)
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

    #[test]
    fn npy_header_is_a_valid_float64_array_header() {
        let mut npy = Vec::new();
        write_npy_header(&mut npy, 3, 2).unwrap();
        assert_eq!(&npy[..8], b"\x93NUMPY\x01\x00");
        let hlen = u16::from_le_bytes([npy[8], npy[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&npy[10..10 + hlen]).unwrap();
        assert!(
            header.contains("'shape': (3, 2)") && header.ends_with('\n'),
            "{header}"
        );
    }

    #[test]
    fn csv_cells_use_the_exp_form() {
        let mut c = CsvCells::with_capacity(64);
        for (x, k) in [(5.271504518063e-5, 1), (0.0, 0), (1e8, -1)] {
            c.num(x);
            c.int(k);
            c.end_row();
        }
        assert_eq!(
            String::from_utf8(c.buf).unwrap(),
            "5.271504518063e-5,1\n0e0,0\n1e8,-1\n"
        );
    }
}
