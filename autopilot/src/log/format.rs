//! The DataFlash record encoding ArduPilot's `.bin` logs use, as pymavlink's `DFReader`,
//! MAVExplorer and UAV Log Viewer read it.
//!
//! Every record is `0xA3 0x95 <type>` followed by its fields packed little-endian without
//! padding. The log describes itself: an `FMT` record (type 128) per record type gives its
//! name, field format characters and column names, before the first record of that type;
//! `UNIT` and `MULT` records name the unit and multiplier characters, and an `FMTU` record per
//! type gives each column's unit and multiplier. A reader needs no table of its own.
//!
//! Format characters used here (ArduPilot's meaning): `B` u8, `H` u16, `I` u32, `Q` u64,
//! `f` f32, `d` f64, `b` i8, `L` i32 latitude/longitude in 1e-7 degree, `M` u8 flight mode,
//! `n` char\[4\], `N` char\[16\], `Z` char\[64\] (zero-padded, not terminated when full).

/// The two bytes every record starts with.
pub const HEAD: [u8; 2] = [0xA3, 0x95];
/// Record type of `FMT`: fixed, a reader knows it before anything else.
pub const FMT_TYPE: u8 = 128;
/// Largest record this encoder writes (`FMT`: 89 bytes).
pub const MAX_RECORD: usize = 128;

/// One record type: what its `FMT` and `FMTU` records say.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Format {
    pub id: u8,
    /// At most 4 characters.
    pub name: &'static str,
    /// One format character per column; at most 16.
    pub fmt: &'static str,
    /// Column names, comma separated; at most 64 characters.
    pub labels: &'static str,
    /// One unit character per column (`UNITS` below; `-` none, `#` instance).
    pub units: &'static str,
    /// One multiplier character per column (`MULTS` below; `-` none, `?` unknown).
    pub mults: &'static str,
}

/// Bytes a field of format character `c` takes; `None` for a character this encoder does
/// not write.
pub const fn field_len(c: u8) -> Option<usize> {
    Some(match c {
        b'b' | b'B' | b'M' => 1,
        b'h' | b'H' | b'c' | b'C' => 2,
        b'i' | b'I' | b'e' | b'E' | b'L' | b'f' | b'n' => 4,
        b'q' | b'Q' | b'd' => 8,
        b'N' => 16,
        b'Z' => 64,
        _ => return None,
    })
}

impl Format {
    /// Length of a record of this type, header included (`None`: an unknown format
    /// character).
    pub const fn record_len(&self) -> Option<usize> {
        let f = self.fmt.as_bytes();
        let mut len = 3;
        let mut i = 0;
        while i < f.len() {
            match field_len(f[i]) {
                Some(n) => len += n,
                None => return None,
            }
            i += 1;
        }
        Some(len)
    }
}

/// Unit characters and their names (ArduPilot's `UNIT` letters for the same units).
pub const UNITS: &[(u8, &str)] = &[
    (b'-', ""),
    (b'#', "instance"),
    (b's', "s"),
    (b'd', "deg"),
    (b'm', "m"),
    (b'n', "m/s"),
    (b'E', "rad/s"),
    (b'o', "m/s/s"),
    (b'v', "V"),
    (b'A', "A"),
    (b'a', "Ah"),
    (b'Y', "us"),
    (b'%', "%"),
    (b'O', "degC"),
    (b'P', "Pa"),
    (b'D', "deglatitude"),
    (b'U', "deglongitude"),
    (b'h', "degheading"),
    (b'k', "deg/s"),
    (b'G', "Gauss"),
];

/// Multiplier characters and their factors (ArduPilot's `MULT` letters).
pub const MULTS: &[(u8, f64)] =
    &[(b'-', 0.0), (b'?', 1.0), (b'0', 1.0), (b'C', 1e-3), (b'F', 1e-6), (b'G', 1e-7)];

/// `Record`'s writer of each named number type: the field's little-endian bytes.
macro_rules! little_endian {
    ($($t:ident),*) => {
        $(
            pub fn $t(&mut self, v: $t) -> &mut Self {
                self.put(&v.to_le_bytes())
            }
        )*
    };
}

/// A record being built: the header, then fields in format order.
pub struct Record {
    buf: [u8; MAX_RECORD],
    len: usize,
}

impl Record {
    pub fn new(id: u8) -> Self {
        let mut buf = [0u8; MAX_RECORD];
        buf[0] = HEAD[0];
        buf[1] = HEAD[1];
        buf[2] = id;
        Record { buf, len: 3 }
    }

    fn put(&mut self, bytes: &[u8]) -> &mut Self {
        // A field past MAX_RECORD is dropped: a format longer than that is a bug the unit
        // tests of the format table catch, never a panic in flight.
        if let Some(dst) = self.buf.get_mut(self.len..self.len + bytes.len()) {
            dst.copy_from_slice(bytes);
            self.len += bytes.len();
        }
        self
    }

    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.put(&[v])
    }
    little_endian!(u16, u32, i32, u64, f32, f64);
    /// A char\[N\] field: `s` cut to `N` bytes, zero-padded.
    pub fn chars<const N: usize>(&mut self, s: &[u8]) -> &mut Self {
        let mut field = [0u8; N];
        let n = s.len().min(N);
        field[..n].copy_from_slice(&s[..n]);
        self.put(&field)
    }

    pub fn bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

/// Where encoded records go (a file in SITL, a ring a shell drains, a buffer in tests).
pub trait Sink {
    /// Appends one whole record. MUST NOT panic; a sink that is full drops the record.
    fn write(&mut self, record: &[u8]);
}

/// The `FMT` record describing `f`.
pub fn fmt_record(f: &Format) -> Record {
    let mut r = Record::new(FMT_TYPE);
    r.u8(f.id).u8(f.record_len().unwrap_or(0) as u8);
    r.chars::<4>(f.name.as_bytes()).chars::<16>(f.fmt.as_bytes()).chars::<64>(f.labels.as_bytes());
    r
}

/// `FMT` itself, as ArduPilot's logs begin (a reader knows it already; MAVExplorer lists it).
pub const FMT: Format = Format {
    id: FMT_TYPE,
    name: "FMT",
    fmt: "BBnNZ",
    labels: "Type,Length,Name,Format,Columns",
    units: "-----",
    mults: "-----",
};
