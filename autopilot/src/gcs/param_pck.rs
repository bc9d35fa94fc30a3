//! `@PARAM/param.pck`: the parameter table as ArduPilot's packed parameter file, generated on
//! the fly from the one table (no copy of the file in RAM), for MAVLink FTP (`ftp.rs`).
//!
//! The format (ArduPilot `AP_Filesystem_Param`, parsed by MAVProxy's `param_ftp` module and by
//! QGroundControl; all little endian):
//!
//! - header: `u16` magic 0x671b (0x671c when the file carries defaults), `u16` number of
//!   parameters in the file, `u16` total number of parameters on the vehicle;
//! - per parameter: a byte `type | flags << 4` (type 4 = float; flag bit 0: a default follows
//!   the value), a byte `common_len | (name_len - 1) << 4` (the first `common_len` bytes of the
//!   name are those of the previous entry's name, `name_len` bytes follow), the name bytes, the
//!   value and, when flagged, the default;
//! - zero bytes before an entry are padding, skipped by readers: ArduPilot inserts them so that
//!   the entry's last value does not straddle a boundary of the client's read size (a re-read
//!   of a lost packet then never tears a value that changed meanwhile). The same rule is used
//!   here with the session's read size.
//!
//! One deviation, for a layout that does not depend on the values: with defaults every entry
//! carries its default (ArduPilot leaves it out where the value equals the default, so a
//! PARAM_SET during a download would shift every later byte). Readers take a flagged default
//! equal to the value exactly as a missing one.

use crate::flash::Name16;
use crate::params::{self, Params, COUNT};

/// Magic of a file without defaults.
pub const MAGIC: u16 = 0x671b;
/// Magic of a file whose entries carry their defaults (`?withdefaults=1`).
pub const MAGIC_WITH_DEFAULTS: u16 = 0x671c;
/// Header bytes (magic, count in the file, total count).
pub const HEADER_LEN: u32 = 6;
/// ArduPilot's `AP_PARAM_FLOAT`: every PacFlyer parameter is a float.
const TYPE_FLOAT: u8 = 4;
const VALUE_LEN: usize = 4;
/// The longest entry: 3 pad bytes, the two head bytes, a 16-byte name, value and default.
const MAX_ENTRY_LEN: usize = 3 + 2 + 16 + 2 * VALUE_LEN;

/// What the client asked for in the file name's query (`param.pck?withdefaults=1&start=N&count=C`,
/// as ArduPilot accepts it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PckOptions {
    pub with_defaults: bool,
    /// First parameter index in the file.
    pub start: u16,
    /// At most this many parameters (0: all from `start`).
    pub count: u16,
}

impl PckOptions {
    /// Parses the query after `param.pck` (`b""` or `b"?k=v&k=v"`); `None` for an unknown key or
    /// a value out of range (ArduPilot refuses those with EINVAL), or a start past the table.
    pub fn parse(query: &[u8]) -> Option<Self> {
        let mut o = PckOptions::default();
        if query.is_empty() {
            return Some(o);
        }
        let rest = query.strip_prefix(b"?")?;
        for kv in rest.split(|&b| b == b'&') {
            let eq = kv.iter().position(|&b| b == b'=')?;
            let (key, value) = (&kv[..eq], &kv[eq + 1..]);
            let v = decimal(value)?;
            match key {
                b"withdefaults" if v <= 1 => o.with_defaults = v == 1,
                b"start" if (v as usize) < COUNT => o.start = v as u16,
                b"count" if v < u16::MAX as u32 => o.count = v as u16,
                _ => return None,
            }
        }
        Some(o)
    }

    /// Parameters in the file.
    pub fn num_params(&self) -> usize {
        let n = COUNT.saturating_sub(self.start as usize);
        if self.count > 0 {
            n.min(self.count as usize)
        } else {
            n
        }
    }
}

/// A decimal number of 1 to 9 digits.
fn decimal(s: &[u8]) -> Option<u32> {
    if s.is_empty() || s.len() > 9 {
        return None;
    }
    s.iter().try_fold(0u32, |acc, &b| b.is_ascii_digit().then(|| acc * 10 + (b - b'0') as u32))
}

