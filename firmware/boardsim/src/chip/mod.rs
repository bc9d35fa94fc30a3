//! The ATmega2560 (simavr) running the firmware ELF, and the seam to the board's other chips.
//!
//! [`Mcu`] owns the simulated CPU and a [`Peripherals`] value (the board's sensors, receivers
//! and servos); simavr calls back into it for every SPI byte, TWI event, UART byte and watched
//! pin edge, and for the timers the peripherals schedule. Callbacks get a [`Chip`], through
//! which the peripherals act on the CPU's pins and buses, nothing else.
//!
//! Re-entrancy: a callback must not cause another callback. Driving a pin that is also
//! watched, for instance, would; the board never watches the pins it drives, and the UART
//! FIFO's XON/XOFF are kept by the shim, not called back.

pub mod elf;
pub mod ffi;

use std::ffi::{c_char, c_int, c_void};
use std::fmt;
use std::path::Path;

/// The APM 2.5's crystal.
pub const CPU_HZ: u32 = 16_000_000;
/// Cycles per microsecond at [`CPU_HZ`].
pub const CYCLES_PER_US: u64 = (CPU_HZ / 1_000_000) as u64;
/// Timers the peripherals may schedule (ids `0..TIMER_IDS`).
pub const TIMER_IDS: usize = 16;
/// Size of the ATmega2560's EEPROM.
pub const EEPROM_BYTES: usize = 4096;
/// The ATmega2560's flash (datasheet, 256 KB program memory).
pub const FLASH_BYTES: usize = 256 * 1024;

/// A TWI (I2C) bus event as simavr's master reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TwiEvent {
    /// simavr's `TWI_COND_*` bits.
    pub cond: u8,
    /// The address byte (7-bit address << 1 | read).
    pub addr: u8,
    pub data: u8,
}

pub mod twi_cond {
    pub const START: u8 = 1 << 0;
    pub const STOP: u8 = 1 << 1;
    pub const WRITE: u8 = 1 << 4;
    pub const READ: u8 = 1 << 5;
}

/// A slave's answer to a [`TwiEvent`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TwiReply {
    /// Not addressed (the master sees NACK).
    None,
    Ack,
    /// The byte for a read.
    Data(u8),
}

/// The board around the CPU. Each call may act on the chip through `chip`.
pub trait Peripherals {
    /// One byte on SPI, at the end of its transfer: returns MISO for the MOSI byte.
    fn spi_exchange(&mut self, chip: &Chip, mosi: u8) -> u8;
    fn twi_event(&mut self, chip: &Chip, ev: TwiEvent) -> TwiReply;
    fn uart_out(&mut self, chip: &Chip, uart: u8, byte: u8);
    /// A pin watched with [`Chip::watch_pin`] changed level.
    fn pin(&mut self, chip: &Chip, id: u32, level: bool);
    /// Timer `id` fired at cycle `cycle`; return the absolute cycle of its next firing.
    fn timer(&mut self, chip: &Chip, id: usize, cycle: u64) -> Option<u64>;
}

#[derive(Debug)]
pub enum ChipError {
    /// The ELF could not be read or simavr could not take it.
    Load(String),
    /// The firmware ran into `cli; sleep` (simavr: done) or crashed, at this cycle.
    Stopped { crashed: bool, cycle: u64 },
}

impl fmt::Display for ChipError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ChipError::Load(m) => write!(f, "loading the firmware: {m}"),
            ChipError::Stopped { crashed: true, cycle } => {
                write!(f, "the simulated CPU crashed at cycle {cycle}")
            }
            ChipError::Stopped { crashed: false, cycle } => write!(
                f,
                "the firmware stopped at cycle {cycle} (interrupts off and sleeping: a halt)"
            ),
        }
    }
}

impl std::error::Error for ChipError {}

#[repr(C)]
struct TimerTag {
    ctx: *mut c_void,
    id: usize,
}

/// A 16-bit timer's output compare unit (ATmega2560 datasheet, section 17).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CompareUnit {
    /// The timer, '1'..'5'.
    pub timer: char,
    /// 0 = A, 1 = B, 2 = C.
    pub unit: u8,
    /// Data address of the timer's TCCRnA (the register summary, datasheet section 34).
    pub tccra: u16,
}

impl CompareUnit {
    /// Where COMnx1:0 sit in TCCRnA: bits 7:6 for A, 5:4 for B, 3:2 for C.
    pub fn com_shift(self) -> u8 {
        6 - 2 * self.unit
    }
}

/// The peripherals' handle on the CPU, valid during a callback or between runs.
pub struct Chip {
    b: *mut ffi::BsBoard,
    tags: *mut TimerTag,
    fire: ffi::TimerFn,
}

