//! geardyn: nonlinear lateral–torsional dynamics of a spur-gear pair with mass eccentricity,
//! backlash and time-varying mesh stiffness.
//!
//! The modules follow the physics, from the tooth to the report:
//! [`geometry`] (involute pair) → [`mesh`] (stiffness, damping, backlash contact) →
//! [`dynamics`] (equations of motion) → [`integrator`] (event-aware time stepping) →
//! [`simulation`] (a run on the output grid) → [`analysis`] → [`output`]; [`case`] reads and
//! validates case files; [`study`] runs the paper's study and writes its report.
#![warn(missing_docs)]
// `!(x > 0.0)` is how NaN is rejected together with the out-of-range values; index loops over
// fixed-size state arrays read like the formulas; solver entry points take many scalars.
#![allow(
    clippy::neg_cmp_op_on_partial_ord,
    clippy::needless_range_loop,
    clippy::too_many_arguments
)]

pub mod analysis;
pub mod case;
pub mod cli;
pub mod drivetrain;
pub mod dynamics;
pub mod geometry;
pub mod integrator;
pub mod mesh;
pub mod output;
pub mod simulation;
pub mod study;
pub mod sweep;