/// One entry to pack (a struct: on the AVR more than 18 bytes of arguments go on the stack,
/// which this toolchain miscompiles).
struct EntryArgs {
    name: Name16,
    /// The previous entry's name.
    prev: Option<Name16>,
    value: f32,
    default: f32,
    with_defaults: bool,
    /// Where the entry starts, bytes after the header.
    data_ofs: u32,
    block: u32,
}

/// Packs one entry into `out`; returns its length including padding.
fn pack_entry(a: &EntryArgs, out: &mut [u8; MAX_ENTRY_LEN]) -> usize {
    let (with_defaults, data_ofs, block) = (a.with_defaults, a.data_ofs, a.block);
    let (value, default) = (a.value, a.default);
    let name = a.name.as_bytes();
    let prev = a.prev.as_ref().map_or(&[][..], Name16::as_bytes);
    let mut common = name.iter().zip(prev).take_while(|(a, b)| a == b).count().min(15);
    if common == name.len() {
        // Never an empty tail (name_len is stored minus one).
        common = common.saturating_sub(1);
    }
    let tail = &name[common..];
    let values = if with_defaults { 2 * VALUE_LEN } else { VALUE_LEN };
    let body_len = 2 + tail.len() + values;
    let end = data_ofs + HEADER_LEN + body_len as u32;
    let into_block = if block > 0 { end % block } else { 0 };
    let pad = if into_block > 0 && into_block < VALUE_LEN as u32 {
        VALUE_LEN - into_block as usize
    } else {
        0
    };
    out[..pad].fill(0);
    let b = &mut out[pad..];
    b[0] = TYPE_FLOAT | (with_defaults as u8) << 4;
    b[1] = common as u8 | ((tail.len() - 1) as u8) << 4;
    b[2..2 + tail.len()].copy_from_slice(tail);
    let v = 2 + tail.len();
    b[v..v + VALUE_LEN].copy_from_slice(&value.to_le_bytes());
    if with_defaults {
        b[v + VALUE_LEN..v + values].copy_from_slice(&default.to_le_bytes());
    }
    pad + body_len
}

/// Copies the part of `src` (file bytes from `src_pos`) that falls in `[offset, offset +
/// out.len())` to its place in `out`; returns the end of that part in `out`.
fn copy_overlap(src: &[u8], src_pos: u32, offset: u32, out: &mut [u8]) -> usize {
    let src_end = src_pos as u64 + src.len() as u64;
    let out_end = offset as u64 + out.len() as u64;
    let from = (src_pos as u64).max(offset as u64);
    let to = src_end.min(out_end);
    if from >= to {
        return 0;
    }
    let s = (from - src_pos as u64) as usize;
    let o = (from - offset as u64) as usize;
    let n = (to - from) as usize;
    out[o..o + n].copy_from_slice(&src[s..s + n]);
    o + n
}

/// Walks the file, handing each piece (header, then entries) with its file position to `f`;
/// stops early when `f` returns false. Values from `params` (`None`: the defaults).
fn walk(
    params: Option<&Params>,
    opts: PckOptions,
    block: u32,
    mut f: impl FnMut(&[u8], u32) -> bool,
) -> u32 {
    let magic = if opts.with_defaults { MAGIC_WITH_DEFAULTS } else { MAGIC };
    let n = opts.num_params();
    let mut head = [0u8; HEADER_LEN as usize];
    head[..2].copy_from_slice(&magic.to_le_bytes());
    head[2..4].copy_from_slice(&(n as u16).to_le_bytes());
    head[4..].copy_from_slice(&(COUNT as u16).to_le_bytes());
    if !f(&head, 0) {
        return HEADER_LEN;
    }
    let mut pos = HEADER_LEN;
    let mut prev: Option<Name16> = None;
    let first = opts.start as usize;
    let mut entry = [0u8; MAX_ENTRY_LEN];
    for i in first..first + n {
        let Some(d) = params::def(i) else { break };
        let value = params.and_then(|p| p.get_index(i)).unwrap_or(d.default);
        let args = EntryArgs {
            name: d.name,
            prev,
            value,
            default: d.default,
            with_defaults: opts.with_defaults,
            data_ofs: pos - HEADER_LEN,
            block,
        };
        let len = pack_entry(&args, &mut entry);
        let more = f(&entry[..len], pos);
        pos += len as u32;
        prev = Some(d.name);
        if !more {
            break;
        }
    }
    pos
}