impl Chip {
    pub fn cycle(&self) -> u64 {
        // SAFETY: `b` is the live board of the Mcu that made this Chip.
        unsafe { ffi::bs_cycle(self.b) }
    }

    /// Simulated microseconds since reset.
    pub fn micros(&self) -> u64 {
        self.cycle() / CYCLES_PER_US
    }

    /// Watch pin `pin` of port `port` (`'A'..='L'`); edges arrive as `Peripherals::pin(id)`.
    pub fn watch_pin(&self, port: char, pin: u8, id: u32) {
        // SAFETY: see `cycle`.
        let r = unsafe { ffi::bs_watch_pin(self.b, port as c_char, pin, id) };
        assert_eq!(r, 0, "no port {port}");
    }

    /// Watch an output pin that a timer's compare unit drives: its level as the chip drives
    /// it, the compare unit's waveform while the unit is connected (the port register then
    /// has no say), the port's otherwise; edges arrive as `Peripherals::pin(id)`.
    pub fn watch_output(&self, pin: (char, u8), unit: CompareUnit, id: u32) {
        // SAFETY: see `cycle`.
        let r = unsafe {
            ffi::bs_watch_output(
                self.b,
                pin.0 as c_char,
                pin.1,
                unit.timer as c_char,
                unit.unit,
                unit.tccra,
                unit.com_shift(),
                id,
            )
        };
        assert_eq!(r, 0, "no port {} or timer {}", pin.0, unit.timer);
    }

    /// Drive an input pin (a line the board's other chips drive into the CPU).
    pub fn drive_pin(&self, port: char, pin: u8, level: bool) {
        // SAFETY: see `cycle`.
        let r = unsafe { ffi::bs_drive_pin(self.b, port as c_char, pin, level as u32) };
        assert_eq!(r, 0, "no port {port}");
    }

    /// Bytes into USART `uart`'s receiver as far as its FIFO takes them (simavr delivers
    /// them at the configured baud); returns how many were taken.
    pub fn uart_push(&self, uart: u8, bytes: &[u8]) -> usize {
        let n = bytes.len().min(c_int::MAX as usize) as c_int;
        // SAFETY: see `cycle`; the shim reads `n` bytes.
        unsafe { ffi::bs_uart_push(self.b, uart, bytes.as_ptr(), n) as usize }
    }

    /// The baud rate USART `uart` is set to (`None` before the firmware sets it).
    pub fn uart_baud(&self, uart: u8) -> Option<f64> {
        let mut u2x: c_int = 0;
        // SAFETY: see `cycle`.
        let ubrr = unsafe { ffi::bs_uart_ubrr(self.b, uart, &mut u2x) };
        let div = if u2x != 0 { 8.0 } else { 16.0 };
        let baud = CPU_HZ as f64 / (div * (ubrr as f64 + 1.0));
        // UBRR = 0 after reset is 1 Mbaud: nobody has configured the port yet.
        (ubrr != 0).then_some(baud)
    }

    /// Millivolts on ADC input `channel`.
    pub fn adc_in(&self, channel: u8, millivolts: u32) {
        // SAFETY: see `cycle`.
        unsafe { ffi::bs_adc_in(self.b, channel, millivolts) }
    }

    /// Fire timer `id` after `cycles` cycles (replaces a pending firing of the same id).
    pub fn schedule(&self, id: usize, cycles: u64) {
        assert!(id < TIMER_IDS);
        // SAFETY: `tags` has TIMER_IDS entries that live as long as the Mcu.
        unsafe { ffi::bs_timer(self.b, cycles.max(1), self.fire, self.tags.add(id).cast()) }
    }

    /// Fire timer `id` at absolute cycle `at` (at once if that has passed).
    pub fn schedule_at(&self, id: usize, at: u64) {
        self.schedule(id, at.saturating_sub(self.cycle()));
    }
}

struct Ctx<P> {
    periph: P,
    chip: Chip,
}

/// The CPU with the firmware loaded, and the board around it.
pub struct Mcu<P: Peripherals> {
    ctx: Box<Ctx<P>>,
    _tags: Box<[TimerTag]>,
    /// The awake-cycle counters, accumulated over every `run_until`.
    awake: ffi::BsAwake,
}

fn ctx_of<'a, P: Peripherals>(ctx: *mut c_void) -> &'a mut Ctx<P> {
    // SAFETY: `ctx` is the Box<Ctx<P>> of the Mcu that registered the hooks, and simavr calls
    // hooks only from inside `bs_run_until` (or `Mcu::with`), while no other reference to it
    // is in use.
    unsafe { &mut *ctx.cast::<Ctx<P>>() }
}

