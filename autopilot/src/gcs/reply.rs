//! Answers waiting to be sent on one link, as small values rendered to frames only when the
//! shell polls (a queued PARAM_VALUE is 4 bytes, not a 37-byte frame).

/// The sender of a request: replies are addressed back to it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Peer {
    pub system_id: u8,
    pub component_id: u8,
}

/// One queued answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reply {
    CommandAck {
        to: Peer,
        command: u16,
        result: u8,
    },
    ParamValue {
        index: u16,
    },
    MissionAck {
        to: Peer,
        result: u8,
        mission_type: u8,
    },
    MissionCount {
        to: Peer,
        count: u16,
        mission_type: u8,
    },
    /// `int`: MISSION_ITEM_INT, else the legacy MISSION_ITEM.
    MissionItem {
        to: Peer,
        seq: u16,
        int: bool,
        mission_type: u8,
    },
    MissionRequest {
        to: Peer,
        seq: u16,
        int: bool,
        mission_type: u8,
    },
    MissionCurrent,
    MissionItemReached {
        seq: u16,
    },
    /// COMMAND_LONG ACCELCAL_VEHICLE_POS to the ground (the six-position calibration).
    #[cfg(feature = "accel_cal6")]
    AccelcalPos {
        pos: u32,
    },
    MessageInterval {
        message_id: u16,
        interval_us: i32,
    },
    AutopilotVersion,
    /// A one-shot of a stream message (REQUEST_MESSAGE).
    Stream(super::streams::Stream),
    /// The answer to LOG_REQUEST_LIST of a build without onboard logs (the board): the one
    /// LOG_ENTRY (id 0, num_logs 0) that means none.
    #[cfg(not(feature = "logs"))]
    NoLogs,
}

/// Queue depth per link (assumed: a ground station's start-up burst, e.g. MAVSDK's dozen
/// SET_MESSAGE_INTERVAL + REQUEST_MESSAGE, each answered by an ACK and a message, before the
/// shell polls; 8 on the AVR, where the UART is polled every loop). A flood beyond it is
/// dropped and counted, never grows memory.
pub const REPLY_QUEUE_LEN: usize = if cfg!(feature = "std") { 48 } else { 8 };

/// A bounded FIFO of replies.
pub struct ReplyQueue {
    items: [Option<Reply>; REPLY_QUEUE_LEN],
    head: u8,
    len: u8,
    /// Replies dropped because the queue was full.
    pub dropped: u16,
}

impl Default for ReplyQueue {
    fn default() -> Self {
        Self::new()
    }
}

impl ReplyQueue {
    pub const fn new() -> Self {
        ReplyQueue { items: [None; REPLY_QUEUE_LEN], head: 0, len: 0, dropped: 0 }
    }

    /// Queues `r`; when full, `r` is dropped (the ground station retries requests it sees
    /// unanswered) and counted.
    pub fn push(&mut self, r: Reply) {
        if self.len as usize == REPLY_QUEUE_LEN {
            self.dropped = self.dropped.saturating_add(1);
            return;
        }
        let tail = (self.head as usize + self.len as usize) % REPLY_QUEUE_LEN;
        self.items[tail] = Some(r);
        self.len += 1;
    }

    pub fn pop(&mut self) -> Option<Reply> {
        if self.len == 0 {
            return None;
        }
        let r = self.items[self.head as usize].take();
        self.head = ((self.head as usize + 1) % REPLY_QUEUE_LEN) as u8;
        self.len -= 1;
        r
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn len(&self) -> usize {
        self.len as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_fifo() {
        let mut q = ReplyQueue::new();
        let n = REPLY_QUEUE_LEN as u16 + 12;
        for i in 0..n {
            q.push(Reply::ParamValue { index: i });
        }
        assert_eq!(q.len(), REPLY_QUEUE_LEN);
        assert_eq!(q.dropped, 12);
        assert_eq!(q.pop(), Some(Reply::ParamValue { index: 0 }));
        q.push(Reply::ParamValue { index: 99 });
        let mut last = None;
        while let Some(r) = q.pop() {
            last = Some(r);
        }
        assert_eq!(last, Some(Reply::ParamValue { index: 99 }));
        assert!(q.is_empty());
    }
}
