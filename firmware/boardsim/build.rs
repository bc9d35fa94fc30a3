//! Compiles the C glue around simavr (`csrc/shim.c`: struct fields and macros of simavr's
//! headers that Rust cannot reach) and links the system's `libsimavr` (Debian
//! `libsimavr-dev`).

fn main() {
    println!("cargo:rerun-if-changed=csrc/shim.c");
    let include = std::env::var("SIMAVR_INCLUDE").unwrap_or_else(|_| "/usr/include/simavr".into());
    if !std::path::Path::new(&include).join("sim_avr.h").exists() {
        panic!(
            "simavr headers not found in {include} (install Debian's libsimavr-dev: \
             bash tests/setup.sh, or set SIMAVR_INCLUDE)"
        );
    }
    cc::Build::new().file("csrc/shim.c").include(&include).warnings(true).compile("boardsim_shim");
    println!("cargo:rustc-link-lib=simavr");
}