/// Reads the file from `offset` into `out` with padding for reads of `block` bytes; returns
/// the bytes read (0 at or past the end of the file).
pub fn read(params: &Params, opts: PckOptions, block: u32, offset: u32, out: &mut [u8]) -> usize {
    let end = offset as u64 + out.len() as u64;
    let mut n = 0;
    walk(Some(params), opts, block, |piece, pos| {
        n = n.max(copy_overlap(piece, pos, offset, out));
        (pos as u64 + piece.len() as u64) < end
    });
    n
}

/// The file's length with padding for reads of `block` bytes (independent of the values).
pub fn len(opts: PckOptions, block: u32) -> u32 {
    walk(None, opts, block, |_, _| true)
}

/// ArduPilot's `crc_crc32` (the reflected CRC-32 polynomial from a zero seed, no final
/// inversion; what its FTP CalcFileCRC32 reports and MAVProxy's `crc` compares) of `bytes`,
/// continuing from `crc`. Bitwise: a table would cost 1 KB of flash.
pub fn crc32(mut crc: u32, bytes: &[u8]) -> u32 {
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = (crc >> 1) ^ (0xEDB8_8320 & (crc & 1).wrapping_neg());
        }
    }
    crc
}

/// CRC of the whole file (`crc32`) with padding for reads of `block` bytes.
pub fn file_crc32(params: &Params, opts: PckOptions, block: u32) -> u32 {
    let mut crc = 0;
    walk(Some(params), opts, block, |piece, _| {
        crc = crc32(crc, piece);
        true
    });
    crc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamId;

    /// A decoded entry: name, value, default.
    type Entry = (String, f32, Option<f32>);

    /// An independent decoder following MAVProxy's `param_ftp` module: (name, value, default).
    fn decode(data: &[u8]) -> (u16, u16, u16, Vec<Entry>) {
        let magic = u16::from_le_bytes([data[0], data[1]]);
        let num = u16::from_le_bytes([data[2], data[3]]);
        let total = u16::from_le_bytes([data[4], data[5]]);
        let with_defaults = magic == MAGIC_WITH_DEFAULTS;
        let mut d = &data[6..];
        let mut last: Vec<u8> = Vec::new();
        let mut out = Vec::new();
        loop {
            while d.first() == Some(&0) {
                d = &d[1..];
            }
            if d.is_empty() {
                break;
            }
            let (ptype, plen) = (d[0], d[1]);
            assert_eq!(ptype & 0x0f, 4, "float type");
            let has_default = with_defaults && (ptype >> 4) & 1 != 0;
            let name_len = ((plen >> 4) & 0x0f) as usize + 1;
            let common = (plen & 0x0f) as usize;
            let mut name = last[..common].to_vec();
            name.extend_from_slice(&d[2..2 + name_len]);
            let v = 2 + name_len;
            let value = f32::from_le_bytes(d[v..v + 4].try_into().unwrap());
            let default =
                has_default.then(|| f32::from_le_bytes(d[v + 4..v + 8].try_into().unwrap()));
            d = &d[v + 4 + if has_default { 4 } else { 0 }..];
            last = name.clone();
            out.push((String::from_utf8(name).unwrap(), value, default));
        }
        (magic, num, total, out)
    }

    fn whole(params: &Params, opts: PckOptions, block: u32) -> Vec<u8> {
        let mut file = Vec::new();
        let mut chunk = vec![0u8; block as usize];
        loop {
            let n = read(params, opts, block, file.len() as u32, &mut chunk);
            if n == 0 {
                break;
            }
            file.extend_from_slice(&chunk[..n]);
        }
        file
    }

    #[test]
    fn every_parameter_with_its_value_and_default() {
        let mut p = Params::defaults();
        p.set(ParamId::Q_A_RAT_RLL_P, 10.5).unwrap();
        let opts = PckOptions { with_defaults: true, ..Default::default() };
        let file = whole(&p, opts, 239);
        assert_eq!(file.len() as u32, len(opts, 239));
        let (magic, num, total, entries) = decode(&file);
        assert_eq!((magic, num as usize, total as usize), (MAGIC_WITH_DEFAULTS, COUNT, COUNT));
        assert_eq!(entries.len(), COUNT);
        for (i, (name, value, default)) in entries.iter().enumerate() {
            let d = params::def(i).unwrap();
            assert_eq!(name, d.name.as_str());
            assert_eq!(*value, p.get_index(i).unwrap(), "{name}");
            assert_eq!(*default, Some(d.default), "{name}");
        }
        assert_eq!(entries[ParamId::Q_A_RAT_RLL_P as usize].1, 10.5);
    }

    #[test]
    fn without_defaults_names_share_prefixes() {
        let p = Params::defaults();
        let file = whole(&p, PckOptions::default(), 239);
        let (magic, _, _, entries) = decode(&file);
        assert_eq!(magic, MAGIC);
        assert!(entries.iter().all(|e| e.2.is_none()));
        // SCHED_FAST_HZ then SCHED_OUTER_HZ: "SCHED_" (6 bytes) in common.
        assert_eq!(&file[6..8], &[4, (13 - 1) << 4]);
        assert_eq!(file[8 + 13 + 4 + 1] & 0x0f, 6);
        // Compressed: well under the 2 + 16 + 4 bytes an entry would take uncompressed.
        assert!(file.len() < 6 + COUNT * 16, "{} bytes", file.len());
    }

    #[test]
    fn no_value_straddles_a_read_boundary_and_any_offset_reads_the_same_bytes() {
        let p = Params::defaults();
        for block in [32u32, 80, 239] {
            for with_defaults in [false, true] {
                let opts = PckOptions { with_defaults, ..Default::default() };
                let file = whole(&p, opts, block);
                // Every entry's end lies at least 4 bytes past a block start, or on it.
                let mut pos = 6usize;
                let d = &file[..];
                while pos < d.len() {
                    while pos < d.len() && d[pos] == 0 {
                        pos += 1;
                    }
                    if pos >= d.len() {
                        break;
                    }
                    let name_len = ((d[pos + 1] >> 4) & 0x0f) as usize + 1;
                    let end = pos + 2 + name_len + if with_defaults { 8 } else { 4 };
                    let m = end as u32 % block;
                    assert!(m == 0 || m >= 4, "block {block}: entry ends {m} into a block");
                    pos = end;
                }
                // Unaligned reads of odd sizes give the same bytes.
                for (ofs, n) in [(0u32, 1usize), (5, 3), (7, 100), (200, 239), (1000, 17)] {
                    let mut buf = vec![0u8; n];
                    let got = read(&p, opts, block, ofs, &mut buf);
                    let want = file.get(ofs as usize..).map_or(0, |r| r.len().min(n));
                    assert_eq!(got, want);
                    assert_eq!(&buf[..got], &file[ofs as usize..ofs as usize + got]);
                }
                let mut buf = [0u8; 8];
                assert_eq!(read(&p, opts, block, file.len() as u32, &mut buf), 0);
                assert_eq!(read(&p, opts, block, u32::MAX, &mut buf), 0);
            }
        }
    }

    #[test]
    fn query_start_and_count() {
        assert_eq!(PckOptions::parse(b""), Some(PckOptions::default()));
        let o = PckOptions::parse(b"?withdefaults=1&start=3&count=2").unwrap();
        assert_eq!(o, PckOptions { with_defaults: true, start: 3, count: 2 });
        for bad in
            [&b"?withdefaults=2"[..], b"?x=1", b"?start=", b"withdefaults=1", b"?start=99999"]
        {
            assert_eq!(PckOptions::parse(bad), None, "{}", String::from_utf8_lossy(bad));
        }
        let p = Params::defaults();
        let file = whole(&p, o, 239);
        let (_, num, total, entries) = decode(&file);
        assert_eq!((num, total as usize), (2, COUNT));
        let names: Vec<_> = entries.iter().map(|e| e.0.clone()).collect();
        assert_eq!(
            names,
            [params::def(3).unwrap().name.as_str(), params::def(4).unwrap().name.as_str()]
        );
    }

    #[test]
    fn crc_is_ardupilots() {
        // crc_crc32(0, "123456789"): zlib's 0xcbf43926 without its two inversions.
        assert_eq!(crc32(0, b"123456789"), 0x2dfd_2d88);
        let p = Params::defaults();
        let opts = PckOptions::default();
        assert_eq!(file_crc32(&p, opts, 239), crc32(0, &whole(&p, opts, 239)));
    }
}
