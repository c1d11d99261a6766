//! The names a case file may use: one table of key definitions ([`KEYS`]) for both formats.
//!
//! Every key is defined once, here: its section, unit, type, default (a value, **required**, or
//! derived from other keys), allowed range, the models that read it, a one-line meaning (used in
//! error messages: "the mesh damping ratio ξ_m [-] must satisfy 0 ≤ value < 1") and its usual
//! range (values outside it resolve, with a warning). The resolver reads every value through
//! this table, `--set` and sweeps accept exactly its keys, and [`key_table_markdown`] writes the
//! README's key table from it. A key not listed here is an error, so a misspelt key never
//! silently falls back to its default.
//!
//! Sections are either plain (`[mesh]`, keys `mesh.KEY`) or element tables (`[gears.NAME]`,
//! keys `gears.NAME.KEY`), and belong to the pair format, the drivetrain format
//! (the README's case-file table) or both (`[case]`, `[simulation]`).

/// One end of an allowed interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// No bound.
    Unbounded,
    /// Excluded bound.
    Open(f64),
    /// Included bound.
    Closed(f64),
}

/// An allowed interval of a real-valued key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    lo: End,
    hi: End,
}

impl Range {
    /// Any finite number.
    pub const ANY: Range = Range::new(End::Unbounded, End::Unbounded);
    /// value > 0.
    pub const POSITIVE: Range = Range::new(End::Open(0.0), End::Unbounded);
    /// value ≥ 0.
    pub const NON_NEGATIVE: Range = Range::new(End::Closed(0.0), End::Unbounded);

    /// The interval between `lo` and `hi`.
    pub const fn new(lo: End, hi: End) -> Self {
        Range { lo, hi }
    }

    /// Whether `v` lies in the interval.
    pub fn contains(&self, v: f64) -> bool {
        let lo_ok = match self.lo {
            End::Unbounded => true,
            End::Open(a) => v > a,
            End::Closed(a) => v >= a,
        };
        let hi_ok = match self.hi {
            End::Unbounded => true,
            End::Open(b) => v < b,
            End::Closed(b) => v <= b,
        };
        lo_ok && hi_ok
    }

    /// "0 ≤ value < 1", "value > 0", "any finite number".
    pub fn condition(&self) -> String {
        use super::resolve::num;
        let lo = match self.lo {
            End::Unbounded => None,
            End::Open(a) => Some((num(a), "<", ">")),
            End::Closed(a) => Some((num(a), "≤", "≥")),
        };
        let hi = match self.hi {
            End::Unbounded => None,
            End::Open(b) => Some((num(b), "<")),
            End::Closed(b) => Some((num(b), "≤")),
        };
        match (lo, hi) {
            (None, None) => "any finite number".to_string(),
            (Some((a, _, rel)), None) => format!("value {rel} {a}"),
            (None, Some((b, rel))) => format!("value {rel} {b}"),
            (Some((a, rel_lo, _)), Some((b, rel_hi))) => format!("{a} {rel_lo} value {rel_hi} {b}"),
        }
    }

    /// What a value must do, for messages: "satisfy 0 ≤ value < 1", "be a finite number".
    pub fn describe(&self) -> String {
        match (self.lo, self.hi) {
            (End::Unbounded, End::Unbounded) => "be a finite number".to_string(),
            _ => format!("satisfy {}", self.condition()),
        }
    }
}

/// The type of a key's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A finite real number in the range (integers accepted).
    Real(Range),
    /// An integer `lo ≤ value ≤ hi`.
    Integer(i64, i64),
    /// Free text.
    Text,
    /// One of these strings.
    Choice(&'static [&'static str]),
    /// `true` or `false`.
    Bool,
    /// An array of finite real numbers.
    Reals,
    /// The name of an element of this kind (`"gear"`, `"body"`, `"mesh"`).
    Reference(&'static str),
    /// An array of this many names of elements of this kind.
    References(usize, &'static str),
    /// An array of tables (`[[gear.faults]]`), each with these keys of the same section, read
    /// with their definitions there.
    Tables(&'static [&'static str]),
}

/// What a key is when it is not given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Default {
    /// It must be given (where it is read).
    Required,
    /// This number.
    Real(f64),
    /// This integer.
    Integer(i64),
    /// This boolean.
    Bool(bool),
    /// This string (the first of a choice).
    Text(&'static str),
    /// An empty array.
    Empty,
    /// Derived from other keys, as described.
    Derived(&'static str),
    /// Absent; what that means.
    Absent(&'static str),
}

/// Which configurations read a key (else giving it is an error, since it would be ignored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Use {
    /// Every configuration.
    Always,
    /// The section's (element's) `model` is one of these.
    Models(&'static [&'static str]),
    /// The potential-energy stiffness model (`model = "energy"`, or `"fourier"` fitted to it);
    /// for a gear, one of its meshes.
    Energy,
    /// Every stiffness model but the energy model (which computes ε itself).
    NotEnergy,
    /// `model = "fourier"` given as a series (without `fourier_fit_harmonics`).
    FourierSeries,
    /// `model = "fourier"` (the fit's harmonics).
    Fourier,
    /// `model = "fourier"` with `fourier_fit_harmonics`.
    FourierFit,
    /// A gear on bearings (`lateral = true`).
    Lateral,
}

/// The configuration a section is read in, for [`Use::reads`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Context<'a> {
    /// The section's `model` (stiffness, motor or load model; "" where there is none).
    pub model: &'a str,
    /// A Fourier series fitted to another model (`fourier_fit_harmonics` given).
    pub fit: bool,
    /// The energy model is used (by this pair, or by a mesh of this gear).
    pub energy: bool,
    /// The gear has lateral degrees of freedom.
    pub lateral: bool,
}

impl Use {
    /// Whether a section in configuration `c` reads a key of this use.
    pub fn reads(&self, c: &Context<'_>) -> bool {
        match self {
            Use::Always => true,
            Use::Models(models) => models.contains(&c.model),
            Use::Energy => c.energy,
            Use::NotEnergy => !c.energy,
            Use::FourierSeries => c.model == "fourier" && !c.fit,
            Use::Fourier => c.model == "fourier",
            Use::FourierFit => c.model == "fourier" && c.fit,
            Use::Lateral => c.lateral,
        }
    }

    /// The configurations that read it, for messages and the README: `model = "constant"`.
    pub fn describe(&self, model_key: &str) -> String {
        let quoted = |m: &[&str]| {
            let q: Vec<String> = m.iter().map(|s| format!("\"{s}\"")).collect();
            match q.len() {
                0 | 1 => q.concat(),
                n => format!("{} or {}", q[..n - 1].join(", "), q[n - 1]),
            }
        };
        let fit = model_key.replace("model", "fourier_fit_harmonics");
        match self {
            Use::Always => String::new(),
            Use::Models(m) => format!("{model_key} = {}", quoted(m)),
            Use::Energy => format!("{model_key} = \"energy\" (or \"fourier\" fitted to it)"),
            Use::NotEnergy => format!(
                "{model_key} = \"rectangular\", \"constant\", \"fourier\" or \"table\" (the energy model computes ε from the tooth geometry)"
            ),
            Use::FourierSeries => format!("{model_key} = \"fourier\" without {fit}"),
            Use::Fourier => format!("{model_key} = \"fourier\""),
            Use::FourierFit => format!("{model_key} = \"fourier\" with {fit}"),
            Use::Lateral => "lateral = true (a gear on bearings)".to_string(),
        }
    }
}

/// The range real gears and drives have; a value outside it resolves with a warning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Usual {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// What the range is of ("for gears"); may be empty.
    pub context: &'static str,
    /// Hint for a value above it ("did you mean millimetres?"); may be empty.
    pub above: &'static str,
    /// Hint for a value below it; may be empty.
    pub below: &'static str,
}

/// The case formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// the README's case-file table: one pair, `[pinion]`, `[gear]`, `[geometry]`, `[mesh]`, `[bearings]`, `[load]`.
    Pair,
    /// the README's case-file table: `[system]`, `[gears.NAME]`, `[rotors.NAME]`, … `[loads.NAME]`.
    Drivetrain,
    /// Both formats (`[case]`, `[simulation]`).
    Both,
}

/// A section of a case file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Name (`mesh`, `gears`).
    pub name: &'static str,
    /// An element table (`[gears.NAME]`) rather than a plain section.
    pub elements: bool,
    /// Format it belongs to.
    pub format: Format,
    /// The element kind in messages ("gear"), or what the section holds.
    pub what: &'static str,
}

impl Section {
    /// `[mesh]` or `[gears.NAME]`.
    pub fn header(&self) -> String {
        match self.name {
            "planetary.central" => return "[planetary.NAME.sun], [planetary.NAME.ring]".into(),
            "planetary.carrier" => return "[planetary.NAME.carrier]".into(),
            "planetary.planet" => return "[planetary.NAME.planet]".into(),
            PLANET_MESH => return "[planetary.NAME]".into(),
            _ => {}
        }
        if self.elements {
            format!("[{}.NAME]", self.name)
        } else {
            format!("[{}]", self.name)
        }
    }
}

