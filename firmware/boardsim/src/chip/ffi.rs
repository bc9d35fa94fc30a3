//! Declarations of `csrc/shim.c` (the only C the board simulator has).

use std::ffi::{c_char, c_int, c_void};

/// simavr's `avr_t`, opaque here.
#[repr(C)]
pub struct Avr {
    _private: [u8; 0],
}

/// `bs_board` of the shim, opaque here.
#[repr(C)]
pub struct BsBoard {
    _private: [u8; 0],
}

pub type TimerFn = extern "C" fn(avr: *mut Avr, when: u64, param: *mut c_void) -> u64;

#[repr(C)]
pub struct BsHooks {
    pub ctx: *mut c_void,
    pub spi_exchange: extern "C" fn(ctx: *mut c_void, mosi: u8) -> u8,
    pub twi_event: extern "C" fn(ctx: *mut c_void, msg: u8, addr: u8, data: u8) -> u32,
    pub uart_out: extern "C" fn(ctx: *mut c_void, uart: u8, byte: u8),
    pub pin: extern "C" fn(ctx: *mut c_void, id: u32, level: u32),
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BsAwake {
    pub awake_cycles: u64,
    pub max_span: u64,
    pub spans: u64,
}

/// One call-graph edge of the profile: awake cycles in `callee` (inclusive) called from
/// `caller` (byte addresses of the functions' entries; 0: the bottom of the stack).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BsEdge {
    pub caller: u32,
    pub callee: u32,
    pub cycles: u64,
    pub calls: u64,
}

/// One call that returned inside the longest traced awake run (`bs_trace` in shim.c).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BsTrace {
    /// Cycles from the run's start to the return.
    pub end_offset: u32,
    /// Depth on the shadow call stack (0: called from the stack bottom).
    pub depth: u32,
    pub func: u32,
    /// Awake cycles in the call, with what it called.
    pub cycles: u32,
}

/// simavr's CPU states (`sim_avr.h`).
pub const CPU_DONE: c_int = 6;
pub const CPU_CRASHED: c_int = 7;

extern "C" {
    pub fn bs_open(
        flash: *const u8,
        flash_len: u32,
        eeprom: *const u8,
        ee_len: u32,
        freq_hz: u32,
        hooks: *const BsHooks,
        err: *mut c_char,
        errlen: usize,
    ) -> *mut BsBoard;
    pub fn bs_cycle(b: *mut BsBoard) -> u64;
    pub fn bs_state(b: *mut BsBoard) -> c_int;
    pub fn bs_watch_pin(b: *mut BsBoard, port: c_char, pin: u8, id: u32) -> c_int;
    pub fn bs_watch_output(
        b: *mut BsBoard,
        port: c_char,
        pin: u8,
        timer: c_char,
        comp: u8,
        tccra: u16,
        com_shift: u8,
        id: u32,
    ) -> c_int;
    pub fn bs_drive_pin(b: *mut BsBoard, port: c_char, pin: u8, level: u32) -> c_int;
    pub fn bs_uart_push(b: *mut BsBoard, uart: u8, bytes: *const u8, n: c_int) -> c_int;
    pub fn bs_uart_ubrr(b: *mut BsBoard, uart: u8, u2x: *mut c_int) -> u32;
    pub fn bs_adc_in(b: *mut BsBoard, channel: u8, millivolts: u32);
    pub fn bs_eeprom(b: *mut BsBoard, buf: *mut u8, len: u32, write: c_int) -> c_int;
    pub fn bs_run_until(b: *mut BsBoard, target: u64) -> c_int;
    pub fn bs_take_awake(b: *mut BsBoard, out: *mut BsAwake);
    pub fn bs_profile_start(b: *mut BsBoard) -> c_int;
    pub fn bs_profile_read(b: *mut BsBoard, out: *mut u32, n: u32) -> u32;
    pub fn bs_profile_edges(b: *mut BsBoard, out: *mut BsEdge, n: u32, lost: *mut u32) -> u32;
    pub fn bs_trace_select(b: *mut BsBoard, on: c_int);
    pub fn bs_trace_read(
        b: *mut BsBoard,
        out: *mut BsTrace,
        n: u32,
        start: *mut u64,
        span: *mut u64,
        lost: *mut u32,
    ) -> u32;
    pub fn bs_timer(b: *mut BsBoard, cycles: u64, f: TimerFn, param: *mut c_void);
}
