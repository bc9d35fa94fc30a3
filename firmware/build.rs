//! The main firmware links with `avr6-lowdata.x`: avr-libc's avr6 script with the code moved
//! after `.data`'s load image, so that image stays in the first 64 KB of flash (QEMU's start-up
//! copy of `.data` reads only that bank; the script's header says why the simavr bins do not).
fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    println!("cargo:rustc-link-arg-bin=pacflyer-firmware=-T{dir}/avr6-lowdata.x");
    println!("cargo:rerun-if-changed=avr6-lowdata.x");
}