/// Every section, in the order the README lists them.
pub const SECTIONS: &[Section] = &[
    sec("case", Format::Both, "the case"),
    sec("simulation", Format::Both, "the run"),
    sec("pinion", Format::Pair, "the driving gear"),
    sec("gear", Format::Pair, "the driven gear"),
    sec("geometry", Format::Pair, "the tooth geometry"),
    sec("mesh", Format::Pair, "the mesh"),
    sec("bearings", Format::Pair, "the bearings"),
    sec("load", Format::Pair, "the drive"),
    sec("system", Format::Drivetrain, "the system"),
    elements("gears", "gear"),
    elements("rotors", "rotor"),
    elements("shafts", "shaft"),
    elements("meshes", "mesh"),
    elements("motors", "motor"),
    elements("loads", "load"),
    elements("planetary", "planetary set"),
    member(
        "planetary.central",
        "the sun or the ring of a planetary set",
    ),
    member("planetary.carrier", "the carrier of a planetary set"),
    member("planetary.planet", "each planet of a planetary set"),
    member(
        PLANET_MESH,
        "the sun–planet and ring–planet meshes of a planetary set",
    ),
];

const fn member(name: &'static str, what: &'static str) -> Section {
    Section {
        name,
        elements: false,
        format: Format::Drivetrain,
        what,
    }
}

const fn sec(name: &'static str, format: Format, what: &'static str) -> Section {
    Section {
        name,
        elements: false,
        format,
        what,
    }
}

const fn elements(name: &'static str, what: &'static str) -> Section {
    Section {
        name,
        elements: true,
        format: Format::Drivetrain,
        what,
    }
}

/// One key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyDef {
    /// Section name (`mesh`, or `gears` for `[gears.NAME]`).
    pub section: &'static str,
    /// Name inside its section, e.g. `damping_ratio`.
    pub name: &'static str,
    /// Unit (`-` for none).
    pub unit: &'static str,
    /// Type and allowed range.
    pub kind: Kind,
    /// Default.
    pub default: Default,
    /// A further condition the resolver checks ("< the base radius"); may be empty.
    pub also: &'static str,
    /// Which configurations read it.
    pub used: Use,
    /// What the key sets, with its unit, as used in messages ("the mesh damping ratio ξ_m [-]").
    pub what: &'static str,
    /// Usual range, if the key has one.
    pub usual: Option<Usual>,
    /// Format restriction inside a shared section (`simulation.grid_mesh`).
    pub format: Format,
}

impl KeyDef {
    const fn at(mut self, section: &'static str) -> Self {
        self.section = section;
        self
    }
    const fn def(mut self, default: Default) -> Self {
        self.default = default;
        self
    }
    const fn used(mut self, used: Use) -> Self {
        self.used = used;
        self
    }
    const fn also(mut self, also: &'static str) -> Self {
        self.also = also;
        self
    }
    const fn what(mut self, what: &'static str) -> Self {
        self.what = what;
        self
    }
    const fn usual(mut self, lo: f64, hi: f64, context: &'static str) -> Self {
        self.usual = Some(Usual {
            lo,
            hi,
            context,
            above: "",
            below: "",
        });
        self
    }
    const fn above(mut self, hint: &'static str) -> Self {
        if let Some(u) = self.usual.as_mut() {
            u.above = hint;
        }
        self
    }
    const fn below(mut self, hint: &'static str) -> Self {
        if let Some(u) = self.usual.as_mut() {
            u.below = hint;
        }
        self
    }
    const fn only(mut self, format: Format) -> Self {
        self.format = format;
        self
    }

    /// `mesh.damping_ratio`, `gears.NAME.teeth`.
    pub fn pattern(&self) -> String {
        match section(self.section) {
            Some(s) if s.elements => format!("{}.NAME.{}", self.section, self.name),
            _ => format!("{}.{}", self.section, self.name),
        }
    }
}

const fn key(
    name: &'static str,
    unit: &'static str,
    kind: Kind,
    default: Default,
    what: &'static str,
) -> KeyDef {
    KeyDef {
        section: "",
        name,
        unit,
        kind,
        default,
        also: "",
        used: Use::Always,
        what,
        usual: None,
        format: Format::Both,
    }
}

const fn real(name: &'static str, unit: &'static str, range: Range, what: &'static str) -> KeyDef {
    key(name, unit, Kind::Real(range), Default::Required, what)
}

const fn between(lo: End, hi: End) -> Range {
    Range::new(lo, hi)
}

use End::{Closed, Open, Unbounded};
use Range as R;

const MM: &str = "(did you mean millimetres?)";
const DEGREES: &str = "(the key is in degrees, not radians)";

/// Keys that are alternatives: in a table of `section`, the keys of one group replace the keys
/// of the other. `--set` and sweeps setting a key of one group remove the other group's keys
/// from that table (setting a diameter-defined shaft's `stiffness` overrides its diameter).
pub const ALTERNATIVES: &[(&str, &[&str], &[&str])] = &[(
    "shafts",
    &["stiffness"],
    &["diameter", "length", "shear_modulus"],
)];

/// The keys that setting `key` in a table of `section` replaces (see [`ALTERNATIVES`]).
pub fn replaced_by(section: &str, key: &str) -> &'static [&'static str] {
    for (s, a, b) in ALTERNATIVES {
        if *s == section {
            if a.contains(&key) {
                return b;
            }
            if b.contains(&key) {
                return a;
            }
        }
    }
    &[]
}

/// The `[mesh] model` / `[meshes.NAME] model` values; the first is the default.
pub const STIFFNESS_MODELS: &[&str] = &["rectangular", "constant", "energy", "fourier", "table"];
/// The `[motors.NAME] model` values.
pub const MOTOR_MODELS: &[&str] = &["constant_torque", "constant_speed", "induction", "dc", "pi"];
/// The `[loads.NAME] model` values.
pub const LOAD_MODELS: &[&str] = &["constant", "quadratic", "table", "balanced"];

// Gear bodies: `[pinion]`, `[gear]` and `[gears.NAME]`.
const TEETH: KeyDef = key(
    "teeth",
    "-",
    Kind::Integer(5, 10_000),
    Default::Required,
    "the number of teeth z [-]",
)
.usual(6.0, 500.0, "for spur gears");
const MASS: KeyDef =
    real("mass", "kg", R::POSITIVE, "the mass m [kg]").usual(1e-3, 1e4, "for gears");
