//! Texts for the ground station (STATUSTEXT): a small bounded queue of static strings, so the
//! core never formats text (no float formatting on the AVR) and never allocates.

use crate::mavlink::consts::severity;

/// A text's severity, numbered as MAVLink's `MAV_SEVERITY` (one table: `mavlink::consts`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub enum Severity {
    Emergency = severity::EMERGENCY,
    Alert = severity::ALERT,
    Critical = severity::CRITICAL,
    Error = severity::ERROR,
    Warning = severity::WARNING,
    Notice = severity::NOTICE,
    Info = severity::INFO,
    Debug = severity::DEBUG,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VehicleEvent {
    pub severity: Severity,
    /// At most 50 characters (one STATUSTEXT).
    pub text: &'static str,
}

/// Queue depth: enough for a burst (mode change + pre-arm failures); 5 bytes each on AVR.
pub const EVENT_QUEUE_LEN: usize = 8;

/// FIFO; when full the oldest event is dropped (the newest says most about "now").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventQueue {
    buf: [Option<VehicleEvent>; EVENT_QUEUE_LEN],
    head: u8,
    len: u8,
}

impl Default for EventQueue {
    fn default() -> Self {
        Self::new()
    }
}

impl EventQueue {
    pub const fn new() -> Self {
        EventQueue { buf: [None; EVENT_QUEUE_LEN], head: 0, len: 0 }
    }

    pub fn push(&mut self, severity: Severity, text: &'static str) {
        let ev = VehicleEvent { severity, text };
        let n = EVENT_QUEUE_LEN as u8;
        if self.len == n {
            self.head = (self.head + 1) % n;
            self.len -= 1;
        }
        let tail = (self.head + self.len) % n;
        self.buf[tail as usize] = Some(ev);
        self.len += 1;
    }

    pub fn pop(&mut self) -> Option<VehicleEvent> {
        if self.len == 0 {
            return None;
        }
        let ev = self.buf[self.head as usize].take();
        self.head = (self.head + 1) % EVENT_QUEUE_LEN as u8;
        self.len -= 1;
        ev
    }

    pub fn len(&self) -> usize {
        self.len as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fifo_drops_oldest_when_full() {
        let mut q = EventQueue::new();
        const T: [&str; 10] = ["0", "1", "2", "3", "4", "5", "6", "7", "8", "9"];
        for t in T {
            q.push(Severity::Info, t);
        }
        assert_eq!(q.len(), EVENT_QUEUE_LEN);
        assert_eq!(q.pop().unwrap().text, "2");
        let mut last = "";
        while let Some(e) = q.pop() {
            last = e.text;
        }
        assert_eq!(last, "9");
        assert!(q.is_empty());
    }
}
