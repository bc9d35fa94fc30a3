//! The MAVLink layer: the PacFlyer message set and its wire framing.
//!
//! - [`messages`]: payload types generated at build time from `mavlink/pacflyer.xml`, a subset
//!   of the standard `common` dialect with byte-identical field lists (so CRC_EXTRA, and with it
//!   every ground station, agrees). Fields are plain integers, no enums: see
//!   `mavlink/extract_subset.py`; the numbers the core uses are named in [`consts`].
//! - [`frame`]: a sans-IO frame parser (MAVLink v1 and v2, CRC-16/MCRF4XX with CRC_EXTRA,
//!   resynchronisation after garbage) and the v2 serializer.
//!
//! The same code builds for the host and for the ATmega2560 (no heap, no I/O).

pub mod consts;
pub mod frame;
pub mod signing;

/// Generated payload types (`MavMessage` and one struct per message).
#[allow(
    deprecated,
    clippy::all,
    clippy::pedantic,
    unused_imports,
    unused_variables,
    dead_code,
    missing_docs,
    non_camel_case_types,
    rustdoc::all
)]
pub mod messages {
    include!(concat!(env!("OUT_DIR"), "/mavlink/pacflyer.rs"));
}

pub use frame::{
    serialize, FrameParser, Header, ParserStats, Version, MAX_FRAME_LEN, MIN_SERIALIZE_BUF,
};
pub use messages::MavMessage;

/// A COMMAND_LONG to (`target_system`, `target_component`) with params 1-7 (ground-station
/// side: the SITL mission runner and the tests).
pub fn command_long(target: (u8, u8), command: u16, p: &[f32; 7]) -> MavMessage {
    MavMessage::COMMAND_LONG(messages::COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command,
        target_system: target.0,
        target_component: target.1,
        confirmation: 0,
    })
}
