#![no_main]
// The body is shared with the stable replay test: fuzz/src/mission_upload.rs.
libfuzzer_sys::fuzz_target!(|data: &[u8]| pacflyer_fuzz::mission_upload::run(data));