extern "C" fn spi_tramp<P: Peripherals>(ctx: *mut c_void, mosi: u8) -> u8 {
    let c = ctx_of::<P>(ctx);
    c.periph.spi_exchange(&c.chip, mosi)
}

extern "C" fn twi_tramp<P: Peripherals>(ctx: *mut c_void, cond: u8, addr: u8, data: u8) -> u32 {
    let c = ctx_of::<P>(ctx);
    match c.periph.twi_event(&c.chip, TwiEvent { cond, addr, data }) {
        TwiReply::None => 0,
        TwiReply::Ack => 0x100 | 1,
        TwiReply::Data(d) => 0x200 | d as u32,
    }
}

extern "C" fn uart_out_tramp<P: Peripherals>(ctx: *mut c_void, uart: u8, byte: u8) {
    let c = ctx_of::<P>(ctx);
    c.periph.uart_out(&c.chip, uart, byte)
}

extern "C" fn pin_tramp<P: Peripherals>(ctx: *mut c_void, id: u32, level: u32) {
    let c = ctx_of::<P>(ctx);
    c.periph.pin(&c.chip, id, level != 0)
}

extern "C" fn timer_tramp<P: Peripherals>(_avr: *mut ffi::Avr, when: u64, tag: *mut c_void) -> u64 {
    // SAFETY: `tag` is one of the Mcu's TimerTags (see Chip::schedule).
    let tag = unsafe { &*tag.cast::<TimerTag>() };
    let c = ctx_of::<P>(tag.ctx);
    c.periph.timer(&c.chip, tag.id, when).map_or(0, |next| next.max(when + 1))
}

impl<P: Peripherals> Mcu<P> {
    /// Load `elf` into a fresh ATmega2560 at 16 MHz, with `periph` around it.
    pub fn load(elf: &Path, periph: P) -> Result<Self, ChipError> {
        let bytes =
            std::fs::read(elf).map_err(|e| ChipError::Load(format!("{}: {e}", elf.display())))?;
        let img =
            elf::image(&bytes).map_err(|e| ChipError::Load(format!("{}: {e}", elf.display())))?;
        let mut ctx = Box::new(Ctx {
            periph,
            chip: Chip {
                b: std::ptr::null_mut(),
                tags: std::ptr::null_mut(),
                fire: timer_tramp::<P>,
            },
        });
        let ctx_ptr: *mut c_void = (&mut *ctx as *mut Ctx<P>).cast();
        let mut tags: Box<[TimerTag]> =
            (0..TIMER_IDS).map(|id| TimerTag { ctx: ctx_ptr, id }).collect();
        let hooks = ffi::BsHooks {
            ctx: ctx_ptr,
            spi_exchange: spi_tramp::<P>,
            twi_event: twi_tramp::<P>,
            uart_out: uart_out_tramp::<P>,
            pin: pin_tramp::<P>,
        };
        let mut err = [0 as c_char; 256];
        // SAFETY: valid buffers (the shim copies them); the hooks' ctx outlives the board (both are
        // owned by the returned Mcu, and simavr is never used after it is dropped).
        let b = unsafe {
            ffi::bs_open(
                img.flash.as_ptr(),
                img.flash.len() as u32,
                img.eeprom.as_ptr(),
                img.eeprom.len() as u32,
                CPU_HZ,
                &hooks,
                err.as_mut_ptr(),
                err.len(),
            )
        };
        if b.is_null() {
            // SAFETY: the shim wrote a NUL-terminated message.
            let msg = unsafe { std::ffi::CStr::from_ptr(err.as_ptr()) };
            return Err(ChipError::Load(msg.to_string_lossy().into_owned()));
        }
        ctx.chip.b = b;
        ctx.chip.tags = tags.as_mut_ptr();
        Ok(Self { ctx, _tags: tags, awake: ffi::BsAwake::default() })
    }

    /// Call `f` with the peripherals and the chip (between runs).
    pub fn with<R>(&mut self, f: impl FnOnce(&mut P, &Chip) -> R) -> R {
        let c = &mut *self.ctx;
        f(&mut c.periph, &c.chip)
    }

    pub fn periph(&self) -> &P {
        &self.ctx.periph
    }

    pub fn cycle(&self) -> u64 {
        self.ctx.chip.cycle()
    }

    /// Count the awake cycles per instruction from here on (see [`Mcu::profile`]).
    pub fn start_profile(&mut self) -> Result<(), ChipError> {
        // SAFETY: `b` is the live board.
        match unsafe { ffi::bs_profile_start(self.ctx.chip.b) } {
            0 => Ok(()),
            _ => Err(ChipError::Load("no memory for the profile".into())),
        }
    }

