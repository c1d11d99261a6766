//! The mesh stiffness over one mesh cycle as a table: `geardyn stiffness`'s `stiffness.csv` and
//! the Python module's `stiffness()`.
//!
//! Columns: `mesh_fraction` (0 … 1, both ends; 1 repeats 0) and `k_total` [N/m] — the case's
//! stiffness model; for a case whose `energy` input is set, also `k_energy` (the potential-energy
//! curve itself, unless the model is that curve as a table) and per tooth pair `pairN_k`,
//! `pairN_hertz` and the compliance components `pairN_<pinion|gear>_<bending|shear|axial|fillet>`
//! [N/m], empty where the pair is out of contact.
//!
//! A case with a local tooth fault ([`crate::mesh::fault`]) has a stiffness period of P mesh
//! cycles: its `stiffness.csv` runs over the whole period, `mesh_fraction` = i/N from 0 to P
//! (P·N + 1 rows; P repeats 0), with `k_total` [N/m] (the faulty curve, right-continuous at
//! switches) and `k_healthy` [N/m] (the same pair without the fault); the per-pair columns of a
//! healthy case are left out, since the faulty pair's components differ from cycle to cycle.

use crate::case::Case;
use crate::mesh::{EnergyModel, EnergyTvms, StiffnessModel};
use std::fmt::Write as _;

/// The pair's stiffness model (a pair-format case; the callers check that first).
fn model_of(case: &Case) -> &StiffnessModel {
    &case.pair.as_ref().expect("checked for a pair").stiffness
}

/// The energy model's curve over `n` intervals of the mesh cycle, for a case with energy input.
pub fn energy_tvms(case: &Case, n: usize) -> Result<Option<EnergyTvms>, String> {
    case.energy
        .map(|input| {
            EnergyModel::new(input)
                .map(|e| e.tvms(n))
                .map_err(|e| e.to_string())
        })
        .transpose()
}

/// `stiffness.csv` over `n` intervals of one mesh cycle of a pair-format `case`, with the energy
/// model's tooth-pair curve `tvms` when the case has one.
pub fn stiffness_csv(case: &Case, tvms: Option<&EnergyTvms>, n: usize) -> String {
    model_csv(model_of(case), tvms, n)
}

/// [`stiffness_csv`] of a stiffness model: `mesh_fraction` and `k_total` over its period (`n`
/// intervals per mesh cycle), with the energy model's curve `tvms` when it has one.
pub fn model_csv(model: &StiffnessModel, tvms: Option<&EnergyTvms>, n: usize) -> String {
    match (model, tvms) {
        (StiffnessModel::Period(p), Some(t)) => return period_csv(model, p.period(), t, n),
        (StiffnessModel::Period(p), None) => {
            let mut csv = String::from("mesh_fraction,k_total\n");
            for i in 0..=n * p.period() {
                let u = i as f64 / n as f64;
                writeln!(csv, "{u},{:e}", model.stiffness(u)).unwrap();
            }
            return csv;
        }
        _ => {}
    }
    let exact_energy = matches!(model, StiffnessModel::Table(_)) && tvms.is_some();
    let mut csv = String::from("mesh_fraction,k_total");
    if let Some(t) = &tvms {
        if !exact_energy {
            csv.push_str(",k_energy");
        }
        for p in 1..=t.pairs.len() {
            write!(csv, ",pair{p}_k,pair{p}_hertz").unwrap();
            for g in ["pinion", "gear"] {
                for c in ["bending", "shear", "axial", "fillet"] {
                    write!(csv, ",pair{p}_{g}_{c}").unwrap();
                }
            }
        }
    }
    csv.push('\n');
    for i in 0..=n {
        let u = i as f64 / n as f64;
        let j = i % n; // u = 1 repeats u = 0
        let k = match &tvms {
            Some(t) if exact_energy => t.k_total[j],
            _ => model.stiffness(u - u.floor()),
        };
        write!(csv, "{u},{k:e}").unwrap();
        if let Some(t) = &tvms {
            if !exact_energy {
                write!(csv, ",{:e}", t.k_total[j]).unwrap();
            }
            for p in &t.pairs {
                write!(csv, ",{:e}", p.k[j]).unwrap();
                let on = p.in_contact[j];
                let cell = |v: f64| if on { format!("{v:e}") } else { String::new() };
                write!(csv, ",{}", cell(p.hertz[j])).unwrap();
                for g in 0..2 {
                    for v in [
                        p.bending[g][j],
                        p.shear[g][j],
                        p.axial[g][j],
                        p.fillet[g][j],
                    ] {
                        write!(csv, ",{}", cell(v)).unwrap();
                    }
                }
            }
        }
        csv.push('\n');
    }

    csv
}

/// `stiffness.csv` of a faulty mesh: `n` intervals per mesh cycle over the `period` cycles, with
/// the healthy energy curve `tvms` (sampled at the same `n` intervals) beside it.
fn period_csv(model: &StiffnessModel, period: usize, tvms: &EnergyTvms, n: usize) -> String {
    let mut csv = String::from("mesh_fraction,k_total,k_healthy\n");
    for i in 0..=n * period {
        let u = i as f64 / n as f64;
        let k = model.stiffness(u);
        writeln!(csv, "{u},{k:e},{:e}", tvms.k_total[i % n]).unwrap();
    }
    csv
}
