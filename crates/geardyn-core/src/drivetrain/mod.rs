//! Drivetrains assembled from elements (docs/drivetrain.md): gears, rotors, shafts, bearings,
//! meshes, motors and loads.
//!
//! The layers, from description to the integrator:
//! [`model`] (the resolved elements, plain data) → [`kinematics`] (senses and speed ratios) →
//! [`assembly`] (coordinates numbered, elements made concrete) → [`rhs`] (forces and the
//! closed-form mass blocks: the right-hand side and the guards the integrator sees),
//! [`linear`] (M, C, K and natural modes), [`statics`] (initial states), [`energy`]. The motor
//! and load laws are in [`drive`]. The paper's pair is one drivetrain among many:
//! [`Drivetrain::from_pair`].

pub mod assembly;
mod centre;
pub mod drive;
pub mod energy;
pub mod kinematics;
pub mod linear;
pub mod model;
mod outputs;
mod pairs;
pub mod planetary;
pub mod rhs;
pub mod statics;

#[cfg(test)]
mod tests;

pub use assembly::{Assembly, AssemblyError, MeshMode, MeshState, Modes, MAX_MESHES, MAX_STATES};
pub use drive::{Fluctuation, Reference};
pub use linear::{LinearSystem, NaturalMode};
pub use model::{
    Bearing, BodyRef, Drivetrain, Gear, Load, LoadLaw, Mesh, MeshKind, Motor, MotorLaw,
    PlanetarySet, Ramp, Rotor, Shaft, Support,
};
pub use rhs::{Guard, Unrolled};
pub use statics::{StartKind, StaticError};

use crate::dynamics::GearPair;

impl Drivetrain {
    /// The mesh called `name` (`parallel`, `stage.rp1`; a leading `meshes.` is allowed), or why
    /// there is none: the list of the meshes there are.
    pub fn mesh_named(&self, name: &str) -> Result<&Mesh, String> {
        let bare = name.strip_prefix("meshes.").unwrap_or(name);
        self.meshes.iter().find(|m| m.name == bare).ok_or_else(|| {
            format!(
                "there is no mesh {name:?}; the meshes are: {}",
                self.mesh_list()
            )
        })
    }

    /// The meshes' names, comma-separated.
    pub fn mesh_list(&self) -> String {
        let names: Vec<&str> = self.meshes.iter().map(|m| m.name.as_str()).collect();
        names.join(", ")
    }

    /// The pair-format pair as a drivetrain: gears `pinion` and `gear` on their bearings,
    /// one mesh `mesh` along the horizontal centre line, a constant-torque motor `motor` on the
    /// pinion and a constant load `load` (the braking torque T2) on the gear.
    pub fn from_pair(pair: &GearPair) -> Drivetrain {
        let gear = |name: &str,
                    body: &crate::dynamics::GearBody,
                    pitch: f64,
                    b: &crate::dynamics::Bearing| Gear {
            name: name.to_string(),
            teeth: body.teeth,
            mass: body.mass,
            inertia: body.inertia,
            eccentricity: body.eccentricity,
            eccentricity_phase: body.eccentricity_phase,
            runout: body.runout,
            runout_phase: body.runout_phase,
            base_radius: body.base_radius,
            pitch_radius: pitch,
            bearing: Some(Bearing {
                stiffness_x: b.stiffness_x,
                stiffness_y: b.stiffness_y,
                damping_x: b.damping_x,
                damping_y: b.damping_y,
            }),
        };
        Drivetrain {
            gravity: pair.gravity,
            gears: vec![
                gear(
                    "pinion",
                    &pair.pinion,
                    pair.geometry.pinion.pitch,
                    &pair.pinion_bearing,
                ),
                gear(
                    "gear",
                    &pair.gear,
                    pair.geometry.gear.pitch,
                    &pair.gear_bearing,
                ),
            ],
            rotors: vec![],
            shafts: vec![],
            meshes: vec![Mesh {
                name: "mesh".into(),
                driver: 0,
                driven: 1,
                centre_line: 0.0,
                geometry: pair.geometry,
                stiffness: pair.stiffness.clone(),
                law: pair.mesh,
                phase: pair.mesh_phase,
                phase_offset: 0.0,
                kind: MeshKind::External,
                pairs: None,
                centre_distance_variation: false,
            }],
            motors: vec![Motor {
                name: "motor".into(),
                on: BodyRef::Gear(0),
                law: MotorLaw::ConstantTorque {
                    torque: pair.input_torque,
                },
                ramp: None,
                initial_speed: Some(pair.input_speed),
            }],
            loads: vec![Load {
                name: "load".into(),
                on: BodyRef::Gear(1),
                law: LoadLaw::Constant {
                    torque: pair.output_torque,
                },
            }],
            grid_mesh: 0,
            planetary: vec![],
        }
    }
}

impl Assembly {
    /// The assembly of the pair-format pair, turning at its nominal input speed.
    pub fn of_pair(pair: &GearPair) -> Assembly {
        let reference = Reference::constant(pair.input_speed);
        Assembly::new(&Drivetrain::from_pair(pair), reference, pair.input_speed)
            .expect("a validated pair assembles")
    }
}