const INERTIA: KeyDef = real(
    "inertia",
    "kg·m²",
    R::POSITIVE,
    "the moment of inertia about the mass centre I [kg·m²]",
)
.def(Default::Derived("½·m·r² on the pitch radius r = m·z/2"))
.usual(1e-9, 1e4, "for gears");
const ECCENTRICITY: KeyDef = real(
    "eccentricity",
    "m",
    R::NON_NEGATIVE,
    "the mass eccentricity ρ [m]",
)
.def(Default::Real(0.0))
.also("< the base radius m·z/2·cos α")
.usual(0.0, 5e-3, "for gears")
.above(MM);
const ECCENTRICITY_PHASE: KeyDef = real(
    "eccentricity_phase_deg",
    "deg",
    R::ANY,
    "the initial angle of the mass eccentricity β [deg]",
)
.def(Default::Real(0.0));
const RUNOUT: KeyDef = real(
    "runout",
    "m",
    R::NON_NEGATIVE,
    "the runout (geometric eccentricity of the pitch circle) e [m]",
)
.def(Default::Real(0.0))
.also("< the base radius")
.usual(0.0, 2e-4, "for gears (ISO 1328 radial runout: 5–100 µm)")
.above(MM);
const RUNOUT_PHASE: KeyDef = real(
    "runout_phase_deg",
    "deg",
    R::ANY,
    "the initial angle of the runout γ [deg]",
)
.def(Default::Real(0.0));
/// The `fault` values of a gear (docs/model.md §4b); the first is the default.
pub const FAULTS: &[&str] = &["none", "crack", "spall", "chipped_tip"];
// Local tooth faults (crate::mesh::fault): the energy model's, on one tooth of the gear.
const FAULT: KeyDef = key(
    "fault",
    "-",
    Kind::Choice(FAULTS),
    Default::Text("none"),
    "the local tooth fault of one tooth",
)
.used(Use::Energy)
.also("≠ \"none\" needs the energy model itself (a Fourier series fitted to it is refused)");
const FAULT_TOOTH: KeyDef = key(
    "fault_tooth",
    "-",
    Kind::Integer(0, 10_000),
    Default::Integer(0),
    "the faulty tooth k: 0 is the first of the gear's teeth to come into mesh (the pair entering at mesh position u = 0), counting on in mesh order [-]",
)
.used(Use::Energy)
.also("< teeth; with fault ≠ \"none\"");
const CRACK_DEPTH: KeyDef = real(
    "crack_depth",
    "m",
    R::NON_NEGATIVE,
    "the root crack's depth q along the crack [m]",
)
.used(Use::Energy)
.also("with fault = \"crack\"; q·sin(crack angle) < the half-thickness of the root's critical section, where the crack starts (the crack stops short of the centre line)")
.above(MM);
const CRACK_ANGLE: KeyDef = real(
    "crack_angle_deg",
    "deg",
    between(Open(0.0), Closed(90.0)),
    "the root crack's angle υ to the tooth centre line [deg]",
)
.def(Default::Real(45.0))
.used(Use::Energy)
.also("with fault = \"crack\"");
const SPALL_START: KeyDef = real(
    "spall_start",
    "-",
    between(Closed(0.0), Closed(1.0)),
    "the spall's start along the tooth's path of contact, a fraction (0: where its contact begins) [-]",
)
.used(Use::Energy)
.also("< spall_end; with fault = \"spall\"");
const SPALL_END: KeyDef = real(
    "spall_end",
    "-",
    between(Closed(0.0), Closed(1.0)),
    "the spall's end along the tooth's path of contact, a fraction [-]",
)
.used(Use::Energy)
.also("> spall_start; with fault = \"spall\"");
const SPALL_WIDTH: KeyDef = real(
    "spall_width",
    "m",
    R::NON_NEGATIVE,
    "the spall's width across the face w [m]",
)
.used(Use::Energy)
.also("< the face width; with fault = \"spall\"")
.above(MM);
const SPALL_DEPTH: KeyDef = real(
    "spall_depth",
    "m",
    R::NON_NEGATIVE,
    "the spall's depth into the flank [m]",
)
.used(Use::Energy)
.also("with fault = \"spall\"; 0 is no spall")
.above(MM);
/// The keys of one fault, as single keys of a gear and in each table of its `faults` array.
pub const FAULT_KEYS: &[&str] = &[
    "fault",
    "fault_tooth",
    "crack_depth",
    "crack_angle_deg",
    "spall_start",
    "spall_end",
    "spall_width",
    "spall_depth",
    "tip_loss",
];
const FAULT_LIST: KeyDef = key(
    "faults",
    "-",
    Kind::Tables(FAULT_KEYS),
    Default::Empty,
    "the gear's list of local tooth faults, one [[…faults]] table of fault keys each",
)
.used(Use::Energy)
.also("each table: fault (required), fault_tooth and that fault's keys, with their own ranges; on one tooth at most one crack, one spall and one chipped tip; the single keys (fault = … ≠ \"none\") are one more fault beside them");
const TIP_LOSS: KeyDef = real(
    "tip_loss",
    "m",
    R::NON_NEGATIVE,
    "the height removed from the chipped tooth's tip across the face [m]",
)
.used(Use::Energy)
.also("< the addendum; with fault = \"chipped_tip\"")
.above(MM);
const FACE_WIDTH: KeyDef = real("face_width", "m", R::POSITIVE, "the face width L [m]")
    .used(Use::Energy)
    .usual(1e-3, 0.5, "for gears")
    .above(MM);
const YOUNGS: KeyDef = real(
    "youngs_modulus",
    "Pa",
    R::POSITIVE,
    "Young's modulus E [Pa]",
)
.def(Default::Real(206e9))
.used(Use::Energy)
.usual(1e9, 5e11, "for gear materials");
const POISSON: KeyDef = real(
    "poissons_ratio",
    "-",
    between(Open(-1.0), Open(0.5)),
    "Poisson's ratio ν [-]",
)
.def(Default::Real(0.3))
.used(Use::Energy)
.usual(0.2, 0.45, "for gear materials");
const BORE: KeyDef = real(
    "bore_diameter",
    "m",
    R::POSITIVE,
    "the bore (rim inner) diameter [m]",
)
.used(Use::Energy)
.also("< the root diameter")
.usual(1e-3, 1.0, "for gears")
.above(MM);
const PROFILE_SHIFT: KeyDef = real(
    "profile_shift",
    "-",
    between(Closed(-2.0), Closed(2.0)),
    "the profile shift coefficient x [-]",
)
.def(Default::Real(0.0))
.used(Use::Energy)
.usual(-1.0, 1.0, "");
const CUTTER_TIP: KeyDef = real(
    "cutter_tip_radius_coefficient",
    "-",
    R::NON_NEGATIVE,
    "the tip radius of the generating rack cutter ρ_fP/m [-]",
)
.def(Default::Real(crate::mesh::root::DEFAULT_CUTTER_TIP_RADIUS_COEFFICIENT))
.used(Use::Energy)
.also("≤ (π/4 − h_f·tan α)·cos α/(1 − sin α) (0.4719 for 20°, h_f = 1.25): the two tip fillets of the cutter must not overlap")
.usual(0.2, 0.45, "(ISO 53:1998 profile A: 0.38)");

// Manufacturing errors (crate::mesh::pairs): the tooth-pair contact of the energy model.
/// The `tip_relief_shape` values; the first is the default.
pub const RELIEF_SHAPES: &[&str] = &["linear", "parabolic"];
const TIP_RELIEF: KeyDef = real(
    "tip_relief",
    "m",
    R::NON_NEGATIVE,
    "the tip relief C_a: material removed from the flank at the tip [m]",
)
.def(Default::Real(0.0))
.used(Use::Energy)
.also("> 0 needs tip_relief_length; makes the mesh a tooth-pair mesh")
.usual(0.0, 1e-4, "for gears (tip reliefs of 5–50 µm)")
.above(MM);
const TIP_RELIEF_LENGTH: KeyDef = real(
    "tip_relief_length",
    "m",
    R::NON_NEGATIVE,
    "the length of the tip relief along the involute profile, from the tip down [m]",
)
.def(Default::Real(0.0))
.used(Use::Energy)
.also("> 0 with tip_relief > 0; ≤ the involute's length (r_a² − r_b²)/(2r_b)")
.above(MM);
const TIP_RELIEF_SHAPE: KeyDef = key(
    "tip_relief_shape",
    "-",
    Kind::Choice(RELIEF_SHAPES),
    Default::Text("linear"),
    "the tip relief's shape (C·x or C·x² along the relief)",
)
.used(Use::Energy);
const PITCH_DEVIATIONS: KeyDef = key(
    "pitch_deviations",
    "m",
    Kind::Reals,
    Default::Empty,
    "the single pitch deviations f_k of teeth k = 0 … z − 1, positive when tooth k's loaded flank lies further from its mate [m]",
)
.used(Use::Energy)
.also("as many as the teeth, summing to 0; not with accuracy_grade; makes the mesh a tooth-pair mesh");
const ACCURACY_GRADE: KeyDef = key(
    "accuracy_grade",
    "-",
    Kind::Integer(1, 11),
    Default::Absent("no generated pitch deviations"),
    "the ISO 1328-1:2013 accuracy grade whose single pitch tolerance f_pT the generated pitch deviations are drawn within [-]",
)
.used(Use::Energy)
.also("not with pitch_deviations; makes the mesh a tooth-pair mesh");
const ERROR_SEED: KeyDef = key(
    "error_seed",
    "-",
    Kind::Integer(0, i64::MAX),
    Default::Integer(0),
    "the seed of the pitch deviations generated from accuracy_grade [-]",
)
.used(Use::Energy)
.also("with accuracy_grade");

// Tooth geometry: `[geometry]` and `[gears.NAME]`.
const MODULE: KeyDef = real("module", "m", R::POSITIVE, "the module m [m]")
    .usual(0.2e-3, 50e-3, "for gears")
    .above(MM);
const PRESSURE_ANGLE: KeyDef = real(
    "pressure_angle_deg",
    "deg",
    between(Open(0.0), Open(45.0)),
    "the pressure angle α [deg]",
)
.usual(14.5, 30.0, "for involute gears")
.below(DEGREES);
const ADDENDUM: KeyDef = real(
    "addendum_coefficient",
    "-",
    between(Open(0.0), Closed(2.0)),
    "the addendum coefficient h_a [-]",
)
.def(Default::Real(1.0))
.usual(0.8, 1.3, "");
const DEDENDUM: KeyDef = real(
    "dedendum_coefficient",
    "-",
    between(Open(0.0), Closed(3.0)),
    "the dedendum coefficient h_f [-]",
)
.def(Default::Real(1.25))
.used(Use::Energy)
.also("≥ the addendum coefficient")
.usual(1.0, 1.6, "");
const CONTACT_RATIO: KeyDef = real(
    "contact_ratio",
    "-",
    between(Closed(1.0), Unbounded),
    "the contact ratio ε [-]",
)
.def(Default::Derived("the involute ε of the pair"))
.used(Use::NotEnergy)
.also("< 2 with model = \"rectangular\"")
.usual(1.0, 2.5, "for spur gears");

