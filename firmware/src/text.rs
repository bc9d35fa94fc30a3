//! Minimal text output for reports (benchmark, self-test) on USART0, without `core::fmt`.

use crate::usart0;

/// Write `s` then `value` in decimal.
pub fn put_u32(s: &str, value: u32) {
    usart0::write_all(s.as_bytes());
    let mut digits = [0u8; 10];
    let mut i = digits.len();
    let mut v = value;
    loop {
        i -= 1;
        digits[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    usart0::write_all(&digits[i..]);
}

pub fn put(s: &str) {
    usart0::write_all(s.as_bytes());
}
