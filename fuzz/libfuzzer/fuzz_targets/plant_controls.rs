#![no_main]
// The body is shared with the stable replay test: fuzz/src/plant_controls.rs.
libfuzzer_sys::fuzz_target!(|data: &[u8]| pacflyer_fuzz::plant_controls::run(data));
