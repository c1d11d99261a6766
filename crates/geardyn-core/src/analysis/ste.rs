//! The loaded static transmission error (STE) of a tooth-pair mesh (docs/model.md §4c).
//!
//! At each mesh position u the gears are turned quasi-statically under a constant mesh force F
//! along the line of action, and the deflection δ(u) that carries it is solved from
//! Σ_j k_j(u)·max(δ − e_j(u), 0) = F over the pairs in the path ([`loaded_deflection`]). The
//! STE is δ(u): zero for rigid, error-free teeth; F/k(u) for error-free elastic ones; with tip
//! relief and pitch deviations it includes the separations that the load does not close. It
//! is computed over the hunting-tooth period lcm(z1, z2) mesh cycles (every pair of teeth
//! meets once), sampled evenly, and its spectrum is exact at the mesh harmonics (a whole
//! period, rectangular window).

use super::spectrum::{amplitude_spectrum, Spectrum, Window};
use crate::case::{CaseError, CaseFile, CaseFormat};
use crate::drivetrain::MeshKind;
use crate::mesh::pairs::loaded_deflection;
use crate::mesh::ToothPairs;
use serde::Serialize;
use std::fmt::Write as _;

/// The loaded STE over whole mesh cycles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadedSte {
    /// Mesh force F [N].
    pub force: f64,
    /// Mesh cycles covered.
    pub cycles: usize,
    /// Samples per mesh cycle.
    pub samples_per_cycle: usize,
    /// Mesh positions u_i = i/samples_per_cycle [cycles].
    pub mesh_position: Vec<f64>,
    /// STE δ(u_i) [m].
    pub ste: Vec<f64>,
    /// Pairs whose flanks touch at u_i.
    pub pairs_in_contact: Vec<u8>,
}

/// Greatest common divisor.
fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// The hunting-tooth period lcm(z1, z2) [mesh cycles].
pub fn hunting_period(teeth: [u32; 2]) -> usize {
    let [a, b] = teeth.map(|z| z as usize);
    a / gcd(a, b) * b
}

impl LoadedSte {
    /// The STE of `pairs` under mesh force `force` [N] over `cycles` mesh cycles from u = 0,
    /// `samples_per_cycle` points per cycle.
    pub fn of(pairs: &ToothPairs, force: f64, cycles: usize, samples_per_cycle: usize) -> Self {
        let n = cycles * samples_per_cycle;
        let mut out = LoadedSte {
            force,
            cycles,
            samples_per_cycle,
            mesh_position: Vec::with_capacity(n),
            ste: Vec::with_capacity(n),
            pairs_in_contact: Vec::with_capacity(n),
        };
        for i in 0..n {
            let u = i as f64 / samples_per_cycle as f64;
            let (k, e) = pairs.pairs_at(u);
            let delta = loaded_deflection(&k, &e, force);
            out.mesh_position.push(u);
            out.ste.push(delta);
            out.pairs_in_contact
                .push((0..2).filter(|&j| k[j] > 0.0 && delta > e[j]).count() as u8);
        }
        out
    }

    /// Amplitude spectrum of the STE against mesh order (one-sided, rectangular window: the
    /// samples span whole periods, so the mesh harmonics fall on bins).
    pub fn spectrum(&self) -> Spectrum {
        amplitude_spectrum(
            &self.ste,
            1.0 / self.samples_per_cycle as f64,
            Window::Rectangular,
        )
        .expect("an STE of at least two finite samples")
    }

    /// Amplitudes of the mesh harmonics 1 … `count` [m].
    pub fn mesh_harmonics(&self, count: usize) -> Vec<f64> {
        let s = self.spectrum();
        (1..=count)
            .map(|h| s.amplitude.get(h * self.cycles).copied().unwrap_or(0.0))
            .collect()
    }

    /// Peak-to-peak STE [m].
    pub fn peak_to_peak(&self) -> f64 {
        let max = self.ste.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = self.ste.iter().copied().fold(f64::INFINITY, f64::min);
        max - min
    }
}

/// `KEY = "model"` where the STE needs the energy model's tooth pairs.
fn not_energy(key: &str, model: &str, command: &str) -> CaseError {
    CaseError::NotAllowed {
        key: key.into(),
        value: format!("\"{model}\""),
        rule: format!(
            "{command} needs the tooth pairs of the potential-energy model: {key} = \"energy\""
        ),
    }
}

