//! `[planetary.NAME]` (docs/drivetrain.md §5): a planetary set's members, its planet meshes and
//! their phases, resolved into gears, meshes and a [`PlanetarySet`] of the [`Drivetrain`].
//!
//! The member tables `[planetary.NAME.sun]`, `…ring`, `…carrier` and `…planet` (one table for
//! all N identical planets) are read like gears; the two planet meshes' keys are the `[meshes]`
//! keys with the prefixes `sun_mesh_` and `ring_mesh_`, read through the path
//! `planetary.NAME#sun_mesh_` so that every message names the key as written. Choices made where
//! docs/drivetrain.md is silent:
//!
//! * a planet mesh's model defaults to `"constant"` when its `stiffness` is given, else to
//!   `"rectangular"`; the energy model is not offered (the ring mesh is internal); the phase is
//!   always `"time"` (the mesh position follows the sun's, or ring's, nominal rotation relative
//!   to the carrier);
//! * `torsional_stiffness` is in N·m/rad (a published k_u on u = r·θ in N/m is k_u·r²);
//! * a member with a torsional support is the set's reaction member for the nominal speeds: the
//!   first of ring, carrier, sun that has one (the ring when none has), and it may not carry a
//!   shaft, motor or load;
//! * with teeth and module, the geometry must close (z_r = z_s + 2·z_p), equally spaced planets
//!   must be assemblable ((z_s + z_r)/N an integer) and neighbouring planets' tip circles must
//!   not overlap.

use super::error::CaseError;
use super::resolve::{full, not_allowed, num, show, Resolver};
use super::schema::Context;
use super::stiffness;
use crate::drivetrain::planetary::planet_mesh_phase;
use crate::drivetrain::{Bearing, Drivetrain, Gear, Mesh, MeshKind, PlanetarySet, Support};
use crate::geometry::{GearRadii, PairGeometry};
use crate::mesh::{MeshForceLaw, MeshPhase};
use std::f64::consts::TAU;
use toml::Value;

/// The gears, meshes and sets of a case's planetary sets.
pub(super) type Sets = (Vec<Gear>, Vec<Mesh>, Vec<PlanetarySet>);

/// One planet mesh's geometry, stiffness, force law and phase offset [mesh cycles].
type PlanetMesh = (PairGeometry, crate::mesh::StiffnessModel, MeshForceLaw, f64);

/// The gears, meshes and sets of every `[planetary.NAME]`, in file order; gear and mesh indices
/// start at `first_gear` and `first_mesh`.
pub(super) fn sets(
    r: &mut Resolver<'_>,
    first_gear: usize,
    first_mesh: usize,
) -> Result<Sets, CaseError> {
    let names: Vec<String> = r
        .input()
        .get("planetary")
        .and_then(Value::as_table)
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default();
    let (mut gears, mut meshes, mut sets) = (Vec::new(), Vec::new(), Vec::new());
    for name in names {
        let g0 = first_gear + gears.len();
        let m0 = first_mesh + meshes.len();
        let (g, m, set) = one_set(r, &name, g0, m0, sets.len())?;
        gears.extend(g);
        meshes.extend(m);
        sets.push(set);
    }
    Ok((gears, meshes, sets))
}

/// The names of set `name`'s gears, in the order [`sets`] lists them: sun, ring, carrier,
/// planets `p1` … `pN` (N as written; 0 when it is not a valid count, which [`sets`] reports).
pub(super) fn member_names(table: &toml::Table, name: &str) -> Vec<String> {
    let n = table
        .get("planetary")
        .and_then(|t| t.get(name))
        .and_then(|t| t.get("planets"))
        .and_then(Value::as_integer)
        .filter(|n| (2..=8).contains(n))
        .unwrap_or(0);
    ["sun", "ring", "carrier"]
        .iter()
        .map(|m| format!("{name}.{m}"))
        .chain((1..=n).map(|i| format!("{name}.p{i}")))
        .collect()
}

