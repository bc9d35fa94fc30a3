//! The calls the main loop makes into the core, each kept out of line.
//!
//! Inlined into one caller, the temporaries of receiving, of the tasks and of rendering a frame
//! each got their own stack slots in one big frame (1082 B measured for the loop body); out of
//! line, only the deepest one counts. Each takes at most 18 bytes of arguments: see
//! size-report.py on the compiler's stack-argument bug.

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

/// The tasks that are due.
#[inline(never)]
pub fn tasks(core: &mut Core, now: Micros) {
    core.update(now);
}

/// When the core next needs `update` (never before `now`). Replies queued for the UART are
/// not a reason to wake: they go out as the transmit ring frees ([`crate::link`]), and the
/// fast loop's 10 ms steps keep the 64-byte ring (11 ms of line time) from running dry.
#[inline]
pub fn next_deadline(core: &Core, now: Micros) -> Micros {
    core.update_at(now)
}

/// The next frame for the UART into `buf`, or `None`.
#[inline(never)]
pub fn next_frame(core: &mut Core, buf: &mut [u8]) -> Option<usize> {
    core.poll_link_bytes(LINK, buf)
}