// Mesh stiffness and force: `[mesh]` and `[meshes.NAME]`.
const MODEL: KeyDef = key(
    "model",
    "-",
    Kind::Choice(STIFFNESS_MODELS),
    Default::Text("rectangular"),
    "the mesh stiffness model",
);
const SINGLE: KeyDef = real(
    "single_tooth_stiffness",
    "N/m",
    R::POSITIVE,
    "the single-tooth-pair stiffness k_s [N/m]",
)
.def(Default::Real(1.3e8))
.usual(1e7, 1e10, "for steel spur gears");
const DOUBLE: KeyDef = real(
    "double_tooth_stiffness",
    "N/m",
    R::POSITIVE,
    "the double-tooth-pair stiffness k_d [N/m]",
)
.def(Default::Real(2.5e8))
.usual(1e7, 1e10, "for steel spur gears");
const STIFFNESS: KeyDef = real(
    "stiffness",
    "N/m",
    R::NON_NEGATIVE,
    "the constant mesh stiffness k [N/m]",
)
.def(Default::Derived(
    "k̄ = k_d(ε−1) + k_s(2−ε); 0 removes the mesh",
))
.used(Use::Models(&["constant"]))
.usual(0.0, 1e10, "for steel spur gears");
const DAMPING_RATIO: KeyDef = real(
    "damping_ratio",
    "-",
    between(Closed(0.0), Open(1.0)),
    "the mesh damping ratio ξ_m [-]",
)
.def(Default::Real(0.10))
.usual(0.0, 0.2, "for gear meshes");
const BACKLASH: KeyDef = real(
    "backlash",
    "m",
    R::NON_NEGATIVE,
    "the backlash half-clearance b0 [m]",
)
.def(Default::Real(5e-5))
.usual(0.0, 1e-3, "for gears")
.above(MM);
const PHASE: KeyDef = key(
    "phase",
    "-",
    Kind::Choice(&["time", "angle"]),
    Default::Text("time"),
    "the mesh phase (what drives the mesh cycle)",
);
const FOURIER_MEAN: KeyDef = real(
    "fourier_mean",
    "N/m",
    R::POSITIVE,
    "the mean of the Fourier stiffness k̄ [N/m]",
)
.def(Default::Derived("k̄ of the rectangular wave"))
.used(Use::FourierSeries)
.usual(1e7, 1e10, "for steel spur gears");
const FOURIER_AMPLITUDES: KeyDef = key(
    "fourier_amplitudes",
    "N/m",
    Kind::Reals,
    Default::Empty,
    "the Fourier stiffness amplitudes a_1, a_2, … [N/m]",
)
.used(Use::FourierSeries);
const FOURIER_PHASES: KeyDef = key(
    "fourier_phases_deg",
    "deg",
    Kind::Reals,
    Default::Derived("all 0"),
    "the Fourier stiffness phases φ_1, φ_2, … [deg]",
)
.used(Use::FourierSeries);
const FIT_HARMONICS: KeyDef = key(
    "fourier_fit_harmonics",
    "-",
    Kind::Integer(1, 1000),
    Default::Absent("the series of fourier_mean, fourier_amplitudes"),
    "the number of harmonics fitted to fourier_fit_model [-]",
)
.used(Use::Fourier);
const FIT_MODEL: KeyDef = key(
    "fourier_fit_model",
    "-",
    Kind::Choice(&["rectangular", "energy"]),
    Default::Text("rectangular"),
    "the stiffness model the Fourier series is fitted to",
)
.used(Use::FourierFit);
const TOOTH_PAIRS: KeyDef = key(
    "tooth_pairs",
    "-",
    Kind::Bool,
    Default::Bool(false),
    "whether each tooth pair in contact is its own spring with its own separation (the tooth-pair contact; on by itself when a gear has tip relief or pitch deviations) [-]",
)
.used(Use::Models(&["energy"]));
const CENTRE_DISTANCE_VARIATION: KeyDef = key(
    "centre_distance_variation",
    "-",
    Kind::Bool,
    Default::Bool(false),
    "whether the gears' runout moves the operating centre distance a(t) and with it the backlash b(a) = b0 + (r_b1 + r_b2)·(inv α_w(a) − inv α_w0), cos α_w = (r_b1 + r_b2)/a, and the contact ratio: each pair enters s = (√(a² − R²) − √(a0² − R²))/p_b mesh cycles later, R = r_b1 + r_b2, and the line of action, at α_w(a) to the normal of the turned line through the pitch centres (docs/model.md §3a) [-]",
);
const TABLE_FILE: KeyDef = key(
    "table_file",
    "-",
    Kind::Text,
    Default::Required,
    "the stiffness table file (CSV mesh_fraction,stiffness; path relative to the case file)",
)
.used(Use::Models(&["table"]));
const TABLE_SWITCHES: KeyDef = key(
    "table_switches",
    "-",
    Kind::Reals,
    Default::Empty,
    "the mesh fractions where the tabulated stiffness jumps [-]",
)
.used(Use::Models(&["table"]));

// Bearings.
const BEARING_STIFFNESS: KeyDef = real(
    "stiffness",
    "N/m",
    R::POSITIVE,
    "the bearing stiffness [N/m]",
)
.def(Default::Real(6.56e7))
.usual(1e6, 1e11, "for rolling and journal bearings");
const BEARING_DAMPING: KeyDef = real(
    "damping",
    "N·s/m",
    R::NON_NEGATIVE,
    "the bearing damping [N·s/m]",
)
.def(Default::Real(1e3))
.usual(0.0, 1e6, "for bearings");

const fn axis_stiffness(name: &'static str, what: &'static str, from: &'static str) -> KeyDef {
    BEARING_STIFFNESS
        .def(Default::Derived(from))
        .what(what)
        .named(name)
}

const fn axis_damping(name: &'static str, what: &'static str, from: &'static str) -> KeyDef {
    BEARING_DAMPING
        .def(Default::Derived(from))
        .what(what)
        .named(name)
}

impl KeyDef {
    const fn named(mut self, name: &'static str) -> Self {
        self.name = name;
        self
    }
}

// Drives.
const GRAVITY: KeyDef = real(
    "gravity",
    "m/s²",
    R::NON_NEGATIVE,
    "the gravitational acceleration g [m/s²]",
)
.def(Default::Real(9.81))
.usual(0.0, 30.0, "");
const RPM: Usual = Usual {
    lo: 0.0,
    hi: 1e5,
    context: "for gear drives",
    above: "",
    below: "",
};

const fn rpm(name: &'static str, range: Range, what: &'static str) -> KeyDef {
    let mut k = real(name, "rpm", range, what);
    k.usual = Some(RPM);
    k
}

const fn model_of(models: &'static [&'static str], what: &'static str) -> KeyDef {
    key("model", "-", Kind::Choice(models), Default::Required, what)
}

const fn reference(name: &'static str, kind: &'static str, what: &'static str) -> KeyDef {
    key(name, "-", Kind::Reference(kind), Default::Required, what)
}

const CONSTANT_TORQUE: Use = Use::Models(&["constant_torque"]);
const SET_SPEED: Use = Use::Models(&["constant_speed", "pi"]);
const INDUCTION: Use = Use::Models(&["induction"]);
const DC: Use = Use::Models(&["dc"]);
const PI: Use = Use::Models(&["pi"]);