/// The names of set `name`'s meshes, in the order [`sets`] lists them: `sp1` … `spN`, then
/// `rp1` … `rpN`.
pub(super) fn mesh_names(table: &toml::Table, name: &str) -> Vec<String> {
    let n = member_names(table, name).len().saturating_sub(3);
    ["s", "r"]
        .iter()
        .flat_map(|m| (1..=n).map(move |i| format!("{name}.{m}p{i}")))
        .collect()
}

/// A sun, ring or planet: its gear, teeth (if given) and base radius.
struct Member {
    gear: Gear,
    teeth: Option<u32>,
    module: Option<f64>,
    support: Support,
}

fn one_set(
    r: &mut Resolver<'_>,
    name: &str,
    g0: usize,
    m0: usize,
    index: usize,
) -> Result<(Vec<Gear>, Vec<Mesh>, PlanetarySet), CaseError> {
    let s = format!("planetary.{name}");
    let n = r.integer_req(&s, "planets")? as usize;
    let alpha_deg = r.real_req(&s, "pressure_angle_deg")?;
    let alpha = alpha_deg.to_radians();
    let angles = planet_angles(r, &s, n)?;
    let errors = match r.real_array(&s, "planet_position_errors")? {
        None => vec![0.0; n],
        Some(e) if e.len() == n => e,
        Some(e) => return Err(count_error(r, &s, "planet_position_errors", e.len(), n)),
    };
    r.record_array(&s, "planet_position_errors", &errors);
    let sun = toothed(r, &format!("{s}.sun"), name, "sun", alpha, None)?;
    let ring = toothed(r, &format!("{s}.ring"), name, "ring", alpha, sun.module)?;
    let planet = toothed(r, &format!("{s}.planet"), name, "planet", alpha, sun.module)?;
    check_radii(r, &s, &sun, &ring)?;
    let carrier = carrier(r, &s, name, &sun, &planet)?;
    let rc = carrier.0.base_radius;
    check_geometry(r, &s, n, &angles, rc, &sun, &ring, &planet)?;
    let kp = r.real_req(&format!("{s}.planet"), "bearing_stiffness")?;
    let cp = r.real_def(&format!("{s}.planet"), "bearing_damping")?;
    let supports = [sun.support, ring.support, carrier.1];
    let held = [1, 2, 0]
        .into_iter()
        .find(|&i| supports[i].stiffness > 0.0)
        .unwrap_or(1);
    let ratio_teeth = match (sun.teeth, ring.teeth, planet.teeth) {
        (Some(a), Some(b), Some(c)) => [a as f64, b as f64, c as f64],
        _ => [
            sun.gear.base_radius,
            ring.gear.base_radius,
            planet.gear.base_radius,
        ],
    };
    let carrier_speed = r.real_def(&s, "carrier_speed_rpm")? * TAU / 60.0;
    let mut gears = vec![sun.gear.clone(), ring.gear.clone(), carrier.0];
    for i in 1..=n {
        let mut p = planet.gear.clone();
        p.name = format!("{name}.p{i}");
        gears.push(p);
    }
    let planets: Vec<usize> = (0..n).map(|i| g0 + 3 + i).collect();
    let mut meshes = Vec::new();
    for (k, (prefix, driver)) in [("sun_mesh_", &sun), ("ring_mesh_", &ring)]
        .into_iter()
        .enumerate()
    {
        let section = format!("{s}#{prefix}");
        let (geometry, stiffness, law, offset) =
            planet_mesh(r, &section, driver, &planet, alpha, rc)?;
        for (i, &psi) in angles.iter().enumerate() {
            meshes.push(Mesh {
                name: format!("{name}.{}p{}", if k == 0 { "s" } else { "r" }, i + 1),
                driver: g0 + k,
                driven: planets[i],
                centre_line: psi,
                geometry,
                stiffness: stiffness.clone(),
                law,
                phase: MeshPhase::Time,
                phase_offset: offset,
                kind: if k == 0 {
                    MeshKind::Sun { set: index }
                } else {
                    MeshKind::Ring { set: index }
                },
                pairs: None,
                centre_distance_variation: false,
            });
        }
    }
    let set = PlanetarySet {
        name: name.to_string(),
        sun: g0,
        ring: g0 + 1,
        carrier: g0 + 2,
        planets,
        sun_meshes: (m0..m0 + n).collect(),
        ring_meshes: (m0 + n..m0 + 2 * n).collect(),
        planet_angles: angles,
        position_errors: errors,
        carrier_radius: rc,
        pressure_angle: alpha,
        planet_bearing: (kp, cp),
        supports,
        ratio_teeth,
        held,
        carrier_speed,
    };
    Ok((gears, meshes, set))
}

