//! Generates the MAVLink payload types of the PacFlyer subset dialect (mavlink/pacflyer.xml)
//! with mavlink-bindgen into `$OUT_DIR/pacflyer.rs`.
//!
//! The generated code tests `feature = "serde"` / `"arbitrary"` / `"ts-rs"` of the crate it is
//! included in; this crate has a `serde` feature of its own (the SITL shell), which must not
//! switch on serde derives in the no_std message types. Those cfgs are rewritten to the
//! always-false `any()`. Its leading inner attributes (`#![allow(..)]`) cannot stand in an
//! `include!`d file; they are dropped and `src/mavlink/mod.rs` carries the allows instead.

use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let xml = manifest.join("mavlink/pacflyer.xml");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("mavlink");
    println!("cargo:rerun-if-changed={}", xml.display());
    println!("cargo:rerun-if-changed=build.rs");
    std::fs::create_dir_all(&out).unwrap();
    let result =
        mavlink_bindgen::generate(mavlink_bindgen::XmlDefinitions::Files(vec![&xml]), &out)
            .unwrap_or_else(|e| panic!("mavlink-bindgen on {}: {e}", xml.display()));
    for binding in &result.bindings {
        let code = std::fs::read_to_string(&binding.rust_module).unwrap();
        let mut fixed = code;
        for feature in ["serde", "arbitrary", "ts-rs"] {
            fixed = fixed.replace(&format!("feature = \"{feature}\""), "any()");
        }
        std::fs::write(&binding.rust_module, strip_inner_attributes(&fixed)).unwrap();
    }
}

/// Removes the `#![...]` attributes at the start of the generated file (token-stream text:
/// `# ! [ ... ]`), skipping brackets inside string literals.
fn strip_inner_attributes(code: &str) -> &str {
    let mut rest = code.trim_start();
    while let Some(after) = rest.strip_prefix("# ! [") {
        let (mut depth, mut in_str, mut escaped) = (1u32, false, false);
        let mut end = after.len();
        for (i, c) in after.char_indices() {
            match (in_str, escaped, c) {
                (true, true, _) => escaped = false,
                (true, false, '\\') => escaped = true,
                (true, false, '"') => in_str = false,
                (false, _, '"') => in_str = true,
                (false, _, '[') => depth += 1,
                (false, _, ']') => {
                    depth -= 1;
                    if depth == 0 {
                        end = i + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = after[end..].trim_start();
    }
    rest
}
