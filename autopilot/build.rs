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
//! It also appends the tables of the table-driven codec (`mavlink::frame::decode` and
//! `encode`): per message (in `MavMessage` variant order, which `#[repr(u8)]` makes the tag)
//! its id, CRC_EXTRA, lengths and fields, per field its place in the `MavMessage` bytes and
//! its wire length, and the ids sorted for a binary search. The generated `deser` and `ser`
//! of the 52 messages were one function each, 24 KB of the ATmega2560's flash; the shared
//! codec is one loop over these tables. Char-array fields (`CharArray` keeps a length beside
//! its bytes) go through two small generated matches, `set_chars` and `chars_of`.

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
        // The tag as one byte at the start (the codec writes and reads it; the generated
        // code never depends on the representation).
        let repr = "# [repr (u32)] pub enum MavMessage {";
        assert!(code.contains(repr), "MavMessage is repr(u32) in the generated code");
        code = code.replace(repr, "# [repr (u8)] pub enum MavMessage {");
        code.push_str(&codec_tables(&code, &xml));
        std::fs::write(&binding.rust_module, code).unwrap();
    }
}

/// The variant names of the generated `MavMessage`, in declaration order.
fn variant_names(code: &str) -> Vec<String> {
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
    assert!(names.len() <= 256, "the tag is one byte");
    names
}

/// The codec's tables (`CODEC_MESSAGES`, `CODEC_FIELDS`, `CODEC_IDS`), checked at compile
/// time against the generated types, and `set_chars` / `chars_of`.
fn codec_tables(code: &str, xml: &std::path::Path) -> String {
    use mavlink_bindgen::parser::{parse_profile, MavType};
    let names = variant_names(code);
    let mut parsed = std::collections::HashSet::new();
    let profile = parse_profile(
        xml.parent().unwrap(),
        std::path::Path::new(xml.file_name().unwrap()),
        &mut parsed,
    )
    .unwrap_or_else(|e| panic!("parsing {}: {e}", xml.display()));
    let by_name: std::collections::HashMap<&str, _> =
        profile.messages.values().map(|m| (m.name.as_str(), m)).collect();
    let mut rows = String::new();
    let mut fields = String::new();
    let mut checks = String::new();
    let mut set_chars = String::new();
    let mut chars_of = String::new();
    let mut n_fields = 0usize;
    for n in &names {
        let m = by_name.get(n.as_str()).unwrap_or_else(|| panic!("message {n} in the XML"));
        let (mut wire, mut base_len, mut chars) = (0usize, 0usize, 0);
        let first = n_fields;
        for f in &m.fields {
            let len = f.mavtype.size();
            assert!(f.enumtype.is_none(), "{n}.{}: enum fields are not in the set", f.name);
            if let MavType::CharArray(size) = f.mavtype {
                chars += 1;
                assert_eq!(chars, 1, "{n}: one char array per message");
                fields.push_str(&format!("    crate::mavlink::frame::FieldRow::CHARS({len}),\n"));
                set_chars.push_str(&format!(
                    "        MavMessage::{n}(d) => d.{f} = CharArray::new(\
                     crate::mavlink::frame::wire_array::<{size}>(payload, {wire})),\n",
                    f = f.name
                ));
                chars_of.push_str(&format!("        MavMessage::{n}(d) => &d.{}[..],\n", f.name));
            } else {
                fields.push_str(&format!(
                    "    crate::mavlink::frame::FieldRow::at::<{n}_DATA>(\
                     ::core::mem::offset_of!({n}_DATA, {f}), {len}),\n",
                    f = f.name
                ));
                checks.push_str(&format!(
                    "    assert!(::core::mem::size_of::<{ty}>() == {len}, \"{n}.{f}\");\n",
                    ty = f.mavtype.rust_type(),
                    f = f.name
                ));
            }
            wire += len;
            if !f.is_extension {
                base_len = wire;
            }
            n_fields += 1;
        }
        assert!(wire <= 255 && n_fields - first <= 255, "{n}: payload or field count");
        rows.push_str(&format!(
            "    crate::mavlink::frame::MessageRow {{ id: {n}_DATA::ID as u16, \
             extra_crc: {n}_DATA::EXTRA_CRC, len: {wire}, base_len: {base_len}, \
             first: {first}, fields: {count}, \
             size: crate::mavlink::frame::MessageRow::size_of::<{n}_DATA>() }},\n",
            count = n_fields - first
        ));
        checks.push_str(&format!(
            "    assert!({n}_DATA::ID <= u16::MAX as u32, \"message id above 16 bits\");\n\
             assert!({n}_DATA::ENCODED_LEN == {wire}, \"{n}: encoded length\");\n"
        ));
    }
    let count = names.len();
    let mut ids = String::new();
    for (tag, n) in names.iter().enumerate() {
        ids.push_str(&format!("    ({n}_DATA::ID as u16, {tag}),\n"));
    }
    format!(
        "\nconst RAW_MESSAGES: [crate::mavlink::frame::MessageRow; {count}] = [\n{rows}];\n\
         const RAW_FIELDS: [crate::mavlink::frame::FieldRow; {n_fields}] = [\n{fields}];\n\
         const RUNS: usize = crate::mavlink::frame::run_count(&RAW_MESSAGES, &RAW_FIELDS);\n\
         const MERGED: ([crate::mavlink::frame::MessageRow; {count}], \
         [crate::mavlink::frame::FieldRow; RUNS]) = \
         crate::mavlink::frame::merge_runs(RAW_MESSAGES, &RAW_FIELDS);\n\
         /// Each message of the set in `MavMessage` variant order (its tag), for the codec \
         (`mavlink::frame`).\n\
         #[cfg_attr(target_arch = \"avr\", link_section = \".progmem.data\")]\n\
         pub(crate) static CODEC_MESSAGES: crate::flash::FlashTable<\
         crate::mavlink::frame::MessageRow, {count}> = crate::flash::FlashTable::new(MERGED.0);\n\
         /// The fields of every message in wire order, each message's from `MessageRow::first`, \
         merged into runs that are contiguous on the wire and in memory.\n\
         #[cfg_attr(target_arch = \"avr\", link_section = \".progmem.data\")]\n\
         pub(crate) static CODEC_FIELDS: crate::flash::FlashTable<\
         crate::mavlink::frame::FieldRow, RUNS> = crate::flash::FlashTable::new(MERGED.1);\n\
         /// (message id, tag) of every message of the set, sorted by id.\n\
         #[cfg_attr(target_arch = \"avr\", link_section = \".progmem.data\")]\n\
         pub(crate) static CODEC_IDS: crate::flash::FlashTable<(u16, u8), {count}> = \
         crate::flash::FlashTable::new(crate::mavlink::frame::sorted_by_id([\n{ids}]));\n\
         const _: () = {{\n{checks}}};\n\
         /// The char-array field of a decoded message from its payload (zero padded).\n\
         pub(crate) fn set_chars(msg: &mut MavMessage, payload: &[u8]) {{\n    match msg {{\n\
         {set_chars}        _ => {{}}\n    }}\n}}\n\
         /// The bytes of a message's char-array field (none if it has no such field).\n\
         pub(crate) fn chars_of(msg: &MavMessage) -> &[u8] {{\n    match msg {{\n\
         {chars_of}        _ => &[],\n    }}\n}}\n"
    )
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
