//! The calls the main loop makes into the core, each kept out of line.
//!
//! Inlined into one caller, the temporaries of receiving, of the tasks and of rendering a frame
//! each got their own stack slots in one big frame (1082 B measured for the loop body); out of
//! line, only the deepest one counts. Each takes at most 18 bytes of arguments: see
//! size-report.py on the compiler's stack-argument bug.

use crate::clock;
use crate::eeprom::Eeprom;
use crate::link::LINK;
use core::mem::MaybeUninit;
use core::ptr::addr_of_mut;
use pacflyer_autopilot::autopilot::Autopilot;
use pacflyer_autopilot::time::Micros;

/// The core as the board runs it.
pub type Core = Autopilot<Eeprom>;

/// The core lives in `.bss`, not in `main`'s frame, so its 2.5 KB show in the size report.
static mut CORE: MaybeUninit<Core> = MaybeUninit::uninit();

/// Build the core (parameters and mission from `storage`) in its static. Call once.
///
/// # Safety
/// Only one call, and no other reference to the core may exist.
#[inline(never)]
pub unsafe fn start(storage: Eeprom, now: Micros) -> &'static mut Core {
    // SAFETY: single call (caller's contract); the static is written once before use. Built
    // in place: `Autopilot::new` would first build the whole core on the stack.
    unsafe {
        let slot = addr_of_mut!(CORE).cast::<Core>();
        Autopilot::init_in_place(slot, storage, now);
        &mut *slot
    }
}

/// Bytes received on the UART.
#[inline(never)]
pub fn receive(core: &mut Core, now: Micros, bytes: &[u8]) {
    core.handle_link_bytes(now, LINK, bytes);
}

/// All the tasks that are due, in one call (bench.py's loop, which steps a fixed clock).
#[inline(never)]
pub fn tasks(core: &mut Core, now: Micros) {
    core.update(now);
}

/// The fast task if it is due; whether it ran.
#[inline(never)]
pub fn fast(core: &mut Core, now: Micros) -> bool {
    core.update_fast(now)
}

/// The tasks after the fast one and the ground side's update, each piece only if it fits
/// before the next fast deadline (`Autopilot::update_fast`), each with the clock read anew.
#[inline(never)]
pub fn rest(core: &mut Core) {
    while core.update_task(clock::now()) {}
}

/// The ground side's update (the telemetry snapshot only if it fits).
#[inline(never)]
pub fn ground(core: &mut Core) {
    core.update_ground(clock::now());
}

/// When the loop should wake next: the next fast deadline, or a deadline before it whose work
/// fits there (`Autopilot::update_pieces_at`). Replies queued for the UART are not a reason to
/// wake: they go out as the transmit ring frees ([`crate::link`]), and the fast loop's 10 ms
/// steps keep the 64-byte ring (11 ms of line time) from running dry.
#[inline(never)]
pub fn wake_at(core: &Core, now: Micros) -> Micros {
    core.update_pieces_at(now)
}

/// The next frame for the UART into `buf`, or `None` (also when rendering one would not fit
/// before the next fast deadline: it then waits for the next pass with room).
#[inline(never)]
pub fn next_frame(core: &mut Core, buf: &mut [u8]) -> Option<usize> {
    if !core.fits(clock::now(), pacflyer_autopilot::scheduler::cost_us::FRAME) {
        return None;
    }
    core.poll_link_bytes(LINK, buf)
}
