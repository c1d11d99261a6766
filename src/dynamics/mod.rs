//! Equations of motion of the 6-DOF lateral–torsional gear pair (docs/model.md §2).

pub mod derived;
pub mod equations;
pub mod equilibrium;
pub mod modes;
pub mod pair;

pub use derived::DerivedQuantities;
pub use equations::{Equations, MeshState, Mode, State, N_STATES, STATE_NAMES};
pub use equilibrium::{initial_state, static_equilibrium};
pub use modes::{natural_modes, NaturalMode};
pub use pair::{Bearing, GearBody, GearPair, InitialState, Method, SimulationSettings};
