//! The elements a planetary set adds to a drivetrain (docs/drivetrain.md §5, after Lin & Parker
//! 1999): the geometry of its planet meshes, its planet bearings and torsional supports (linear
//! [`Coupling`]s between coordinates), the terms of its turning frame ([`Frame`]) and the
//! structure of its natural modes ([`mode_type`]).
//!
//! # Coordinates
//! Every member of a set (sun, ring, carrier, planets) is a gear body with x, y and θ. Its x and
//! y are taken in axes turning with the carrier at its nominal speed Ω_c (counter-clockwise
//! positive; fixed axes when the carrier stands), so a planet's centre stays near its nominal
//! position r_c·(cos ψ_n, sin ψ_n) and every line of action keeps its direction. A planet's
//! radial and tangential motion (Lin & Parker's ξ_n, η_n) is its (x, y) turned by −ψ_n. The
//! angles θ are each body's deviation from its nominal rotation, in its own sense: the sun, ring
//! and carrier share one sense σ, the planets turn the other way (u = σ·r·θ counter-clockwise
//! for a central member, u = −σ·r_p·θ_p for a planet, in Lin & Parker's notation).
//!
//! # Mesh deflections
//! With e_r = (cos ψ_n, sin ψ_n), e_t = (−sin ψ_n, cos ψ_n) at planet n (σ = +1):
//! * sun–planet: δ_sn = n_s·(d_s − d_n) + r_s·θ_s − r_p·θ_n, n_s = sin α·e_r + cos α·e_t
//!   (Lin & Parker's −x_s sin ψ_sn + y_s cos ψ_sn − ξ_n sin α − η_n cos α + u_s + u_n,
//!   ψ_sn = ψ_n − α): the external mesh of [`super::model::Mesh`] along the centre line ψ_n;
//! * ring–planet: δ_rn = n_r·(d_r − d_n) + r_r·θ_r + r_p·θ_n, n_r = −sin α·e_r + cos α·e_t
//!   (their −x_r sin ψ_rn + y_r cos ψ_rn + ξ_n sin α − η_n cos α + u_r − u_n, ψ_rn = ψ_n + α).
//!
//! For σ = −1 the tangential parts change sign (the picture mirrored about e_r).
//!
//! # Planet bearing
//! The pin of planet n sits at r_c·e_r on the carrier and moves by d_c + σ·r_c·θ_c·e_t, plus the
//! pin's tangential position error σ·e_n·e_t; the bearing (isotropic, k_p) acts on
//! D = d_n − d_c − σ·(r_c·θ_c + e_n)·e_t, one [`Coupling`] along x and one along y.
//!
//! # Turning frame
//! In axes turning at Ω_c every member's lateral equation gains the Coriolis and centripetal
//! terms m·(ẍ − 2Ω_c·ẏ − Ω_c²·x) = F_x, m·(ÿ + 2Ω_c·ẋ − Ω_c²·y) = F_y (Cooley & Parker 2012),
//! and each planet the constant centripetal force m_p·Ω_c²·r_c·e_r of its nominal orbit. At
//! Ω_c = 0 there are none. Gravity is left out of a set (Lin & Parker's model has none).

use super::assembly::Body;
use super::model::{Drivetrain, PlanetarySet};
use std::f64::consts::TAU;

/// A linear spring–damper on a combination of coordinates: D = Σ c_j·q_j + d₀, force
/// f = k·D + c·Ḋ, generalised forces −f·c_j (a planet bearing along one axis, a torsional
/// support).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Coupling {
    /// State indices of the coordinates (unused slots repeat the first with coefficient 0).
    pub index: [usize; 3],
    /// Coefficients c_j [m per unit of the coordinate].
    pub coef: [f64; 3],
    /// Constant part d₀ of the deflection [m or rad].
    pub offset: f64,
    /// Stiffness k [N/m or N·m/rad].
    pub stiffness: f64,
    /// Damping c [N·s/m or N·m·s/rad].
    pub damping: f64,
}

impl Coupling {
    /// Deflection D from the coordinates `q` (or its rate from the rates, `offset` 0).
    #[inline(always)]
    pub(super) fn deflection(&self, q: &[f64], offset: f64) -> f64 {
        self.coef[0] * q[self.index[0]]
            + self.coef[1] * q[self.index[1]]
            + self.coef[2] * q[self.index[2]]
            + offset
    }

    /// Adds −f·∂D/∂q of the force `f` [N] to the generalised forces `q`.
    #[inline(always)]
    pub(super) fn apply(&self, f: f64, q: &mut [f64]) {
        for j in 0..3 {
            q[self.index[j]] -= f * self.coef[j];
        }
    }
}

