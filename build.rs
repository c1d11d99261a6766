//! Links the `geardyn` executable position-dependent (`-no-pie`) on Linux with glibc: the
//! dynamic loader then has ~100 relocations to apply at start-up instead of ~10 000 (the
//! absolute addresses in vtables, string tables and the like are fixed at link time), which
//! shortens every run by a few hundred µs (README, "Performance"). The libraries and tests
//! are built as before; only the executable's final link differs.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    if os == "linux" && env == "gnu" {
        println!("cargo:rustc-link-arg-bins=-no-pie");
    }
}