/// `planet_angles_deg` [rad]: N increasing angles in [0°, 360°), default equally spaced.
fn planet_angles(r: &mut Resolver<'_>, s: &str, n: usize) -> Result<Vec<f64>, CaseError> {
    let key = "planet_angles_deg";
    let deg = match r.real_array(s, key)? {
        None => (0..n).map(|i| 360.0 * i as f64 / n as f64).collect(),
        Some(a) if a.len() != n => return Err(count_error(r, s, key, a.len(), n)),
        Some(a) => a,
    };
    let ordered = deg.windows(2).all(|w| w[0] < w[1]);
    if !ordered || deg[0] < 0.0 || deg[n - 1] >= 360.0 {
        return Err(not_allowed(
            s,
            key,
            show(r.raw(s, key).expect("given: the default is ordered")),
            "the planet angles must increase and lie in 0 ≤ ψ < 360 (degrees from +X, counter-clockwise)".into(),
        ));
    }
    r.record_array(s, key, &deg);
    Ok(deg.iter().map(|d| d.to_radians()).collect())
}

fn count_error(r: &Resolver<'_>, s: &str, key: &str, got: usize, n: usize) -> CaseError {
    not_allowed(
        s,
        key,
        show(r.raw(s, key).expect("given")),
        format!("it has {got} values; give one per planet, {s}.planets = {n}"),
    )
}

/// A sun, ring or planet: mass, inertia, base radius or teeth (with the sun's module), the
/// bearings (sun and ring) and the torsional support.
fn toothed(
    r: &mut Resolver<'_>,
    s: &str,
    set: &str,
    member: &str,
    alpha: f64,
    sun_module: Option<f64>,
) -> Result<Member, CaseError> {
    let planet = member == "planet";
    let c = Context {
        model: "",
        fit: false,
        energy: false,
        lateral: true,
    };
    r.check_unused(s, &c, "")?;
    let mass = r.real_req(s, "mass")?;
    let inertia = r.real_req(s, "inertia")?;
    let teeth = r.integer(s, "teeth")?.map(|z| z as u32);
    let module = if planet {
        sun_module
    } else {
        r.real(s, "module")?.or(sun_module)
    };
    let base = match (r.real(s, "base_radius")?, teeth, module) {
        (Some(_), Some(_), _) => {
            return Err(not_allowed(
                s,
                "teeth",
                show(r.raw(s, "teeth").expect("given")),
                format!("{s}.base_radius is given too; give either base_radius or teeth (with the sun's module)"),
            ))
        }
        (Some(b), None, _) => b,
        (None, Some(z), Some(m)) => 0.5 * m * z as f64 * alpha.cos(),
        (None, _, _) => return Err(Resolver::missing(s, "base_radius")),
    };
    let base = r.real_or(s, "base_radius", base)?;
    if let Some(z) = teeth {
        r.record(s, "teeth", Value::Integer(z as i64));
    }
    let (bearing, support) = if planet {
        (Bearing::default(), Support::default())
    } else {
        let k = r.real_req(s, "bearing_stiffness")?;
        let c = r.real_def(s, "bearing_damping")?;
        let support = Support {
            stiffness: r.real_def(s, "torsional_stiffness")?,
            damping: r.real_def(s, "torsional_damping")?,
        };
        (Bearing::isotropic(k, c), support)
    };
    let mut gear = member_gear(format!("{set}.{member}"), mass, inertia, base, bearing);
    gear.teeth = teeth.unwrap_or(0);
    gear.pitch_radius = base / alpha.cos();
    Ok(Member {
        gear,
        teeth,
        module,
        support,
    })
}