/// Every key, section by section.
pub const KEYS: &[KeyDef] = &[
    // [case]
    key(
        "name",
        "-",
        Kind::Text,
        Default::Derived("the file stem"),
        "the name of the case",
    )
    .at("case"),
    // [simulation]
    real(
        "transient",
        "s",
        R::NON_NEGATIVE,
        "the discarded start-up time [s]",
    )
    .def(Default::Real(0.02))
    .at("simulation"),
    real("duration", "s", R::POSITIVE, "the length of the kept window [s]")
        .def(Default::Real(0.08))
        .also("at most 5e7 output samples")
        .at("simulation"),
    key(
        "samples_per_mesh_period",
        "-",
        Kind::Integer(1, 100_000),
        Default::Integer(100),
        "the number of output samples per mesh period N [-]",
    )
    .at("simulation"),
    key(
        "initial_state",
        "-",
        Kind::Choice(&["static", "rest"]),
        Default::Text("static"),
        "the initial state (\"rest\": pair format undeflected at the nominal speed, drivetrain format standstill)",
    )
    .at("simulation"),
    real(
        "rtol",
        "-",
        between(Closed(1e-14), Closed(1e-2)),
        "the relative tolerance [-]",
    )
    .def(Default::Real(1e-8))
    .at("simulation"),
    real("atol", "m", R::POSITIVE, "the absolute tolerance [m]")
        .def(Default::Real(1e-12))
        .at("simulation"),
    key(
        "method",
        "-",
        Kind::Choice(&["dopri5", "rk4", "exact", "auto"]),
        Default::Text("auto"),
        "the integration method (\"exact\": each mode's matrix exponential, for a case linear between switches; \"auto\": exact where it applies, else dopri5)",
    )
    .at("simulation"),
    key(
        "rk4_steps_per_mesh_period",
        "-",
        Kind::Integer(1, u32::MAX as i64),
        Default::Integer(200),
        "the number of RK4 steps per mesh period [-]",
    )
    .at("simulation"),
    key(
        "max_steps",
        "-",
        Kind::Integer(1, i64::MAX),
        Default::Integer(50_000_000),
        "the maximum number of integrator steps [-]",
    )
    .at("simulation"),
    key(
        "accelerations",
        "-",
        Kind::Bool,
        Default::Bool(false),
        "whether the time series also holds every gear centre's acceleration ax, ay [m/s²] [-]",
    )
    .at("simulation"),
    real(
        "signal_sample_rate",
        "Hz",
        R::POSITIVE,
        "the data-acquisition sample rate f_s of the output [Hz]",
    )
    .def(Default::Absent(
        "the mesh grid, samples_per_mesh_period samples per mesh period",
    ))
    .also("> 2·f_m")
    .usual(1e3, 1e6, "for vibration acquisition")
    .at("simulation"),
    key(
        "housing_frequencies",
        "Hz",
        Kind::Reals,
        Default::Empty,
        "the natural frequencies f_i of the housing transfer path's modes (accel.housing) [Hz]",
    )
    .at("simulation"),
    key(
        "housing_damping_ratios",
        "-",
        Kind::Reals,
        Default::Derived("required with housing_frequencies, one per mode"),
        "the damping ratios ζ_i of the housing modes, 0 < ζ < 1 [-]",
    )
    .at("simulation"),
    key(
        "housing_gains",
        "1/kg",
        Kind::Reals,
        Default::Derived("required with housing_frequencies, one per mode"),
        "the gains g_i of the housing modes: acceleration per newton far above f_i [(m/s²)/N]",
    )
    .at("simulation"),
    key(
        "housing_input",
        "-",
        Kind::Text,
        Default::Derived("the first gear on bearings"),
        "the gear whose bearing force drives the housing path",
    )
    .at("simulation"),
    real(
        "housing_direction_deg",
        "deg",
        R::ANY,
        "the direction α of the driving bearing-force component F_x·cos α + F_y·sin α [deg]",
    )
    .def(Default::Real(90.0))
    .at("simulation"),
    real(
        "noise_rms",
        "m/s²",
        R::NON_NEGATIVE,
        "the RMS σ of the white Gaussian measurement noise on the acceleration channels [m/s²]",
    )
    .def(Default::Real(0.0))
    .at("simulation"),
    key(
        "noise_seed",
        "-",
        Kind::Integer(0, i64::MAX),
        Default::Integer(0),
        "the seed of the measurement noise [-]",
    )
    .at("simulation"),
    real(
        "speed_fluctuation",
        "-",
        between(End::Closed(0.0), End::Open(1.0)),
        "the amplitude a of the driving body's sinusoidal speed fluctuation a·Ω₀·sin(2πf·t), as a fraction of its speed Ω₀ [-]",
    )
    .def(Default::Real(0.0))
    .usual(0.0, 0.2, "for drive speed ripple")
    .at("simulation"),
    real(
        "speed_fluctuation_hz",
        "Hz",
        R::POSITIVE,
        "the frequency f of the speed fluctuation [Hz]",
    )
    .def(Default::Derived("required with speed_fluctuation > 0"))
    .at("simulation"),
    key(
        "indicators",
        "-",
        Kind::Bool,
        Default::Bool(false),
        "whether the run writes indicators.json (condition indicators of one channel) [-]",
    )
    .at("simulation"),
    key(
        "grid_mesh",
        "-",
        Kind::Reference("mesh"),
        Default::Derived("the first mesh in the file"),
        "the mesh whose period sets the output grid",
    )
    .only(Format::Drivetrain)
    .at("simulation"),
    // [pinion], [gear]
    TEETH.at("pinion"),
    MASS.at("pinion"),
    INERTIA.at("pinion"),
    ECCENTRICITY.at("pinion"),
    ECCENTRICITY_PHASE.at("pinion"),
    RUNOUT.at("pinion"),
    RUNOUT_PHASE.at("pinion"),
    FACE_WIDTH.at("pinion"),
    YOUNGS.at("pinion"),
    POISSON.at("pinion"),
    BORE.at("pinion"),
    PROFILE_SHIFT.at("pinion"),
    CUTTER_TIP.at("pinion"),
    FAULT.at("pinion"),
    FAULT_TOOTH.at("pinion"),
    CRACK_DEPTH.at("pinion"),
    CRACK_ANGLE.at("pinion"),
    SPALL_START.at("pinion"),
    SPALL_END.at("pinion"),
    SPALL_WIDTH.at("pinion"),
    SPALL_DEPTH.at("pinion"),
    TIP_LOSS.at("pinion"),
    TIP_RELIEF.at("pinion"),
    TIP_RELIEF_LENGTH.at("pinion"),
    TIP_RELIEF_SHAPE.at("pinion"),
    PITCH_DEVIATIONS.at("pinion"),
    ACCURACY_GRADE.at("pinion"),
    ERROR_SEED.at("pinion"),
    FAULT_LIST.at("pinion"),
    TEETH.at("gear"),
    MASS.at("gear"),
    INERTIA.at("gear"),
    ECCENTRICITY.at("gear"),
    ECCENTRICITY_PHASE.at("gear"),
    RUNOUT.at("gear"),
    RUNOUT_PHASE.at("gear"),
    FACE_WIDTH.at("gear"),
    YOUNGS.at("gear"),
    POISSON.at("gear"),
    BORE.at("gear"),
    PROFILE_SHIFT.at("gear"),
    CUTTER_TIP.at("gear"),
    FAULT.at("gear"),
    FAULT_TOOTH.at("gear"),
    CRACK_DEPTH.at("gear"),
    CRACK_ANGLE.at("gear"),
    SPALL_START.at("gear"),
    SPALL_END.at("gear"),
    SPALL_WIDTH.at("gear"),
    SPALL_DEPTH.at("gear"),
    TIP_LOSS.at("gear"),
    TIP_RELIEF.at("gear"),
    TIP_RELIEF_LENGTH.at("gear"),
    TIP_RELIEF_SHAPE.at("gear"),
    PITCH_DEVIATIONS.at("gear"),
    ACCURACY_GRADE.at("gear"),
    ERROR_SEED.at("gear"),
    FAULT_LIST.at("gear"),
    // [geometry]
    MODULE.at("geometry"),
    PRESSURE_ANGLE.at("geometry"),
    ADDENDUM.at("geometry"),
    CONTACT_RATIO.at("geometry"),
    DEDENDUM.at("geometry"),
    // [mesh]
    MODEL.at("mesh"),
    SINGLE.at("mesh"),
    DOUBLE.at("mesh"),
    STIFFNESS.at("mesh"),
    DAMPING_RATIO.at("mesh"),
    BACKLASH.at("mesh"),
    PHASE.at("mesh"),
    FOURIER_MEAN.at("mesh"),
    FOURIER_AMPLITUDES.at("mesh"),
    FOURIER_PHASES.at("mesh"),
    FIT_HARMONICS.at("mesh"),
    FIT_MODEL.at("mesh"),
    TOOTH_PAIRS.at("mesh"),
    CENTRE_DISTANCE_VARIATION.at("mesh"),
    TABLE_FILE.at("mesh"),
    TABLE_SWITCHES.at("mesh"),
    // [bearings]
    BEARING_STIFFNESS.at("bearings"),
    BEARING_DAMPING.at("bearings"),
    axis_stiffness(
        "pinion_stiffness_x",
        "the pinion bearing stiffness along x [N/m]",
        "bearings.stiffness",
    )
    .at("bearings"),
    axis_stiffness(
        "pinion_stiffness_y",
        "the pinion bearing stiffness along y [N/m]",
        "bearings.stiffness",
    )
    .at("bearings"),
    axis_stiffness(
        "gear_stiffness_x",
        "the gear bearing stiffness along x [N/m]",
        "bearings.stiffness",
    )
    .at("bearings"),
    axis_stiffness(
        "gear_stiffness_y",
        "the gear bearing stiffness along y [N/m]",
        "bearings.stiffness",
    )
    .at("bearings"),
    axis_damping(
        "pinion_damping_x",
        "the pinion bearing damping along x [N·s/m]",
        "bearings.damping",
    )
    .at("bearings"),
    axis_damping(
        "pinion_damping_y",
        "the pinion bearing damping along y [N·s/m]",
        "bearings.damping",
    )
    .at("bearings"),
    axis_damping(
        "gear_damping_x",
        "the gear bearing damping along x [N·s/m]",
        "bearings.damping",
    )
    .at("bearings"),
    axis_damping(
        "gear_damping_y",
        "the gear bearing damping along y [N·s/m]",
        "bearings.damping",
    )
    .at("bearings"),
    // [load]
    real(
        "input_torque",
        "N·m",
        R::NON_NEGATIVE,
        "the input torque on the pinion T1 [N·m]",
    )
    .def(Default::Real(50.0))
    .at("load"),
    rpm("input_speed_rpm", R::POSITIVE, "the input speed ω1 [rpm]")
        .def(Default::Real(3000.0))
        .at("load"),
    real(
        "output_torque",
        "N·m",
        R::ANY,
        "the braking torque on the gear T2 [N·m]",
    )
    .def(Default::Derived("T1·R2/R1 (base radii)"))
    .at("load"),
    GRAVITY.at("load"),
    // [system]
    GRAVITY.at("system"),
    // [gears.NAME]
    TEETH.at("gears"),
    MASS.at("gears"),
    INERTIA.at("gears"),
    ECCENTRICITY.at("gears"),
    ECCENTRICITY_PHASE.at("gears"),
    RUNOUT.at("gears"),
    RUNOUT_PHASE.at("gears"),
    MODULE.at("gears"),
    PRESSURE_ANGLE.at("gears"),
    ADDENDUM.at("gears").also("equal on both gears of a mesh"),
    DEDENDUM
        .at("gears")
        .also("≥ the addendum coefficient; equal on both gears of a mesh"),
    PROFILE_SHIFT.at("gears"),
    CUTTER_TIP.at("gears"),
    FAULT.at("gears"),
    FAULT_TOOTH.at("gears"),
    CRACK_DEPTH.at("gears"),
    CRACK_ANGLE.at("gears"),
    SPALL_START.at("gears"),
    SPALL_END.at("gears"),
    SPALL_WIDTH.at("gears"),
    SPALL_DEPTH.at("gears"),
    TIP_LOSS.at("gears"),
    TIP_RELIEF.at("gears"),
    TIP_RELIEF_LENGTH.at("gears"),
    TIP_RELIEF_SHAPE.at("gears"),
    PITCH_DEVIATIONS.at("gears"),
    ACCURACY_GRADE.at("gears"),
    ERROR_SEED.at("gears"),
    FAULT_LIST.at("gears"),
    FACE_WIDTH.at("gears"),
    YOUNGS.at("gears"),
    POISSON.at("gears"),
    BORE.at("gears"),
    key(
        "lateral",
        "-",
        Kind::Bool,
        Default::Bool(true),
        "whether the gear centre moves on bearings (x, y) [-]",
    )
    .at("gears"),
    BEARING_STIFFNESS
        .named("bearing_stiffness")
        .def(Default::Required)
        .used(Use::Lateral)
        .at("gears"),
    BEARING_DAMPING
        .named("bearing_damping")
        .def(Default::Required)
        .used(Use::Lateral)
        .at("gears"),
    axis_stiffness(
        "bearing_stiffness_x",
        "the bearing stiffness along x [N/m]",
        "bearing_stiffness",
    )
    .used(Use::Lateral)
    .at("gears"),
    axis_stiffness(
        "bearing_stiffness_y",
        "the bearing stiffness along y [N/m]",
        "bearing_stiffness",
    )
    .used(Use::Lateral)
    .at("gears"),
    axis_damping(
        "bearing_damping_x",
        "the bearing damping along x [N·s/m]",
        "bearing_damping",
    )
    .used(Use::Lateral)
    .at("gears"),
    axis_damping(
        "bearing_damping_y",
        "the bearing damping along y [N·s/m]",
        "bearing_damping",
    )
    .used(Use::Lateral)
    .at("gears"),
    // [rotors.NAME]
    real(
        "inertia",
        "kg·m²",
        R::POSITIVE,
        "the moment of inertia of the rotor I [kg·m²]",
    )
    .usual(1e-9, 1e5, "for rotors")
    .at("rotors"),
    // [shafts.NAME]
    key(
        "between",
        "-",
        Kind::References(2, "body"),
        Default::Required,
        "the two bodies the shaft joins",
    )
    .at("shafts"),
    real(
        "stiffness",
        "N·m/rad",
        R::POSITIVE,
        "the torsional stiffness k_t [N·m/rad]",
    )
    .def(Default::Derived(
        "G·π·d⁴/(32·L) from diameter, length, shear_modulus (give one or the other)",
    ))
    .usual(1e1, 1e9, "for shafts and couplings")
    .at("shafts"),
    real("diameter", "m", R::POSITIVE, "the shaft diameter d [m]")
        .def(Default::Absent("give stiffness instead"))
        .usual(1e-3, 1.0, "for shafts")
        .above(MM)
        .at("shafts"),
    real("length", "m", R::POSITIVE, "the shaft length L [m]")
        .def(Default::Absent("give stiffness instead"))
        .usual(1e-3, 10.0, "for shafts")
        .at("shafts"),
    real("shear_modulus", "Pa", R::POSITIVE, "the shear modulus G [Pa]")
        .def(Default::Absent("give stiffness instead"))
        .usual(1e9, 2e11, "for shaft materials")
        .at("shafts"),
    real(
        "damping",
        "N·m·s/rad",
        R::NON_NEGATIVE,
        "the torsional damping c_t [N·m·s/rad]",
    )
    .def(Default::Real(0.0))
    .at("shafts"),
    // [meshes.NAME]
    reference("driver", "gear", "the driving gear of the mesh").at("meshes"),
    reference("driven", "gear", "the driven gear of the mesh").at("meshes"),
    real(
        "centre_line_deg",
        "deg",
        R::ANY,
        "the angle γ of the centre line from the driver to the driven gear, from +X counter-clockwise [deg]",
    )
    .def(Default::Real(0.0))
    .at("meshes"),
    MODEL.at("meshes"),
    SINGLE.at("meshes"),
    DOUBLE.at("meshes"),
    STIFFNESS.at("meshes"),
    DAMPING_RATIO.at("meshes"),
    BACKLASH.def(Default::Real(0.0)).at("meshes"),
    PHASE
        .also("\"time\" needs a known constant speed")
        .at("meshes"),
    real(
        "phase_offset",
        "-",
        R::ANY,
        "the mesh position at zero driver angle [mesh cycles]",
    )
    .def(Default::Real(0.0))
    .at("meshes"),
    CONTACT_RATIO.at("meshes"),
    FOURIER_MEAN.at("meshes"),
    FOURIER_AMPLITUDES.at("meshes"),
    FOURIER_PHASES.at("meshes"),
    FIT_HARMONICS.at("meshes"),
    FIT_MODEL.at("meshes"),
    TOOTH_PAIRS.at("meshes"),
    CENTRE_DISTANCE_VARIATION.at("meshes"),
    TABLE_FILE.at("meshes"),
    TABLE_SWITCHES.at("meshes"),
    // [motors.NAME]
    reference("on", "body", "the body the motor drives").at("motors"),
    model_of(MOTOR_MODELS, "the motor model").at("motors"),
    real("torque", "N·m", R::ANY, "the motor torque T_M [N·m]")
        .used(CONSTANT_TORQUE)
        .at("motors"),
    rpm("speed_rpm", R::NON_NEGATIVE, "the set speed Ω [rpm]")
        .used(SET_SPEED)
        .at("motors"),
    rpm(
        "synchronous_speed_rpm",
        R::POSITIVE,
        "the synchronous speed Ω_s [rpm]",
    )
    .used(INDUCTION)
    .at("motors"),
    real(
        "breakdown_torque",
        "N·m",
        R::POSITIVE,
        "the breakdown (pull-out) torque T_b [N·m]",
    )
    .used(INDUCTION)
    .at("motors"),
    real(
        "breakdown_slip",
        "-",
        between(Open(0.0), Closed(1.0)),
        "the breakdown slip s_b [-]",
    )
    .used(INDUCTION)
    .usual(0.02, 0.5, "for induction motors")
    .at("motors"),
    real("stall_torque", "N·m", R::POSITIVE, "the stall torque [N·m]")
        .used(DC)
        .at("motors"),
    rpm("no_load_speed_rpm", R::POSITIVE, "the no-load speed Ω_0 [rpm]")
        .used(DC)
        .at("motors"),
    real(
        "kp",
        "N·m·s/rad",
        R::NON_NEGATIVE,
        "the proportional gain k_p [N·m·s/rad]",
    )
    .used(PI)
    .at("motors"),
    real("ki", "N·m/rad", R::NON_NEGATIVE, "the integral gain k_i [N·m/rad]")
        .used(PI)
        .at("motors"),
    real("torque_limit", "N·m", R::POSITIVE, "the torque limit T_max [N·m]")
        .used(PI)
        .at("motors"),
    rpm(
        "ramp_to_rpm",
        R::NON_NEGATIVE,
        "the set speed at the end of the ramp [rpm]",
    )
    .def(Default::Absent("no ramp; with ramp_time"))
    .used(SET_SPEED)
    .at("motors"),
    real("ramp_time", "s", R::POSITIVE, "the duration of the ramp [s]")
        .def(Default::Absent("no ramp; with ramp_to_rpm"))
        .used(SET_SPEED)
        .at("motors"),
    rpm(
        "initial_speed_rpm",
        R::NON_NEGATIVE,
        "the initial (nominal) speed [rpm]",
    )
    .def(Default::Derived(
        "required for constant_torque; induction, dc: the operating point (static) or 0 (rest)",
    ))
    .used(Use::Models(&["constant_torque", "induction", "dc"]))
    .at("motors"),
    // [loads.NAME]
    reference("on", "body", "the body the load brakes").at("loads"),
    model_of(LOAD_MODELS, "the load model").at("loads"),
    real("torque", "N·m", R::ANY, "the load torque T_L [N·m]")
        .used(Use::Models(&["constant"]))
        .at("loads"),
    real(
        "rated_torque",
        "N·m",
        R::ANY,
        "the torque at the rated speed T_rated [N·m]",
    )
    .used(Use::Models(&["quadratic"]))
    .at("loads"),
    rpm("rated_speed_rpm", R::POSITIVE, "the rated speed Ω_rated [rpm]")
        .used(Use::Models(&["quadratic"]))
        .at("loads"),
    key(
        "table_file",
        "-",
        Kind::Text,
        Default::Required,
        "the torque table file (CSV speed_rpm,torque; path relative to the case file)",
    )
    .used(Use::Models(&["table"]))
    .at("loads"),
    // [planetary.NAME]
    key(
        "planets",
        "-",
        Kind::Integer(2, 8),
        Default::Required,
        "the number of planets N [-]",
    )
    .at("planetary"),
    PRESSURE_ANGLE
        .what("the operating pressure angle α of the sun–planet and ring–planet meshes [deg]")
        .def(Default::Required)
        .at("planetary"),
    key(
        "planet_angles_deg",
        "deg",
        Kind::Reals,
        Default::Derived("equally spaced, ψ_n = 360°·(n − 1)/N"),
        "the planet position angles ψ_n from +X counter-clockwise [deg]",
    )
    .also("N increasing angles in [0, 360)")
    .at("planetary"),
    key(
        "planet_position_errors",
        "m",
        Kind::Reals,
        Default::Derived("all 0"),
        "the tangential position errors of the planet pins e_n, positive in the sun's sense [m]",
    )
    .also("N values")
    .at("planetary"),
    rpm(
        "carrier_speed_rpm",
        R::ANY,
        "the carrier speed for the gyroscopic and centripetal terms of a set without a motor [rpm]",
    )
    .def(Default::Real(0.0))
    .at("planetary"),
    // [planetary.NAME] sun_mesh_KEY and ring_mesh_KEY: the keys of a planet mesh.
    key(
        "model",
        "-",
        Kind::Choice(&["rectangular", "constant", "energy", "fourier", "table"]),
        Default::Derived("\"constant\" when its stiffness is given, else \"rectangular\""),
        "the mesh stiffness model (\"energy\": the potential-energy model of the external sun–planet or the internal ring–planet mesh)",
    )
    .at(PLANET_MESH),
    SINGLE.at(PLANET_MESH),
    DOUBLE.at(PLANET_MESH),
    STIFFNESS.at(PLANET_MESH),
    DAMPING_RATIO.at(PLANET_MESH),
    BACKLASH.def(Default::Real(0.0)).at(PLANET_MESH),
    real(
        "phase_offset",
        "-",
        R::ANY,
        "the mesh position of planet 1's mesh at t = 0 [mesh cycles]",
    )
    .def(Default::Real(0.0))
    .at(PLANET_MESH),
    CONTACT_RATIO
        .def(Default::Derived(
            "the involute ε of the pair (teeth and module given)",
        ))
        .at(PLANET_MESH),
    FOURIER_MEAN.at(PLANET_MESH),
    FOURIER_AMPLITUDES.at(PLANET_MESH),
    FOURIER_PHASES.at(PLANET_MESH),
    FIT_HARMONICS.at(PLANET_MESH),
    FIT_MODEL.at(PLANET_MESH),
    TABLE_FILE.at(PLANET_MESH),
    TABLE_SWITCHES.at(PLANET_MESH),
    // [planetary.NAME.sun], [planetary.NAME.ring]
    MASS.at(PLANET_CENTRAL),
    real(
        "inertia",
        "kg·m²",
        R::POSITIVE,
        "the moment of inertia about the centre I [kg·m²]",
    )
    .usual(1e-9, 1e4, "for gears")
    .at(PLANET_CENTRAL),
    BASE_RADIUS.at(PLANET_CENTRAL),
    TEETH
        .def(Default::Absent("give base_radius instead"))
        .at(PLANET_CENTRAL),
    MODULE
        .def(Default::Absent("give base_radius instead"))
        .at(PLANET_CENTRAL),
    MEMBER_BEARING.at(PLANET_CENTRAL),
    MEMBER_BEARING_DAMPING.at(PLANET_CENTRAL),
    TORSIONAL_STIFFNESS.at(PLANET_CENTRAL),
    TORSIONAL_DAMPING.at(PLANET_CENTRAL),
    ADDENDUM
        .what("the ring's addendum coefficient h_a: its tip circle is r − h_a·m [-]")
        .also("the ring only (the sun's and planets' addenda are 1·m); shortened ring teeth keep the ring's tip off the planets' fillets")
        .at(PLANET_CENTRAL),
    FACE_WIDTH.at(PLANET_CENTRAL),
    YOUNGS.at(PLANET_CENTRAL),
    POISSON.at(PLANET_CENTRAL),
    BORE.also("the sun only (the ring's foundation is rigid); < the root diameter")
        .at(PLANET_CENTRAL),
    CUTTER_TIP
        .also("the sun only (the ring's involute runs to its root circle); ≤ (π/4 − h_f·tan α)·cos α/(1 − sin α): the cutter's two tip fillets must not overlap")
        .at(PLANET_CENTRAL),
    // [planetary.NAME.carrier]
    MASS.at("planetary.carrier"),
    real(
        "inertia",
        "kg·m²",
        R::POSITIVE,
        "the moment of inertia of the carrier with its pins I_c [kg·m²]",
    )
    .at("planetary.carrier"),
    real(
        "radius",
        "m",
        R::POSITIVE,
        "the carrier radius r_c (its centre to the planet centres) [m]",
    )
    .def(Default::Derived("(z_s + z_p)·m/2 when teeth and module are given"))
    .above(MM)
    .usual(1e-3, 5.0, "for planetary sets")
    .at("planetary.carrier"),
    MEMBER_BEARING.at("planetary.carrier"),
    MEMBER_BEARING_DAMPING.at("planetary.carrier"),
    TORSIONAL_STIFFNESS.at("planetary.carrier"),
    TORSIONAL_DAMPING.at("planetary.carrier"),
    // [planetary.NAME.planet]
    MASS.at("planetary.planet"),
    real(
        "inertia",
        "kg·m²",
        R::POSITIVE,
        "the moment of inertia of one planet I_p [kg·m²]",
    )
    .usual(1e-9, 1e4, "for gears")
    .at("planetary.planet"),
    BASE_RADIUS.at("planetary.planet"),
    TEETH
        .def(Default::Absent("give base_radius instead"))
        .at("planetary.planet"),
    real(
        "bearing_stiffness",
        "N/m",
        R::POSITIVE,
        "the planet bearing stiffness k_p (planet to carrier pin, radial and tangential) [N/m]",
    )
    .usual(1e6, 1e11, "for rolling and journal bearings")
    .at("planetary.planet"),
    MEMBER_BEARING_DAMPING.at("planetary.planet"),
    FACE_WIDTH.at("planetary.planet"),
    YOUNGS.at("planetary.planet"),
    POISSON.at("planetary.planet"),
    BORE.at("planetary.planet"),
    CUTTER_TIP.at("planetary.planet"),
];

