//! Minimal text output for reports (benchmark, self-test) on USART0, without `core::fmt`.

use crate::usart0;
use pacflyer_autopilot::flash::Decimal;

/// Write `s` then `value` in decimal.
pub fn put_u32(s: &str, value: u32) {
    usart0::write_all(s.as_bytes());
    let (digits, at) = Decimal(value).digits();
    usart0::write_all(&digits[at..]);
}

pub fn put(s: &str) {
    usart0::write_all(s.as_bytes());
}

/// End a self-test program: `PASS`, or `FAIL` and the reason, flushed out of the UART before
/// the board halts (the simulator's test reads the line, then sees the sleep with interrupts
/// off and stops).
pub fn verdict(ok: bool, why: &str) -> ! {
    if ok {
        put("PASS\n");
    } else {
        put("FAIL ");
        put(why);
        put("\n");
    }
    usart0::flush();
    crate::halt()
}
