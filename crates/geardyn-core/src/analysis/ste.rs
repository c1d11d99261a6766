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
use crate::case::{CaseError, CaseFile};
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

/// The loaded STE of a pair-format case (`geardyn ste`, `geardyn.ste`).
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSte {
    /// The STE over the hunting-tooth period at the case's torque.
    pub ste: LoadedSte,
    /// The case name.
    pub name: String,
    /// Teeth z1, z2.
    pub teeth: [u32; 2],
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
            return Err(CaseError::NotAllowed {
                key: "mesh.model".into(),
                value: format!("\"{model}\""),
                rule: format!(
                    "{command} needs the tooth pairs of the potential-energy model: mesh.model = \"energy\""
                ),
            });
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
            teeth,
        })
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