/// Registry name of the keys of the two planet meshes of a set (`[planetary.NAME]
/// sun_mesh_KEY`, `ring_mesh_KEY`).
pub const PLANET_MESH: &str = "planetary.mesh";
/// Registry name of the keys of `[planetary.NAME.sun]` and `[planetary.NAME.ring]`.
pub const PLANET_CENTRAL: &str = "planetary.central";
/// The members of a planetary set, the sub-tables of `[planetary.NAME]`.
pub const PLANETARY_MEMBERS: &[&str] = &["sun", "ring", "carrier", "planet"];
/// The prefixes of the two planet meshes' keys in `[planetary.NAME]`.
pub const PLANET_MESH_PREFIXES: &[&str] = &["sun_mesh_", "ring_mesh_"];

const BASE_RADIUS: KeyDef = real("base_radius", "m", R::POSITIVE, "the base radius r_b [m]")
    .def(Default::Derived("m·z·cos α/2 from teeth and module"))
    .above(MM)
    .usual(1e-3, 5.0, "for gears");
const MEMBER_BEARING: KeyDef = real(
    "bearing_stiffness",
    "N/m",
    R::NON_NEGATIVE,
    "the bearing stiffness of the member's centre along x and y [N/m]",
)
.usual(0.0, 1e11, "for rolling and journal bearings");
const MEMBER_BEARING_DAMPING: KeyDef = real(
    "bearing_damping",
    "N·s/m",
    R::NON_NEGATIVE,
    "the bearing damping [N·s/m]",
)
.def(Default::Real(0.0))
.usual(0.0, 1e6, "for bearings");
const TORSIONAL_STIFFNESS: KeyDef = real(
    "torsional_stiffness",
    "N·m/rad",
    R::NON_NEGATIVE,
    "the torsional support stiffness to the frame k_t [N·m/rad]",
)
.def(Default::Real(0.0))
.usual(0.0, 1e10, "for supports");
const TORSIONAL_DAMPING: KeyDef = real(
    "torsional_damping",
    "N·m·s/rad",
    R::NON_NEGATIVE,
    "the torsional support damping to the frame c_t [N·m·s/rad]",
)
.def(Default::Real(0.0));