/// The carrier: a body with x, y, θ whose u is r_c·θ.
fn carrier(
    r: &mut Resolver<'_>,
    s: &str,
    set: &str,
    sun: &Member,
    planet: &Member,
) -> Result<(Gear, Support), CaseError> {
    let c = format!("{s}.carrier");
    let mass = r.real_req(&c, "mass")?;
    let inertia = r.real_req(&c, "inertia")?;
    let radius = match (r.real(&c, "radius")?, sun.teeth, planet.teeth, sun.module) {
        (Some(v), ..) => v,
        (None, Some(zs), Some(zp), Some(m)) => 0.5 * m * (zs + zp) as f64,
        _ => return Err(Resolver::missing(&c, "radius")),
    };
    let radius = r.real_or(&c, "radius", radius)?;
    let k = r.real_req(&c, "bearing_stiffness")?;
    let damping = r.real_def(&c, "bearing_damping")?;
    let support = Support {
        stiffness: r.real_def(&c, "torsional_stiffness")?,
        damping: r.real_def(&c, "torsional_damping")?,
    };
    let bearing = Bearing::isotropic(k, damping);
    let gear = member_gear(format!("{set}.carrier"), mass, inertia, radius, bearing);
    Ok((gear, support))
}

/// A member of a set as a gear body: no teeth (set by the caller where it has them), no
/// eccentricity or runout, its radius r (base radius, or the carrier's radius) as the lever of
/// u = r·θ.
fn member_gear(name: String, mass: f64, inertia: f64, radius: f64, bearing: Bearing) -> Gear {
    Gear {
        name,
        teeth: 0,
        mass,
        inertia,
        eccentricity: 0.0,
        eccentricity_phase: 0.0,
        runout: 0.0,
        runout_phase: 0.0,
        base_radius: radius,
        pitch_radius: radius,
        bearing: Some(bearing),
    }
}

/// The ring must be larger than the sun.
fn check_radii(r: &Resolver<'_>, s: &str, sun: &Member, ring: &Member) -> Result<(), CaseError> {
    let (rs, rr) = (sun.gear.base_radius, ring.gear.base_radius);
    if rr > rs {
        return Ok(());
    }
    let ring_s = format!("{s}.ring");
    let key = if ring.teeth.is_some() {
        "teeth"
    } else {
        "base_radius"
    };
    Err(not_allowed(
        &ring_s,
        key,
        r.shown(&ring_s, key, rr),
        format!(
            "the ring's base radius {} m is not larger than the sun's {} m; the ring must surround the sun",
            num(rr),
            num(rs)
        ),
    ))
}

