#![no_main]
// The body is shared with the stable replay test: fuzz/src/param_set.rs.
libfuzzer_sys::fuzz_target!(|data: &[u8]| pacflyer_fuzz::param_set::run(data));