/// The section named `name`, if it exists.
pub fn section(name: &str) -> Option<&'static Section> {
    SECTIONS.iter().find(|s| s.name == name)
}

/// The registry name of a section path: `gears` for `gears.pinion`, `mesh` for `mesh`.
///
/// A planetary set's member tables have their own registries (`planetary.central` for
/// `planetary.NAME.sun` and `planetary.NAME.ring`, `planetary.carrier`, `planetary.planet`), and
/// the path `planetary.NAME#sun_mesh_` (the keys of one planet mesh, read with their prefix)
/// names [`PLANET_MESH`].
pub fn section_name(path: &str) -> &str {
    if path.contains('#') {
        return PLANET_MESH;
    }
    if let Some(s) = SECTIONS.iter().find(|s| s.name == path) {
        return s.name;
    }
    let mut parts = path.split('.');
    let first = parts.next().unwrap_or(path);
    if first == "planetary" {
        if let (Some(_), Some(member), None) = (parts.next(), parts.next(), parts.next()) {
            return match member {
                "sun" | "ring" => PLANET_CENTRAL,
                "carrier" => "planetary.carrier",
                "planet" => "planetary.planet",
                _ => path,
            };
        }
    }
    first
}

/// The registry of member table `member` of a planetary set (`sun` → `planetary.central`).
pub fn member_registry(member: &str) -> Option<&'static str> {
    match member {
        "sun" | "ring" => Some(PLANET_CENTRAL),
        "carrier" => Some("planetary.carrier"),
        "planet" => Some("planetary.planet"),
        _ => None,
    }
}

