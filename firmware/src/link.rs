//! USART0 as the core's MAVLink link 0: received bytes go to the core, frames the core wants
//! to send go to the UART's transmit ring as room appears.
//!
//! The core serializes one whole frame at a time (up to 265 bytes, more than the 128-byte
//! ring), so the frame waits here and is copied out piecewise; the next frame is requested
//! only when this one is queued completely. The core therefore never produces faster than the
//! line drains, and a slow line delays streams instead of dropping bytes.

use crate::usart0;
use pacflyer_autopilot::mavlink::MIN_SERIALIZE_BUF;

/// The core's link number for USART0.
pub const LINK: u8 = 0;

pub struct UartLink {
    frame: [u8; MIN_SERIALIZE_BUF],
    len: usize,
    sent: usize,
}

impl UartLink {
    pub const fn new() -> Self {
        UartLink { frame: [0; MIN_SERIALIZE_BUF], len: 0, sent: 0 }
    }

    /// Move received bytes to `deliver` in chunks (the RX ring is drained, so bytes arriving
    /// meanwhile wait for the next call).
    pub fn receive(&mut self, mut deliver: impl FnMut(&[u8])) {
        let mut chunk = [0u8; 32];
        loop {
            let n = usart0::read(&mut chunk);
            if n == 0 {
                break;
            }
            deliver(&chunk[..n]);
        }
    }

    /// Queue pending frame bytes; when the frame is out, ask `next` for another (it writes a
    /// frame into the buffer and returns its length, or `None` when nothing is due).
    pub fn transmit(&mut self, mut next: impl FnMut(&mut [u8]) -> Option<usize>) {
        loop {
            if self.sent < self.len {
                self.sent += usart0::write(&self.frame[self.sent..self.len]);
                if self.sent < self.len {
                    return; // the ring is full: continue next time
                }
            }
            match next(&mut self.frame) {
                Some(n) if n > 0 => {
                    self.len = n.min(self.frame.len());
                    self.sent = 0;
                }
                _ => {
                    self.len = 0;
                    self.sent = 0;
                    return;
                }
            }
        }
    }
}

impl Default for UartLink {
    fn default() -> Self {
        Self::new()
    }
}
