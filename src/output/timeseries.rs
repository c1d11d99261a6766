//! `timeseries.csv`: one row per output-grid sample of the kept window, SI units.
//!
//! The columns are a list of [`Column`]s, each naming one quantity of one element.
//!
//! A MODEL.md-format case keeps its columns ([`Columns::pair`]): `t` [s], `dte` [m],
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
//! `bearing_fx.<gear>`, `bearing_fy.<gear>` [N]; `torque.<motor>`, `torque.<load>`,
//! `shaft_torque.<shaft>` [N·m].
//!
//! Numbers are written in Rust's shortest round-trip form: a file is identical from run to run.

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

    /// The MODEL.md-format columns of the pair.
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
        Quantity::MeshForce(k) => s.meshes[k].force,
        Quantity::MeshStiffness(k) => s.meshes[k].stiffness,
        Quantity::Contact(k) => s.meshes[k].contact.code() as f64,
        Quantity::BearingX(i) => a.bearing_force(i, s.state).0,
        Quantity::BearingY(i) => a.bearing_force(i, s.state).1,
        Quantity::Speed(i) => a.body_speed(i, s.t, s.state),
        Quantity::MotorTorque(k) => a.motor_torque(k, s.t, s.state, s.meshes),
        Quantity::LoadTorque(k) => a.load_torque(k, s.t, s.state),
        Quantity::ShaftTorque(k) => a.shaft_torque(k, s.state),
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
    let mut line = String::with_capacity(32 * columns.0.len());
    for s in rec.samples() {
        use std::fmt::Write as _;
        line.clear();
        for (j, c) in columns.0.iter().enumerate() {
            if j > 0 {
                line.push(',');
            }
            match c.quantity {
                Quantity::Contact(k) => {
                    let _ = write!(line, "{}", s.meshes[k].contact.code());
                }
                q => {
                    let _ = write!(line, "{:e}", value(assembly, &s, q));
                }
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}
