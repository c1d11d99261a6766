//! Shared fixtures for the integration tests: the paper's pair built by hand from Table 1 and
//! docs/model.md §6 (independently of the case-file parser).
#![allow(dead_code)]

use geardyn::dynamics::{Bearing, GearBody, GearPair, InitialState, Method, SimulationSettings};
use geardyn::geometry::PairGeometry;
use geardyn::mesh::{MeshForceLaw, MeshPhase, StiffnessModel};

pub fn paper_pair() -> GearPair {
    let geometry = PairGeometry::new(23, 47, 2.5e-3, 20f64.to_radians(), 1.0, None).unwrap();
    let body = |teeth: u32, mass: f64, pitch: f64, base: f64| GearBody {
        teeth,
        mass,
        inertia: 0.5 * mass * pitch * pitch,
        eccentricity: 0.0,
        eccentricity_phase: 0.0,
        runout: 0.0,
        runout_phase: 0.0,
        base_radius: base,
    };
    let pinion = body(23, 0.21, geometry.pinion.pitch, geometry.pinion.base);
    let gear = body(47, 0.37, geometry.gear.pitch, geometry.gear.base);
    let bearing = Bearing {
        stiffness_x: 6.56e7,
        stiffness_y: 6.56e7,
        damping_x: 1e3,
        damping_y: 1e3,
    };
    let mesh = MeshForceLaw {
        backlash: 5e-5,
        damping_ratio: 0.1,
        equivalent_mass: GearPair::equivalent_mass(&pinion, &gear),
    };
    GearPair {
        output_torque: 50.0 * gear.base_radius / pinion.base_radius,
        pinion,
        gear,
        stiffness: StiffnessModel::Rectangular {
            single: 1.3e8,
            double: 2.5e8,
            contact_ratio: geometry.contact_ratio,
        },
        geometry,
        mesh_phase: MeshPhase::Time,
        mesh,
        pinion_bearing: bearing,
        gear_bearing: bearing,
        input_torque: 50.0,
        input_speed: 3000.0 * std::f64::consts::TAU / 60.0,
        gravity: 9.81,
    }
}

pub fn paper_settings() -> SimulationSettings {
    SimulationSettings {
        transient: 0.02,
        duration: 0.08,
        samples_per_mesh_period: 100,
        initial_state: InitialState::Static,
        rtol: 1e-8,
        atol: 1e-12,
        method: Method::Dopri5,
        max_steps: 50_000_000,
        accelerations: false,
        signal: Default::default(),
    }
}

/// Undamped, unloaded, constant stiffness: the conservative variant of the pair.
pub fn conservative(mut pair: GearPair) -> GearPair {
    for b in [&mut pair.pinion_bearing, &mut pair.gear_bearing] {
        b.damping_x = 0.0;
        b.damping_y = 0.0;
    }
    pair.mesh.damping_ratio = 0.0;
    pair.input_torque = 0.0;
    pair.output_torque = 0.0;
    pair.stiffness = StiffnessModel::Constant {
        stiffness: pair.stiffness.mean(),
    };
    pair
}

/// The rows of a committed three-column CSV reference: lines starting with `#` (provenance)
/// and the header (starting with `header`) skipped, each row's columns parsed as `A`, `B`, `C`.
pub fn reference_rows<A, B, C>(text: &str, header: &str) -> Vec<(A, B, C)>
where
    A: std::str::FromStr,
    B: std::str::FromStr,
    C: std::str::FromStr,
    A::Err: std::fmt::Debug,
    B::Err: std::fmt::Debug,
    C::Err: std::fmt::Debug,
{
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with(header))
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[0].parse().unwrap(),
                v[1].parse().unwrap(),
                v[2].parse().unwrap(),
            )
        })
        .collect()
}

/// A steel blank 20 mm wide with `teeth` and a bore of `bore` [m] (no shift, ρ* = 0.38): the
/// tooth geometry of `cases/planetary-train.toml`'s members in the energy-model tests.
pub fn steel_blank(teeth: u32, bore: f64) -> geardyn::mesh::GearBlank {
    geardyn::mesh::GearBlank {
        teeth,
        profile_shift: 0.0,
        face_width: 0.02,
        youngs_modulus: 206e9,
        poissons_ratio: 0.3,
        bore_diameter: bore,
        cutter_tip_radius_coefficient: 0.38,
    }
}

/// The ring–planet mesh of `cases/planetary-train.toml` (30-tooth planets with 15 mm bores in
/// an 80-tooth ring, module 2 mm, 20°, steel, 20 mm wide) with the ring's teeth shortened to
/// h_a = 0.85, built directly from the internal energy model.
pub fn train_ring_mesh() -> geardyn::mesh::InternalEnergyModel {
    use geardyn::mesh::{InternalEnergyModel, InternalInput, RingBlank};
    let input = InternalInput {
        planet: steel_blank(30, 0.015),
        ring: RingBlank {
            teeth: 80,
            face_width: 0.02,
            youngs_modulus: 206e9,
            poissons_ratio: 0.3,
        },
        module: 2e-3,
        pressure_angle: 20f64.to_radians(),
        addendum_coefficient: 1.0,
        ring_addendum_coefficient: 0.85,
        dedendum_coefficient: 1.25,
    };
    InternalEnergyModel::new(input, |k| k.into()).unwrap()
}
