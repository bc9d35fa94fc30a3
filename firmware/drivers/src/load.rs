//! CPU load from idle time: the main loop sleeps when nothing is due, and the time from going
//! to sleep to the interrupt that woke it is idle; everything else (the loop and every
//! interrupt handler) is load.

/// Idle time summed over a window, in timer ticks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadMeter {
    window_start: u64,
    idle: u32,
}

impl LoadMeter {
    pub const fn new(now_ticks: u64) -> Self {
        LoadMeter { window_start: now_ticks, idle: 0 }
    }

    pub fn add_idle(&mut self, ticks: u32) {
        self.idle = self.idle.saturating_add(ticks);
    }

    /// Once `window` ticks have passed: the load of that window in 0.1 % (SYS_STATUS `load`),
    /// and a new window starts.
    pub fn poll(&mut self, now_ticks: u64, window: u32) -> Option<u16> {
        let elapsed = now_ticks.saturating_sub(self.window_start);
        if elapsed < u64::from(window) {
            return None;
        }
        let elapsed = elapsed.min(u64::from(u32::MAX)) as u32;
        let busy = elapsed.saturating_sub(self.idle);
        // busy / elapsed x 1000 without a 64-bit division: both fit in u32, scale by shifting.
        let shift = 32 - elapsed.leading_zeros().min(32);
        let shift = shift.saturating_sub(20);
        let permille = ((busy >> shift) * 1000) / (elapsed >> shift).max(1);
        self.window_start = now_ticks;
        self.idle = 0;
        Some(permille.min(1000) as u16)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_is_the_busy_share_of_the_window() {
        let mut m = LoadMeter::new(1000);
        m.add_idle(1_500_000);
        assert_eq!(m.poll(1000 + 1_999_999, 2_000_000), None);
        assert_eq!(m.poll(1000 + 2_000_000, 2_000_000), Some(250));
        // The next window starts empty: never idle = 100 %.
        assert_eq!(m.poll(1000 + 4_000_000, 2_000_000), Some(1000));
    }

    #[test]
    fn idle_longer_than_the_window_reads_zero() {
        let mut m = LoadMeter::new(0);
        m.add_idle(3_000_000);
        assert_eq!(m.poll(2_000_000, 2_000_000), Some(0));
    }
}