/// The turning-frame terms of one member with lateral coordinates: q_x += m·(Ω²·x + 2Ω·ẏ) + f_x,
/// q_y += m·(Ω²·y − 2Ω·ẋ) + f_y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Frame {
    /// State index of x (y at x + 1); their rates are n_dof further on.
    pub x: usize,
    /// Mass m [kg].
    pub mass: f64,
    /// Frame speed Ω_c, counter-clockwise [rad/s].
    pub omega: f64,
    /// Constant force of the nominal orbit (f_x, f_y) [N] (planets; zero for the centre members).
    pub force: (f64, f64),
}

impl Frame {
    /// Adds the frame terms at coordinates `y` and rates `v` to `q`.
    #[inline(always)]
    pub(super) fn apply(&self, y: &[f64], v: &[f64], q: &mut [f64]) {
        let (x, yi) = (self.x, self.x + 1);
        let w = self.omega;
        q[x] += self.mass * (w * w * y[x] + 2.0 * w * v[yi]) + self.force.0;
        q[yi] += self.mass * (w * w * y[yi] - 2.0 * w * v[x]) + self.force.1;
    }
}

/// The couplings and frame terms of every set of `dt`, over the numbered `bodies` (gears
/// first, so gear i is `bodies[i]`); `frame_speed(set)` is Ω_c of each set.
pub(super) fn elements(
    dt: &Drivetrain,
    bodies: &[Body],
    frame_speed: impl Fn(&PlanetarySet) -> f64,
) -> (Vec<Coupling>, Vec<Frame>) {
    let mut couplings = Vec::new();
    let mut frames = Vec::new();
    for set in &dt.planetary {
        let carrier = &bodies[set.carrier];
        let sigma = carrier.sense as f64;
        let (kp, cp) = set.planet_bearing;
        let lat = |b: &Body| {
            b.lateral
                .expect("planetary members have lateral coordinates")
        };
        let lc = lat(carrier);
        for (n, &p) in set.planets.iter().enumerate() {
            let lp = lat(&bodies[p]);
            let (s, c) = set.planet_angles[n].sin_cos();
            let e = set.position_errors[n];
            let rc = set.carrier_radius;
            // D = d_p − d_c − σ·(r_c·θ_c + e)·e_t, e_t = (−sin ψ, cos ψ).
            for (i_p, i_c, t) in [(lp.x, lc.x, -s), (lp.y, lc.y, c)] {
                couplings.push(Coupling {
                    index: [i_p, i_c, carrier.psi],
                    coef: [1.0, -1.0, -sigma * rc * t],
                    offset: -sigma * e * t,
                    stiffness: kp,
                    damping: cp,
                });
            }
        }
        for (member, support) in set.members().iter().zip(&set.supports) {
            if support.stiffness != 0.0 || support.damping != 0.0 {
                let psi = bodies[*member].psi;
                couplings.push(Coupling {
                    index: [psi; 3],
                    coef: [1.0, 0.0, 0.0],
                    offset: 0.0,
                    stiffness: support.stiffness,
                    damping: support.damping,
                });
            }
        }
        let omega = frame_speed(set);
        if omega != 0.0 {
            // The pins' lever arm is linearised (the pin moves along e_t), so the planets'
            // centripetal force m·Ω²·(r_c·e_r + d), which passes through the centre, would give
            // the carrier a torque m·Ω²·r_c²·θ_c per planet: the geometric stiffness of that
            // preload cancels it (a rigid turn of the train in the turning frame stays free).
            let planets: f64 = set.planets.iter().map(|&p| bodies[p].mass).sum();
            couplings.push(Coupling {
                index: [carrier.psi; 3],
                coef: [1.0, 0.0, 0.0],
                offset: 0.0,
                stiffness: planets * omega * omega * set.carrier_radius * set.carrier_radius,
                damping: 0.0,
            });
            for &g in set.members().iter().chain(&set.planets) {
                let b = &bodies[g];
                let force = match set.planets.iter().position(|&p| p == g) {
                    Some(n) => {
                        let f = b.mass * omega * omega * set.carrier_radius;
                        let (s, c) = set.planet_angles[n].sin_cos();
                        (f * c, f * s)
                    }
                    None => (0.0, 0.0),
                };
                frames.push(Frame {
                    x: lat(b).x,
                    mass: b.mass,
                    omega,
                    force,
                });
            }
        }
    }
    (couplings, frames)
}

/// The unit line of action of a ring–planet mesh at planet angle `psi` with pressure angle
/// `alpha`, for a ring of sense `sense`: n_r = −sin α·e_r + σ·cos α·e_t.
pub(super) fn ring_line(psi: f64, alpha: f64, sense: f64) -> (f64, f64) {
    let (sp, cp) = psi.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    (-sa * cp - sense * ca * sp, -sa * sp + sense * ca * cp)
}

