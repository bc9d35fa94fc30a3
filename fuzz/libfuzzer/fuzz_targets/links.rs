#![no_main]
// The body is shared with the stable replay test: fuzz/src/links.rs.
libfuzzer_sys::fuzz_target!(|data: &[u8]| pacflyer_fuzz::links::run(data));