/// The names of a case's meshes that `geardyn ste --mesh` can select: `mesh` for a pair-format
/// case, the external `[meshes.NAME]` of a drivetrain.
pub fn mesh_names(file: &CaseFile) -> Result<Vec<String>, CaseError> {
    let case = file.resolve()?;
    Ok(case
        .drivetrain
        .meshes
        .iter()
        .filter(|m| m.kind == MeshKind::External)
        .map(|m| m.name.clone())
        .collect())
}

/// The loaded STE of a pair-format case (`geardyn ste`, `geardyn.ste`).
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSte {
    /// The STE over the hunting-tooth period at the case's torque.
    pub ste: LoadedSte,
    /// The case name.
    pub name: String,
    /// The mesh's name (`mesh` in a pair-format case, `NAME` of `[meshes.NAME]`).
    pub mesh: String,
    /// Teeth z1, z2 (the mesh's driver, the "pinion", and its driven gear).
    pub teeth: [u32; 2],
}

/// Why a drivetrain mesh has no loaded STE.
#[derive(Debug, thiserror::Error)]
pub enum SteError {
    /// A bad case or a mesh without tooth pairs (the key is named).
    #[error(transparent)]
    Case(#[from] CaseError),
    /// The mesh's static load: no static state, or the mesh unloaded or on its back flanks
    /// (the mesh and its force are named).
    #[error("{0}")]
    Load(String),
}

impl CaseSte {
    /// The STE of `file` (a pair-format case with `mesh.model = "energy"`; its tooth pairs are
    /// used, `mesh.tooth_pairs = true` is set) under the static mesh force F = T1/r_b1 over
    /// the hunting-tooth period, `samples_per_cycle` points per mesh cycle. `command` names the
    /// caller in the errors (`geardyn ste`).
    pub fn of(file: &CaseFile, samples_per_cycle: usize, command: &str) -> Result<Self, CaseError> {
        let plain = file.resolve()?;
        plain.pair_for(command)?;
        if plain.energy.is_none() {
            let model = plain.pair.as_ref().map_or("?", |p| p.stiffness.name());
            return Err(not_energy("mesh.model", model, command));
        }
        // The pairs of an error-free mesh too (the combined spring's STE is F/k(u)).
        let mut file = file.clone();
        file.set("mesh.tooth_pairs=true")?;
        let case = file.resolve()?;
        let pair = case.pair_for(command)?;
        let pairs = case.drivetrain.meshes[0]
            .pairs
            .clone()
            .expect("an energy mesh with tooth_pairs = true has its pairs");
        let teeth = [pair.pinion.teeth, pair.gear.teeth];
        let force = pair.input_torque / pair.geometry.pinion.base;
        let ste = LoadedSte::of(&pairs, force, hunting_period(teeth), samples_per_cycle);
        Ok(CaseSte {
            ste,
            name: case.name.clone(),
            mesh: case.drivetrain.meshes[0].name.clone(),
            teeth,
        })
    }