/// With teeth and module: closure, assembly of equally spaced planets and no overlap of
/// neighbouring planets' tip circles (tip radius r_p + m).
#[allow(clippy::too_many_arguments)]
fn check_geometry(
    r: &Resolver<'_>,
    s: &str,
    n: usize,
    angles: &[f64],
    rc: f64,
    sun: &Member,
    ring: &Member,
    planet: &Member,
) -> Result<(), CaseError> {
    let (Some(zs), Some(zr), Some(zp), Some(m)) = (sun.teeth, ring.teeth, planet.teeth, sun.module)
    else {
        return Ok(());
    };
    let ring_s = format!("{s}.ring");
    if zr != zs + 2 * zp {
        return Err(not_allowed(
            &ring_s,
            "teeth",
            zr.to_string(),
            format!(
                "the set does not close: z_r must be z_s + 2·z_p = {} + 2·{} = {} for coaxial sun and ring",
                zs,
                zp,
                zs + 2 * zp
            ),
        ));
    }
    let equal = r.raw(s, "planet_angles_deg").is_none();
    if equal && (zs + zr) % n as u32 != 0 {
        return Err(not_allowed(
            s,
            "planets",
            n.to_string(),
            format!(
                "equally spaced planets mesh only when (z_s + z_r)/N is an integer; ({zs} + {zr})/{n} is not: change the tooth counts or give planet_angles_deg"
            ),
        ));
    }
    let gap = (0..n)
        .map(|i| {
            let next = if i + 1 < n {
                angles[i + 1]
            } else {
                angles[0] + TAU
            };
            next - angles[i]
        })
        .fold(f64::INFINITY, f64::min);
    let tip = 0.5 * m * zp as f64 + m;
    let spacing = 2.0 * rc * (0.5 * gap).sin();
    if spacing <= 2.0 * tip {
        let key = if equal {
            "planets"
        } else {
            "planet_angles_deg"
        };
        return Err(not_allowed(
            s,
            key,
            r.shown(s, key, n as f64),
            format!(
                "neighbouring planets overlap: their centres are {} m apart (carrier radius {} m, smallest angle {}°) and their tip circles need more than 2·r_a = {} m",
                num(spacing),
                num(rc),
                num(gap.to_degrees()),
                num(2.0 * tip)
            ),
        ));
    }
    Ok(())
}

/// The geometry, stiffness model, force law and phase offset of one planet mesh (sun or ring
/// with a planet), from the keys at `section` (`planetary.NAME#sun_mesh_`).
fn planet_mesh(
    r: &mut Resolver<'_>,
    section: &str,
    driver: &Member,
    planet: &Member,
    alpha: f64,
    rc: f64,
) -> Result<PlanetMesh, CaseError> {
    let model = match r.raw(section, "model") {
        Some(_) => stiffness::model_choice(r, section)?,
        None => {
            let m = if r.raw(section, "stiffness").is_some() {
                "constant"
            } else {
                "rectangular"
            };
            r.record(section, "model", Value::String(m.into()));
            (m, None)
        }
    };
    let (model_name, fit) = model;
    if model_name == "energy" || fit == Some("energy") {
        return Err(not_allowed(
            section,
            "model",
            "\"energy\"".into(),
            "the potential-energy model is not available for planet meshes (the ring mesh is internal); use \"rectangular\", \"constant\", \"fourier\" or \"table\"".into(),
        ));
    }
    let c = Context {
        model: model_name,
        fit: fit.is_some(),
        energy: false,
        lateral: true,
    };
    r.check_unused(section, &c, &full(section, "model"))?;
    let internal = section.ends_with("ring_mesh_");
    let geometry = mesh_geometry(r, section, driver, planet, alpha, rc, internal, model_name)?;
    // Only the mesh's own keys are read (a planet mesh has no energy model and no faults).
    let keys = stiffness::PairKeys {
        mesh: section,
        ratio: section,
        tooth: section,
        blanks: [section, section],
        context: String::new(),
    };
    let stiffness = stiffness::stiffness_model(r, &keys, model_name, fit, &geometry, None)?;
    let (ia, ib) = (driver.gear.inertia, planet.gear.inertia);
    let (ra, rb) = (driver.gear.base_radius, planet.gear.base_radius);
    let law = MeshForceLaw {
        backlash: r.real_def(section, "backlash")?,
        damping_ratio: r.real_def(section, "damping_ratio")?,
        equivalent_mass: ia * ib / (ib * ra * ra + ia * rb * rb),
    };
    let varies = !matches!(stiffness, crate::mesh::StiffnessModel::Constant { .. });
    if varies && (driver.teeth.is_none() || planet.teeth.is_none()) {
        let s = section.split_once('#').expect("a planet-mesh path").0;
        let who = if driver.teeth.is_none() {
            &driver.gear.name
        } else {
            &planet.gear.name
        };
        let member = who.rsplit('.').next().unwrap_or("sun");
        let member = if member.starts_with('p') && member != "planet" {
            "planet"
        } else {
            member
        };
        return Err(CaseError::Missing {
            key: format!("{s}.{member}.teeth"),
            expected: format!(
                "the number of teeth z [-]: the stiffness of {} varies over the mesh cycle, and the mesh frequency and the planets' mesh phases need the tooth counts",
                full(section, "model")
            ),
        });
    }
    Ok((
        geometry,
        stiffness,
        law,
        r.real_def(section, "phase_offset")?,
    ))
}