/// The mesh phase of planet `n`'s sun–planet (`ring` false) or ring–planet mesh relative to
/// planet 1's [mesh cycles] (Parker & Lin 2004): a sun tooth that leaves planet 1 reaches
/// planet n after the sun has turned ψ_n relative to the carrier, so that mesh lags by
/// z_s·ψ_n/2π; the ring turns the other way relative to the carrier, so its mesh leads by
/// z_r·ψ_n/2π. `direction` is the sign of the sun's speed relative to the carrier (+1 when it
/// stands). A phase within 10⁻⁹ of a whole number of cycles is that number: ψ_n in radians
/// from degrees is not exact, and z·ψ_n/2π = 60 − 10⁻¹⁴ would put planet n's mesh at the end of
/// a cycle where planet 1's starts one, on the other side of the switch (its static state, and
/// so its transient, would differ).
pub fn planet_mesh_phase(teeth: f64, psi: f64, ring: bool, direction: f64) -> f64 {
    let exact = teeth * psi / TAU;
    let whole = exact.round();
    let cycles = if (exact - whole).abs() < 1e-9 {
        whole
    } else {
        exact
    };
    if ring {
        direction * cycles
    } else {
        -direction * cycles
    }
}

/// Type of a natural mode of a drivetrain with planetary sets, from its shape (Lin & Parker
/// 1999): `rotational` when no central member of any set moves laterally and every set's
/// planets move alike; `translational` when no central member turns; `planet` when no central
/// member moves at all. A set whose planets are not identical and equally spaced has no such
/// structure: its modes are `mistuned` (planets differ) or `unequally_spaced` (angles or pin
/// position errors). `None` for a mode of none of the kinds.
///
/// `shape(i)` is the mode's mass-weighted value at state index i, complex (re, im) for a
/// gyroscopic system, normalised to unit length; an entry counts as zero below 10⁻⁶.
pub(super) fn mode_type(
    dt: &Drivetrain,
    bodies: &[Body],
    shape: &dyn Fn(usize) -> (f64, f64),
) -> Option<&'static str> {
    if dt.planetary.is_empty() {
        return None;
    }
    if let Some(why) = dt.planetary.iter().find_map(|s| asymmetry(dt, s)) {
        return Some(why);
    }
    let tol = 1e-6;
    let small = |i: usize| {
        let (re, im) = shape(i);
        re.hypot(im) <= tol
    };
    let lateral_still = dt.planetary.iter().all(|s| {
        s.members().iter().all(|&m| {
            let l = bodies[m].lateral.expect("lateral member");
            small(l.x) && small(l.y)
        })
    });
    let turning_still = dt
        .planetary
        .iter()
        .all(|s| s.members().iter().all(|&m| small(bodies[m].psi)));
    let planets_alike = dt.planetary.iter().all(|s| {
        // The planet's (ξ, η, θ), each complex.
        let local = |p: usize, n: usize| {
            let b = &bodies[p];
            let l = b.lateral.expect("lateral planet");
            let (sn, cs) = s.planet_angles[n].sin_cos();
            let ((xr, xi), (yr, yi)) = (shape(l.x), shape(l.y));
            [
                (cs * xr + sn * yr, cs * xi + sn * yi),
                (-sn * xr + cs * yr, -sn * xi + cs * yi),
                shape(b.psi),
            ]
        };
        let first = local(s.planets[0], 0);
        (1..s.planets.len()).all(|n| {
            let other = local(s.planets[n], n);
            (0..3).all(|j| (other[j].0 - first[j].0).hypot(other[j].1 - first[j].1) <= tol)
        })
    });
    match (lateral_still, turning_still) {
        (true, true) => Some("planet"),
        (true, false) if planets_alike => Some("rotational"),
        (false, true) => Some("translational"),
        _ => None,
    }
}

/// Why the set's modes lack Lin & Parker's structure: `mistuned` (planets differ in mass,
/// inertia or base radius), `unequally_spaced` (angles not 360°/N apart, or pin position
/// errors); `None` for identical, equally spaced planets.
pub fn asymmetry(dt: &Drivetrain, set: &PlanetarySet) -> Option<&'static str> {
    let n = set.planets.len();
    let first = &dt.gears[set.planets[0]];
    let same = set.planets.iter().all(|&p| {
        let g = &dt.gears[p];
        g.mass == first.mass && g.inertia == first.inertia && g.base_radius == first.base_radius
    });
    let spaced = set.planet_angles.iter().enumerate().all(|(i, &a)| {
        let ideal = set.planet_angles[0] + TAU * i as f64 / n as f64;
        (a - ideal).abs() < 1e-9
    });
    let errors = set.position_errors.iter().all(|&e| e == 0.0);
    if !same {
        Some("mistuned")
    } else if !(spaced && errors) {
        Some("unequally_spaced")
    } else {
        None
    }
}
