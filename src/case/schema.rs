//! The names a case file may use: every section, every key, and what each key means.
//!
//! This list is the contract of the README's "Case files" table (docs/model.md §6) plus
//! geardyn's extensions (per-axis bearings, `[mesh] phase`, the integrator settings). A key not
//! listed here is an error, so a misspelt key never silently falls back to its default.

/// One key of a section.
#[derive(Debug, Clone, Copy)]
pub struct KeySpec {
    /// Name inside its section, e.g. `damping_ratio`.
    pub name: &'static str,
    /// What the key sets, with its unit, as used in error messages ("the mesh damping ratio ξ_m [-]").
    pub what: &'static str,
}

/// One section (`[mesh]`) and its keys.
#[derive(Debug, Clone, Copy)]
pub struct SectionSpec {
    /// Section name, e.g. `mesh`.
    pub name: &'static str,
    /// Keys allowed in the section.
    pub keys: &'static [KeySpec],
}

const fn k(name: &'static str, what: &'static str) -> KeySpec {
    KeySpec { name, what }
}

const BODY: &[KeySpec] = &[
    k("teeth", "the number of teeth z [-]"),
    k("mass", "the mass m [kg]"),
    k(
        "inertia",
        "the moment of inertia about the mass centre I [kg·m²]",
    ),
    k("eccentricity", "the mass eccentricity ρ [m]"),
    k(
        "eccentricity_phase_deg",
        "the initial angle of the mass eccentricity β [deg]",
    ),
    k("face_width", "the face width L [m] (energy model)"),
    k("youngs_modulus", "Young's modulus E [Pa] (energy model)"),
    k("poissons_ratio", "Poisson's ratio ν [-] (energy model)"),
    k(
        "bore_diameter",
        "the bore (rim inner) diameter [m] (energy model)",
    ),
    k(
        "profile_shift",
        "the profile shift coefficient x [-] (energy model)",
    ),
];

/// Every section a case file may contain, in the order a case file lists them.
pub const SECTIONS: &[SectionSpec] = &[
    SectionSpec {
        name: "case",
        keys: &[k("name", "the name of the case")],
    },
    SectionSpec {
        name: "pinion",
        keys: BODY,
    },
    SectionSpec {
        name: "gear",
        keys: BODY,
    },
    SectionSpec {
        name: "geometry",
        keys: &[
            k("module", "the module m [m]"),
            k("pressure_angle_deg", "the pressure angle α [deg]"),
            k("addendum_coefficient", "the addendum coefficient h_a [-]"),
            k("contact_ratio", "the contact ratio ε [-]"),
            k(
                "dedendum_coefficient",
                "the dedendum coefficient h_f [-] (energy model)",
            ),
        ],
    },
    SectionSpec {
        name: "mesh",
        keys: &[
            k("model", "the mesh stiffness model"),
            k(
                "single_tooth_stiffness",
                "the single-tooth-pair stiffness k_s [N/m]",
            ),
            k(
                "double_tooth_stiffness",
                "the double-tooth-pair stiffness k_d [N/m]",
            ),
            k("stiffness", "the constant mesh stiffness k [N/m]"),
            k("damping_ratio", "the mesh damping ratio ξ_m [-]"),
            k("backlash", "the backlash half-clearance b0 [m]"),
            k("phase", "the mesh phase (what drives the mesh cycle)"),
            k("fourier_mean", "the mean of the Fourier stiffness k̄ [N/m]"),
            k(
                "fourier_amplitudes",
                "the Fourier stiffness amplitudes a_1, a_2, … [N/m]",
            ),
            k(
                "fourier_phases_deg",
                "the Fourier stiffness phases φ_1, φ_2, … [deg]",
            ),
            k(
                "fourier_fit_harmonics",
                "the number of harmonics fitted to mesh.fourier_fit_model [-]",
            ),
            k(
                "fourier_fit_model",
                "the stiffness model the Fourier series is fitted to",
            ),
            k(
                "table_file",
                "the stiffness table file (CSV mesh_fraction,stiffness; path relative to the case file)",
            ),
            k(
                "table_switches",
                "the mesh fractions where the tabulated stiffness jumps [-]",
            ),
        ],
    },
    SectionSpec {
        name: "bearings",
        keys: &[
            k("stiffness", "the bearing stiffness [N/m]"),
            k("damping", "the bearing damping [N·s/m]"),
            k(
                "pinion_stiffness_x",
                "the pinion bearing stiffness along x [N/m]",
            ),
            k(
                "pinion_stiffness_y",
                "the pinion bearing stiffness along y [N/m]",
            ),
            k(
                "gear_stiffness_x",
                "the gear bearing stiffness along x [N/m]",
            ),
            k(
                "gear_stiffness_y",
                "the gear bearing stiffness along y [N/m]",
            ),
            k(
                "pinion_damping_x",
                "the pinion bearing damping along x [N·s/m]",
            ),
            k(
                "pinion_damping_y",
                "the pinion bearing damping along y [N·s/m]",
            ),
            k("gear_damping_x", "the gear bearing damping along x [N·s/m]"),
            k("gear_damping_y", "the gear bearing damping along y [N·s/m]"),
        ],
    },
    SectionSpec {
        name: "load",
        keys: &[
            k("input_torque", "the input torque on the pinion T1 [N·m]"),
            k("input_speed_rpm", "the input speed ω1 [rpm]"),
            k("output_torque", "the braking torque on the gear T2 [N·m]"),
            k("gravity", "the gravitational acceleration g [m/s²]"),
        ],
    },
    SectionSpec {
        name: "simulation",
        keys: &[
            k("transient", "the discarded start-up time [s]"),
            k("duration", "the length of the kept window [s]"),
            k(
                "samples_per_mesh_period",
                "the number of output samples per mesh period N [-]",
            ),
            k("initial_state", "the initial state"),
            k("rtol", "the relative tolerance [-]"),
            k("atol", "the absolute tolerance [m]"),
            k("method", "the integration method"),
            k(
                "rk4_steps_per_mesh_period",
                "the number of RK4 steps per mesh period [-]",
            ),
            k("max_steps", "the maximum number of integrator steps [-]"),
        ],
    },
];

/// The section named `name`, if it exists.
pub fn section(name: &str) -> Option<&'static SectionSpec> {
    SECTIONS.iter().find(|s| s.name == name)
}

/// The key `key` of section `section`, if both exist.
pub fn key(section_name: &str, key: &str) -> Option<&'static KeySpec> {
    section(section_name)?.keys.iter().find(|k| k.name == key)
}

/// Comma-separated list of the section names, for error messages.
pub fn section_list() -> String {
    SECTIONS
        .iter()
        .map(|s| format!("[{}]", s.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Comma-separated list of the keys of `section`, for error messages.
pub fn key_list(section: &SectionSpec) -> String {
    section
        .keys
        .iter()
        .map(|k| k.name)
        .collect::<Vec<_>>()
        .join(", ")
}
