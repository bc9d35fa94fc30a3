//! MAVLink 2 message signing, the frame side: the 13-byte signature block and its 48-bit
//! SHA-256 signature (the MAVLink message-signing specification).
//!
//! A signed v2 frame carries incompatibility flag 0x01 and, after its CRC, a block of
//! `link id (1) | timestamp (6, little-endian, 10 us units since 2015-01-01 GMT) | signature (6)`.
//! The signature is the first 6 bytes of SHA-256 over the 32-byte secret key, then the frame
//! from its start marker to the end of its CRC, then the link id and the timestamp.
//! Which frames to accept (the timestamp rules, the exceptions) is the ground side's policy:
//! `gcs/signing.rs`. Without the `signing` feature (the board) no signature is computed: every
//! signed frame reads as not matching, and nothing can be signed.

#[cfg(feature = "signing")]
use sha2::{Digest, Sha256};

/// A MAVLink 2 signing key.
pub type SecretKey = [u8; 32];

/// Bytes of the signature block after the CRC.
pub const SIGNATURE_BLOCK_LEN: usize = 13;
/// Incompatibility flag of a signed frame.
pub const IFLAG_SIGNED: u8 = 0x01;
/// Largest timestamp: 48 bits.
pub const TIMESTAMP_MAX_10US: u64 = (1 << 48) - 1;
/// 2015-01-01 00:00:00 UTC in Unix seconds: the signing timestamp's epoch.
pub const EPOCH_UNIX_S: u64 = 1_420_070_400;

/// The signature block of a received frame, and whether its signature matched the key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameSignature {
    /// The sender's link id (part of the stream key).
    pub link_id: u8,
    pub timestamp_10us: u64,
    /// The signature matches the key the parser was given (false without a key).
    pub valid: bool,
}

/// The 6-byte signature of `frame` (start marker to the end of the CRC, incompatibility flag
/// set) with `link_id` and `timestamp_10us` (its low 48 bits). Out of line: one copy of the
/// hash for checking and signing (the AVR's flash).
#[cfg(feature = "signing")]
#[inline(never)]
pub fn signature(key: &SecretKey, frame: &[u8], link_id: u8, timestamp_10us: u64) -> [u8; 6] {
    let mut h = Sha256::new();
    h.update(key);
    h.update(frame);
    h.update([link_id]);
    h.update(&timestamp_10us.to_le_bytes()[..6]);
    let d = h.finalize();
    [d[0], d[1], d[2], d[3], d[4], d[5]]
}

/// Reads the signature block `block` of `frame` and checks it against `key` (`valid` is false
/// without a key). The comparison does not stop at the first differing byte.
pub fn check(
    key: Option<&SecretKey>,
    frame: &[u8],
    block: &[u8; SIGNATURE_BLOCK_LEN],
) -> FrameSignature {
    let link_id = block[0];
    let mut ts = [0u8; 8];
    ts[..6].copy_from_slice(&block[1..7]);
    let timestamp_10us = u64::from_le_bytes(ts);
    #[cfg(feature = "signing")]
    let valid = key.is_some_and(|k| {
        let want = signature(k, frame, link_id, timestamp_10us);
        want.iter().zip(&block[7..]).fold(0u8, |d, (a, b)| d | (a ^ b)) == 0
    });
    #[cfg(not(feature = "signing"))]
    let valid = {
        let _ = (key, frame);
        false
    };
    FrameSignature { link_id, timestamp_10us, valid }
}

/// The signing timestamp of a Unix time in microseconds (0 before 2015).
pub fn timestamp_of_unix_us(unix_us: u64) -> u64 {
    (unix_us / 10).saturating_sub(EPOCH_UNIX_S * 100_000).min(TIMESTAMP_MAX_10US)
}

/// True for a key of all zeros: SETUP_SIGNING with it turns signing off.
pub fn is_zero_key(key: &SecretKey) -> bool {
    key.iter().all(|&b| b == 0)
}

#[cfg(all(test, feature = "signing"))]
mod tests {
    use super::*;

    /// SHA-256 of "abc" (FIPS 180-2, appendix B.1): the hash the signature truncates.
    #[test]
    fn sha256_matches_the_standard_vector() {
        let d = Sha256::digest(b"abc");
        assert_eq!(
            d[..8],
            [0xba, 0x78, 0x16, 0xbf, 0x8f, 0x01, 0xcf, 0xea],
            "FIPS 180-2 B.1 first bytes"
        );
    }

    #[test]
    fn unix_time_to_signing_timestamp() {
        assert_eq!(timestamp_of_unix_us(EPOCH_UNIX_S * 1_000_000), 0);
        assert_eq!(timestamp_of_unix_us((EPOCH_UNIX_S + 1) * 1_000_000 + 25), 100_002);
        assert_eq!(timestamp_of_unix_us(5), 0);
    }
}
