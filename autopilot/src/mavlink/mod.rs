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