/// The pair geometry of a planet mesh: the driver (sun or ring) as `pinion`, the planet as
/// `gear`, at the set's pressure angle; its contact ratio is `contact_ratio` or, with teeth and
/// module, the involute one (external sun mesh, internal ring mesh).
#[allow(clippy::too_many_arguments)]
fn mesh_geometry(
    r: &mut Resolver<'_>,
    section: &str,
    driver: &Member,
    planet: &Member,
    alpha: f64,
    rc: f64,
    internal: bool,
    model: &str,
) -> Result<PairGeometry, CaseError> {
    let radii = |m: &Member, sign: f64| {
        let base = m.gear.base_radius;
        let pitch = base / alpha.cos();
        let tip = match m.module {
            Some(module) if m.teeth.is_some() => pitch + sign * module,
            _ => f64::NAN,
        };
        GearRadii {
            teeth: m.teeth.unwrap_or(0),
            pitch,
            base,
            tip,
        }
    };
    let pinion = radii(driver, if internal { -1.0 } else { 1.0 });
    let gear = radii(planet, 1.0);
    let module = driver.module.unwrap_or(f64::NAN);
    let base_pitch = match driver.teeth {
        Some(z) => TAU * pinion.base / z as f64,
        None => f64::NAN,
    };
    let along = |g: &GearRadii| (g.tip * g.tip - g.base * g.base).sqrt();
    let involute = if internal {
        (along(&gear) - along(&pinion) + rc * alpha.sin()) / base_pitch
    } else {
        (along(&pinion) + along(&gear) - rc * alpha.sin()) / base_pitch
    };
    let ratio = match r.real(section, "contact_ratio")? {
        Some(e) => e,
        None if involute.is_finite() => involute,
        None if model == "rectangular" => return Err(Resolver::missing(section, "contact_ratio")),
        None => f64::NAN,
    };
    if ratio.is_finite() {
        r.record(section, "contact_ratio", Value::Float(ratio));
    }
    if model == "rectangular" && !(1.0..2.0).contains(&ratio) {
        return Err(not_allowed(
            section,
            "contact_ratio",
            r.shown(section, "contact_ratio", ratio),
            format!(
                "the rectangular wave needs 1 ≤ ε < 2; this mesh has ε = {}",
                num(ratio)
            ),
        ));
    }
    Ok(PairGeometry {
        module,
        pressure_angle: alpha,
        operating_pressure_angle: alpha,
        addendum_coefficient: 1.0,
        pinion,
        gear,
        centre_distance: rc,
        base_pitch,
        involute_contact_ratio: involute,
        contact_ratio: ratio,
    })
}

/// After the kinematics: each planet mesh's phase offset gains its planet's phase relative to
/// planet 1 (Parker & Lin 2004, [`planet_mesh_phase`]) for the sun's sense of rotation relative
/// to the carrier. `ratio(g)` is gear g's speed ratio.
pub(super) fn phase_meshes(dt: &mut Drivetrain, ratio: impl Fn(usize) -> f64) {
    for set in &dt.planetary {
        let relative = ratio(set.sun) - ratio(set.carrier);
        let direction = if relative < 0.0 { -1.0 } else { 1.0 };
        for (list, ring) in [(&set.sun_meshes, false), (&set.ring_meshes, true)] {
            for (n, &k) in list.iter().enumerate() {
                let m = &mut dt.meshes[k];
                let z = m.geometry.pinion.teeth as f64;
                let psi = set.planet_angles[n] - set.planet_angles[0];
                m.phase_offset += planet_mesh_phase(z, psi, ring, direction);
            }
        }
    }
}