    /// Awake cycles spent at each flash word address (byte address / 2) since
    /// [`Mcu::start_profile`]; empty when not profiling.
    pub fn profile(&self) -> Vec<u32> {
        let mut out = vec![0u32; FLASH_BYTES / 2];
        // SAFETY: `b` is live; `out` holds `out.len()` counters.
        let n =
            unsafe { ffi::bs_profile_read(self.ctx.chip.b, out.as_mut_ptr(), out.len() as u32) };
        out.truncate(n as usize);
        out
    }

    /// The call graph since [`Mcu::start_profile`]: its edges, and the calls not counted
    /// because the edge table was full.
    pub fn call_graph(&self) -> (Vec<ffi::BsEdge>, u32) {
        const MAX_EDGES: usize = 16_384;
        let mut out = vec![ffi::BsEdge::default(); MAX_EDGES];
        let mut lost = 0u32;
        // SAFETY: `b` is live; `out` holds `MAX_EDGES` edges.
        let n = unsafe {
            ffi::bs_profile_edges(self.ctx.chip.b, out.as_mut_ptr(), MAX_EDGES as u32, &mut lost)
        };
        out.truncate(n as usize);
        (out, lost)
    }

    /// Whether the awake runs that end from here on may become the traced longest run
    /// (when profiling; see [`Mcu::longest_run`]).
    pub fn trace_select(&mut self, on: bool) {
        // SAFETY: `b` is live.
        unsafe { ffi::bs_trace_select(self.ctx.chip.b, on.into()) };
    }

    /// The longest awake run selected by [`Mcu::trace_select`]: its start cycle, length, and
    /// the shallow calls that returned in it, in order, and how many more did not fit.
    pub fn longest_run(&self) -> (u64, u64, Vec<ffi::BsTrace>, u32) {
        const MAX_CALLS: usize = 65_536;
        let mut out = vec![ffi::BsTrace::default(); MAX_CALLS];
        let (mut start, mut span, mut lost) = (0u64, 0u64, 0u32);
        // SAFETY: `b` is live; `out` holds `MAX_CALLS` entries.
        let n = unsafe {
            ffi::bs_trace_read(
                self.ctx.chip.b,
                out.as_mut_ptr(),
                MAX_CALLS as u32,
                &mut start,
                &mut span,
                &mut lost,
            )
        };
        out.truncate(n as usize);
        (start, span, out, lost)
    }

    /// Run the firmware up to cycle `target`.
    pub fn run_until(&mut self, target: u64) -> Result<(), ChipError> {
        let b = self.ctx.chip.b;
        // SAFETY: `b` is live; the callbacks reach the peripherals through the raw ctx
        // pointer while this function holds no reference into `self.ctx`.
        let st = unsafe { ffi::bs_run_until(b, target) };
        let mut a = ffi::BsAwake::default();
        // SAFETY: as above.
        unsafe { ffi::bs_take_awake(b, &mut a) };
        self.awake.awake_cycles += a.awake_cycles;
        self.awake.spans += a.spans;
        self.awake.max_span = self.awake.max_span.max(a.max_span);
        match st {
            ffi::CPU_DONE | ffi::CPU_CRASHED => {
                Err(ChipError::Stopped { crashed: st == ffi::CPU_CRASHED, cycle: self.cycle() })
            }
            _ => Ok(()),
        }
    }

    /// The CPU's awake cycles, longest awake run and number of runs, since the last call.
    pub fn take_awake(&mut self) -> ffi::BsAwake {
        std::mem::take(&mut self.awake)
    }

    /// The EEPROM's contents.
    pub fn eeprom(&mut self) -> Vec<u8> {
        let mut buf = vec![0xFFu8; EEPROM_BYTES];
        // SAFETY: buffer of the EEPROM's size.
        unsafe { ffi::bs_eeprom(self.ctx.chip.b, buf.as_mut_ptr(), buf.len() as u32, 0) };
        buf
    }

    /// Replace the EEPROM's contents (before the firmware runs: a board with this EEPROM).
    pub fn set_eeprom(&mut self, image: &[u8]) {
        let mut buf = image[..image.len().min(EEPROM_BYTES)].to_vec();
        // SAFETY: as above; simavr copies the bytes.
        unsafe { ffi::bs_eeprom(self.ctx.chip.b, buf.as_mut_ptr(), buf.len() as u32, 1) };
    }

    /// The CPU's state (`true` while it sleeps).
    pub fn sleeping(&self) -> bool {
        // SAFETY: `b` is live. simavr's cpu_Sleeping is 3.
        unsafe { ffi::bs_state(self.ctx.chip.b) == 3 }
    }
}
