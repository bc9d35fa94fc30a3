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