/// The key `key` of section path `path` (`mesh`, `gears.pinion`), if it exists. In
/// `[planetary.NAME]`, `sun_mesh_KEY` and `ring_mesh_KEY` are the planet-mesh key `KEY`.
pub fn key_def(path: &str, key: &str) -> Option<&'static KeyDef> {
    let name = section_name(path);
    if name == "planetary" {
        if let Some(rest) = PLANET_MESH_PREFIXES
            .iter()
            .find_map(|p| key.strip_prefix(p))
        {
            return keys_of(PLANET_MESH).find(|k| k.name == rest);
        }
    }
    KEYS.iter().find(|k| k.section == name && k.name == key)
}

/// The keys of section `name`, in table order.
pub fn keys_of(name: &str) -> impl Iterator<Item = &'static KeyDef> + '_ {
    KEYS.iter().filter(move |k| k.section == name)
}

/// Comma-separated list of the section headers of `format` (and the shared ones).
pub fn section_list(format: Option<Format>) -> String {
    SECTIONS
        .iter()
        .filter(|s| format.is_none_or(|f| s.format == f || s.format == Format::Both))
        .map(Section::header)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Comma-separated list of the keys of section `name`, for error messages.
pub fn key_list(name: &str) -> String {
    let mut list: Vec<String> = keys_of(name).map(|k| k.name.to_string()).collect();
    if name == "planetary" {
        list.extend(PLANETARY_MEMBERS.iter().map(|m| format!("[…{m}]")));
        for p in PLANET_MESH_PREFIXES {
            list.extend(keys_of(PLANET_MESH).map(|k| format!("{p}{}", k.name)));
        }
    }
    list.join(", ")
}

/// A number for the README and warnings: plain for 1e-4 ≤ |v| < 1e6, scientific otherwise.
pub fn plain(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-4..1e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn type_cell(k: &KeyDef) -> String {
    match k.kind {
        Kind::Real(_) => "real".into(),
        Kind::Integer(..) => "integer".into(),
        Kind::Text => "string".into(),
        Kind::Choice(c) => c
            .iter()
            .map(|s| format!("`\"{s}\"`"))
            .collect::<Vec<_>>()
            .join(" \\| "),
        Kind::Bool => "bool".into(),
        Kind::Reals => "array of reals".into(),
        Kind::Reference(what) => format!("name of a {what}"),
        Kind::References(n, what) => format!("array of {n} {what} names"),
        Kind::Tables(keys) => format!("array of tables of {}", keys.join(", ")),
    }
}

fn default_cell(k: &KeyDef) -> String {
    match k.default {
        Default::Required => "**required**".into(),
        Default::Real(v) => plain(v),
        Default::Integer(v) => v.to_string(),
        Default::Bool(v) => v.to_string(),
        Default::Text(s) => format!("`\"{s}\"`"),
        Default::Empty => "`[]`".into(),
        Default::Derived(how) => format!("derived: {how}"),
        Default::Absent(what) => format!("none ({what})"),
    }
}

fn allowed_cell(k: &KeyDef) -> String {
    let base = match k.kind {
        Kind::Real(r) => r.condition(),
        Kind::Integer(lo, hi) => format!("{lo} ≤ value ≤ {hi}"),
        Kind::Choice(_) | Kind::Bool | Kind::Text | Kind::Reals | Kind::Tables(_) => "–".into(),
        Kind::Reference(_) | Kind::References(..) => "an existing element".into(),
    };
    if k.also.is_empty() {
        base
    } else if base == "–" {
        k.also.to_string()
    } else {
        format!("{base}; {}", k.also)
    }
}

fn usual_cell(k: &KeyDef) -> String {
    match k.usual {
        None => "–".into(),
        Some(u) => format!("{} … {}", plain(u.lo), plain(u.hi)),
    }
}

/// The meaning column: the `what` text without its leading article and trailing unit.
fn meaning(k: &KeyDef) -> String {
    let w = k.what.strip_prefix("the ").unwrap_or(k.what);
    let w = match w.rfind(" [") {
        Some(i) if w.ends_with(']') => &w[..i],
        _ => w,
    };
    w.replace('|', "\\|")
}

/// The README's key table, generated from [`KEYS`]: one table per format, shared sections first.
pub fn key_table_markdown() -> String {
    let mut out = String::new();
    let groups = [
        (Format::Both, "Both formats"),
        (Format::Pair, "pair format (one pair)"),
        (
            Format::Drivetrain,
            "Drivetrain format (the README's case-file table; `NAME` is an element name, `[A-Za-z0-9_-]+`, unique across all elements)",
        ),
    ];
    for (format, title) in groups {
        out.push_str(&format!("\n**{title}**\n\n"));
        out.push_str("| key | unit | type | default | allowed | read with | meaning | usual |\n");
        out.push_str("|---|---|---|---|---|---|---|---|\n");
        for s in SECTIONS.iter().filter(|s| s.format == format) {
            for k in keys_of(s.name) {
                let model_key = match s.name {
                    "gears" => "a mesh's model",
                    PLANET_MESH => "{sun,ring}_mesh_model",
                    "planetary.central" | "planetary.planet" => "a mesh's {sun,ring}_mesh_model",
                    _ if s.elements => "model",
                    _ => "mesh.model",
                };
                let mut read = k.used.describe(model_key);
                if k.format == Format::Drivetrain {
                    read = "drivetrain format only".into();
                }
                let name = if s.name == PLANET_MESH {
                    format!("{{sun,ring}}_mesh_{}", k.name)
                } else {
                    k.name.to_string()
                };
                out.push_str(&format!(
                    "| `{} {}` | {} | {} | {} | {} | {} | {} | {} |\n",
                    s.header(),
                    name,
                    k.unit,
                    type_cell(k),
                    default_cell(k),
                    allowed_cell(k),
                    if read.is_empty() { "–".into() } else { read },
                    meaning(k),
                    usual_cell(k),
                ));
            }
        }
    }
    out
}
