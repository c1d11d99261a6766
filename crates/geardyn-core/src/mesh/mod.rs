//! The gear mesh: time-varying stiffness, damping and the backlash contact law.
//!
//! [`stiffness`] holds the stiffness models the integrator evaluates (constant, rectangular wave,
//! table, Fourier); [`energy`] computes a time-varying mesh stiffness from tooth geometry by the
//! potential-energy method and resolves it to a table.

pub mod cycle;
pub mod energy;
pub mod force;
mod quadrature;
pub mod root;
pub mod stiffness;

pub use energy::{EnergyError, EnergyInput, EnergyModel, EnergyTvms, GearBlank};
pub use force::{Contact, MeshForceLaw};
pub use stiffness::{
    fourier_fit, MeshPhase, Segment, StiffnessModel, StiffnessModelError, StiffnessTable,
};
