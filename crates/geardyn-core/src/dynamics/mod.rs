//! The pair-format gear pair: its resolved parameters ([`pair`]) and derived quantities.
//!
//! The mechanics of the pair is not written here: a pair is one drivetrain among many
//! ([`crate::drivetrain::Drivetrain::from_pair`]), and its right-hand side, linearisation,
//! static state and energy come from [`crate::drivetrain`].

pub mod derived;
pub mod pair;

pub use derived::DerivedQuantities;
pub use pair::{Bearing, GearBody, GearPair, InitialState, Method, SimulationSettings};

/// Names of the pair's 12 states as written in `timeseries.csv` (x1, y1, θ1, x2, y2, θ2 and
/// their rates): the drivetrain's coordinates of the gears `pinion` and `gear`.
pub const STATE_NAMES: [&str; 12] = [
    "x1", "y1", "theta1", "x2", "y2", "theta2", "vx1", "vy1", "omega_t1", "vx2", "vy2", "omega_t2",
];
