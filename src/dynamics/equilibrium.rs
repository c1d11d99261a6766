//! Initial states: the static equilibrium of docs/model.md §6, or rest.

use super::equations::State;
use super::pair::{GearPair, InitialState};

/// Static equilibrium under the input torque at the mean mesh stiffness k̄, with ρ = 0, gravity
/// on, the drive flank in contact, θ2 = 0 and all velocities zero (docs/model.md §6).
///
/// The mesh force is F = T1/R1; each bearing carries its share along the line of action plus
/// the weight, `x1 = −F sin α/k1x`, `y1 = −(F cos α + m1 g)/k1y`, `x2 = F sin α/k2x`,
/// `y2 = (F cos α − m2 g)/k2y`, and θ1 makes δ = b0 + F/k̄. A pair without mesh stiffness
/// (k̄ = 0) starts with δ = b0.
pub fn static_equilibrium(pair: &GearPair) -> State {
    let (sin_a, cos_a) = pair.line_of_action_angle().sin_cos();
    let force = pair.static_mesh_force();
    let g = pair.gravity;
    let (b1, b2) = (&pair.pinion_bearing, &pair.gear_bearing);
    let x1 = -force * sin_a / b1.stiffness_x;
    let y1 = -(force * cos_a + pair.pinion.mass * g) / b1.stiffness_y;
    let x2 = force * sin_a / b2.stiffness_x;
    let y2 = (force * cos_a - pair.gear.mass * g) / b2.stiffness_y;
    let mean_stiffness = pair.stiffness.mean();
    let deflection = if mean_stiffness > 0.0 {
        force / mean_stiffness
    } else {
        0.0
    };
    let dte = pair.mesh.backlash + deflection;
    let theta1 = (dte - (x1 - x2) * sin_a - (y1 - y2) * cos_a) / pair.pinion.base_radius;
    let mut y = [0.0; 12];
    y[0] = x1;
    y[1] = y1;
    y[2] = theta1;
    y[3] = x2;
    y[4] = y2;
    y
}

/// The initial state chosen by `[simulation] initial_state`.
pub fn initial_state(pair: &GearPair, kind: InitialState) -> State {
    match kind {
        InitialState::Static => static_equilibrium(pair),
        InitialState::Rest => [0.0; 12],
    }
}
