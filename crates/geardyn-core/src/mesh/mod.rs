//! The gear mesh: time-varying stiffness, damping and the backlash contact law.
//!
//! [`stiffness`] holds the stiffness models the integrator evaluates (constant, rectangular wave,
//! table, Fourier); [`energy`] computes a time-varying mesh stiffness from tooth geometry by the
//! potential-energy method and resolves it to a table, [`internal`] the same for a planet in a
//! ring; [`fault`] adds local tooth faults (crack,
//! spall, chipped tip) to it, over the period of the faulty gear; [`pairs`] splits it into tooth
//! pairs with their own separations (tip relief, pitch deviations).

pub mod cycle;
pub mod energy;
pub mod fault;
pub mod force;
pub mod internal;
pub mod pairs;
mod quadrature;
pub mod root;
pub mod stiffness;

pub use energy::{EnergyError, EnergyInput, EnergyModel, EnergyTvms, GearBlank};
pub use fault::{FaultError, GearFault, MeshFaults, ToothFault, ToothFaults};
pub use force::{Contact, MeshForceLaw};
pub use internal::{InternalEnergyModel, InternalInput, RingBlank};
pub use pairs::{GearErrors, MeshErrors, ReliefShape, TipRelief, ToothPairs};
pub use stiffness::{
    fourier_fit, MeshPhase, PeriodTable, Segment, StiffnessModel, StiffnessModelError,
    StiffnessTable,
};
