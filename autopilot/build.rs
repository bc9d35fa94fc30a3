//! Generates the MAVLink payload types of the PacFlyer subset dialect (mavlink/pacflyer.xml)
//! with mavlink-bindgen into `$OUT_DIR/pacflyer.rs` (FILE_TRANSFER_PROTOCOL only with the `ftp`
//! feature, the LOG_* messages only with `logs`).
//!
//! The generated code tests `feature = "serde"` / `"arbitrary"` / `"ts-rs"` of the crate it is
//! included in; this crate has a `serde` feature of its own (the SITL shell), which must not
//! switch on serde derives in the no_std message types. Those cfgs are rewritten to the
//! always-false `any()`. Its leading inner attributes (`#![allow(..)]`) cannot stand in an
//! `include!`d file; they are dropped and `src/mavlink/mod.rs` carries the allows instead.
//!
//! It also appends `parse_out_of_line`, the generated `MavMessage::parse` with each message's
//! decoding in a function of its own (`mavlink::frame::decode_one`): in the generated one all
//! of them are inlined into one function whose stack frame holds the buffers of many at once
//! (476 B on the AVR, the deepest stack path of the firmware), and `EXTRA_CRCS`, each
//! message's CRC_EXTRA in a table sorted by id.

use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let xml = manifest.join("mavlink/pacflyer.xml");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("mavlink");
    println!("cargo:rerun-if-changed={}", xml.display());
    println!("cargo:rerun-if-changed=build.rs");
    std::fs::create_dir_all(&out).unwrap();
    // Messages of a feature that is off are left out of the set: without `ftp`,
    // FILE_TRANSFER_PROTOCOL (its 251-byte payload would make every `MavMessage` on the AVR's
    // stack that large); without `logs`, the log protocol's but LOG_REQUEST_LIST and LOG_ENTRY
    // (a list is answered with none; LOG_DATA would take 97 bytes).
    let mut left_out: Vec<u32> = Vec::new();
    if std::env::var_os("CARGO_FEATURE_FTP").is_none() {
        left_out.push(110);
    }
    if std::env::var_os("CARGO_FEATURE_LOGS").is_none() {
        left_out.extend(119..=122);
    }
    // Without the IMU fault checks, VIBRATION (nothing to report).
    if std::env::var_os("CARGO_FEATURE_IMU_CHECKS").is_none() {
        left_out.push(241);
    }
    let xml = if left_out.is_empty() {
        xml
    } else {
        let mut text = std::fs::read_to_string(&xml).unwrap();
        for id in left_out {
            let tag = format!("<message id=\"{id}\"");
            let start = text.find(&tag).unwrap_or_else(|| panic!("message {id} in the XML"));
            let end = start + text[start..].find("</message>").unwrap() + "</message>".len();
            text.replace_range(start..end, "");
        }
        let dir = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("xml");
        std::fs::create_dir_all(&dir).unwrap();
        let filtered = dir.join("pacflyer.xml");
        std::fs::write(&filtered, text).unwrap();
        filtered
    };
    let result =
        mavlink_bindgen::generate(mavlink_bindgen::XmlDefinitions::Files(vec![&xml]), &out)
            .unwrap_or_else(|e| panic!("mavlink-bindgen on {}: {e}", xml.display()));
    for binding in &result.bindings {
        let code = std::fs::read_to_string(&binding.rust_module).unwrap();
        let mut fixed = code;
        for feature in ["serde", "arbitrary", "ts-rs"] {
            fixed = fixed.replace(&format!("feature = \"{feature}\""), "any()");
        }
        let mut code = strip_inner_attributes(&fixed).to_string();
        code.push_str(&parse_out_of_line(&code));
        std::fs::write(&binding.rust_module, code).unwrap();
    }
}

/// `parse_out_of_line` and an `OneMessage` impl for every variant `NAME (NAME_DATA)` of the
/// generated `MavMessage`.
fn parse_out_of_line(code: &str) -> String {
    let start = code.find("pub enum MavMessage {").expect("MavMessage in the generated code");
    let body = &code[start..start + code[start..].find('}').expect("end of MavMessage")];
    let mut names = Vec::new();
    let mut rest = body;
    while let Some(i) = rest.find("_DATA)") {
        let head = &rest[..i];
        let data = &head[head.rfind('(').expect("variant payload") + 1..].trim();
        let variant = head[..head.rfind('(').unwrap()].trim_end();
        let variant =
            &variant[variant.rfind(|c: char| !c.is_alphanumeric() && c != '_').unwrap() + 1..];
        assert_eq!(*data, variant, "variant {variant} carries {data}_DATA");
        names.push(variant.to_string());
        rest = &rest[i + "_DATA)".len()..];
    }
    assert!(!names.is_empty(), "no message variants found");
    let mut out = String::from(
        "\n/// `MavMessage::parse`, each message decoded out of line (build.rs).\n\
         pub fn parse_out_of_line(version: MavlinkVersion, id: u32, payload: &[u8]) \
         -> Result<MavMessage, ::mavlink_core::error::ParserError> {\n    match id {\n",
    );
    for n in &names {
        out.push_str(&format!(
            "        {n}_DATA::ID => crate::mavlink::frame::decode_one::<{n}_DATA>(version, payload),\n"
        ));
    }
    out.push_str(
        "        _ => Err(::mavlink_core::error::ParserError::UnknownMessage { id }),\n    }\n}\n",
    );
    // CRC_EXTRA by message id as a table in flash, sorted by id for a binary search
    // (`mavlink::frame::extra_crc`): the generated `MavMessage::extra_crc` is a `match`, which
    // the AVR build turns into 1.7 KB of 32-bit compares.
    out.push_str(&format!(
        "\n/// (message id, CRC_EXTRA) of every message of the set, sorted by id.\n\
         #[cfg_attr(target_arch = \"avr\", link_section = \".progmem.data\")]\n\
         pub(crate) static EXTRA_CRCS: crate::flash::FlashTable<(u16, u8), {}> = \
         crate::flash::FlashTable::new(crate::mavlink::frame::sorted_by_id([\n",
        names.len()
    ));
    for n in &names {
        out.push_str(&format!("    ({n}_DATA::ID as u16, {n}_DATA::EXTRA_CRC),\n"));
    }
    out.push_str("]));\nconst _: () = {\n");
    for n in &names {
        out.push_str(&format!(
            "    assert!({n}_DATA::ID <= u16::MAX as u32, \"message id above 16 bits\");\n"
        ));
    }
    out.push_str("};\n");
    for n in &names {
        out.push_str(&format!(
            "impl crate::mavlink::frame::OneMessage for {n}_DATA {{ \
             fn into_message(self) -> MavMessage {{ MavMessage::{n}(self) }} }}\n"
        ));
    }
    out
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
