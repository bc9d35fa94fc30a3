//! The main firmware links with `avr6-lowdata.x`: avr-libc's avr6 script with the code moved
//! after `.data`'s load image, so that image stays in the first 64 KB of flash (QEMU's start-up
//! copy of `.data` reads only that bank; the script's header says why the simavr bins do not).
//!
//! Every binary also links avr-libc's `memcpy`, `memset`, `memmove` and `memcmp` as objects:
//! compiler_builtins defines these as weak symbols in Rust, whose AVR code saves fourteen
//! registers per call and copies in a loop several times longer than avr-libc's hand-written
//! one (struct copies were 4 % of the armed load: firmware/profile.py). An object given to
//! the linker is always linked, and its strong symbols replace the weak ones.
use std::path::PathBuf;
use std::process::Command;

const MEMBERS: [&str; 4] = ["memcpy.o", "memset.o", "memmove.o", "memcmp.o"];

fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    println!("cargo:rustc-link-arg-bin=pacflyer-firmware=-T{dir}/avr6-lowdata.x");
    println!("cargo:rerun-if-changed=avr6-lowdata.x");
    if std::env::var("CARGO_CFG_TARGET_ARCH").as_deref() != Ok("avr") {
        return;
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let libc = Command::new("avr-gcc")
        .args(["-mmcu=atmega2560", "-print-file-name=libc.a"])
        .output()
        .expect("avr-gcc (the AVR linker) runs");
    let libc = String::from_utf8(libc.stdout).expect("a path").trim().to_owned();
    let status = Command::new("avr-ar")
        .arg("x")
        .arg(&libc)
        .args(MEMBERS)
        .current_dir(&out)
        .status()
        .expect("avr-ar runs");
    assert!(status.success(), "avr-ar x {libc} {MEMBERS:?} failed");
    for m in MEMBERS {
        println!("cargo:rustc-link-arg={}", out.join(m).display());
    }
}
