//! Busy waits for the set-up of the sensors at boot (before the main loop runs).

use crate::clock;
use pacflyer_autopilot::time::Micros;

/// Wait `ms` milliseconds (the clock must be running: interrupts enabled).
pub fn ms(ms: u16) {
    let end = clock::now().0 + u64::from(ms) * 1000;
    while clock::now() < Micros(end) {}
}
