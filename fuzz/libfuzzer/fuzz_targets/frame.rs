#![no_main]
// The body is shared with the stable replay test: fuzz/src/frame.rs.
libfuzzer_sys::fuzz_target!(|data: &[u8]| pacflyer_fuzz::frame::run(data));