    /// The STE of every mesh of `file` with tooth pairs, or of mesh `only`: a pair-format case
    /// as [`CaseSte::of`]; in a drivetrain-format case each external mesh `[meshes.NAME]` with
    /// `model = "energy"` (`tooth_pairs = true` is set on it) under its force in the
    /// drivetrain's static state (its static load path: [`crate::simulation::Simulation::static_mesh_forces`];
    /// T1/r_b1 for the pair a motor drives against a balanced load), over its own
    /// hunting-tooth period. `only` must name a mesh of the case (the caller checks it:
    /// [`mesh_names`]); it must then have the energy model.
    pub fn per_mesh(
        file: &CaseFile,
        samples_per_cycle: usize,
        command: &str,
        only: Option<&str>,
    ) -> Result<Vec<Self>, SteError> {
        if file.format() == CaseFormat::Pair {
            return Ok(vec![Self::of(file, samples_per_cycle, command)?]);
        }
        let plain = file.resolve()?;
        let table = file.resolved_table()?;
        let model_of = |name: &str| -> String {
            let v = table
                .get("meshes")
                .and_then(|m| m.get(name))
                .and_then(|m| m.get("model"));
            v.and_then(|v| v.as_str()).unwrap_or("?").to_string()
        };
        let mut with_pairs = file.clone();
        let mut chosen = Vec::new();
        for (k, m) in plain.drivetrain.meshes.iter().enumerate() {
            if m.kind != MeshKind::External || only.is_some_and(|o| o != m.name) {
                continue;
            }
            let model = model_of(&m.name);
            if model == "energy" {
                with_pairs.set(&format!("meshes.{}.tooth_pairs=true", m.name))?;
                chosen.push(k);
            } else if only.is_some() {
                return Err(
                    not_energy(&format!("meshes.{}.model", m.name), &model, command).into(),
                );
            }
        }
        if chosen.is_empty() {
            let first = plain
                .drivetrain
                .meshes
                .iter()
                .find(|m| m.kind == MeshKind::External)
                .map_or("NAME".to_string(), |m| m.name.clone());
            let model = model_of(&first);
            return Err(not_energy(&format!("meshes.{first}.model"), &model, command).into());
        }
        let case = with_pairs.resolve()?;
        let forces = case.simulation()?.static_mesh_forces();
        let dt = &case.drivetrain;
        chosen
            .into_iter()
            .map(|k| {
                let m = &dt.meshes[k];
                let force = forces[k];
                // A static deflection F/k̄ below 10⁻¹² of the module is the static solve's
                // roundoff (a drivetrain without torque), not a load.
                let floor = 1e-12 * m.geometry.module * m.stiffness.mean();
                if !(force.is_finite() && force > floor) {
                    let why = if force.is_nan() {
                        "the drivetrain has no static state".to_string()
                    } else if force < -floor {
                        format!("static mesh force {force:.6e} N, on its back flanks")
                    } else {
                        format!("static mesh force {force:.6e} N, unloaded")
                    };
                    return Err(SteError::Load(format!(
                        "{command}: mesh {:?} has no static drive-flank load ({why}): the STE needs \
                         motors and loads whose static load path presses the mesh's drive flanks",
                        m.name
                    )));
                }
                let pairs = m
                    .pairs
                    .clone()
                    .expect("an energy mesh with tooth_pairs = true has its pairs");
                let teeth = [dt.gears[m.driver].teeth, dt.gears[m.driven].teeth];
                Ok(CaseSte {
                    ste: LoadedSte::of(&pairs, force, hunting_period(teeth), samples_per_cycle),
                    name: case.name.clone(),
                    mesh: m.name.clone(),
                    teeth,
                })
            })
            .collect()
    }

    /// The pinion's turn from u = 0 at each sample [deg]: u·360°/z1.
    pub fn pinion_angle_deg(&self) -> Vec<f64> {
        let z1 = self.teeth[0] as f64;
        self.ste
            .mesh_position
            .iter()
            .map(|u| u * 360.0 / z1)
            .collect()
    }

    /// `ste.csv`: `mesh_position` [cycles], `pinion_angle_deg` [deg], `ste` [m],
    /// `pairs_in_contact` [-].
    pub fn ste_csv(&self) -> String {
        let ste = &self.ste;
        let mut s = String::from("mesh_position,pinion_angle_deg,ste,pairs_in_contact\n");
        for ((u, angle), (d, n)) in (ste.mesh_position.iter().zip(self.pinion_angle_deg()))
            .zip(ste.ste.iter().zip(&ste.pairs_in_contact))
        {
            let _ = writeln!(s, "{u},{angle},{d:e},{n}");
        }
        s
    }

    /// `ste_spectrum.csv`: `mesh_order`, `pinion_order` (mesh order × z1), `amplitude` [m].
    pub fn spectrum_csv(&self) -> String {
        let spectrum = self.ste.spectrum();
        let z1 = self.teeth[0] as f64;
        let mut s = String::from("mesh_order,pinion_order,amplitude\n");
        for (f, a) in spectrum.frequency.iter().zip(&spectrum.amplitude) {
            let _ = writeln!(s, "{f},{},{a:e}", f * z1);
        }
        s
    }

    /// Mean STE [m].
    pub fn mean(&self) -> f64 {
        self.ste.ste.iter().sum::<f64>() / self.ste.ste.len() as f64
    }

    /// `ste.json`: the force, the period, peak-to-peak, mean and the first five mesh harmonics.
    pub fn summary_json(&self) -> String {
        let ste = &self.ste;
        let value = serde_json::json!({
            "case": self.name,
            "mesh": self.mesh,
            "units": {"force": "N", "ste": "m", "mesh_harmonics": "m"},
            "force": ste.force,
            "period_mesh_cycles": ste.cycles,
            "samples_per_cycle": ste.samples_per_cycle,
            "ste": {"mean": self.mean(), "p2p": ste.peak_to_peak()},
            "mesh_harmonics": ste.mesh_harmonics(5),
        });
        serde_json::to_string_pretty(&value).expect("JSON of numbers") + "\n"
    }
}
