//! What a servo or ESC sees on one PWM output: the width of each high pulse, timed from the
//! pin's edges (whatever drives the pin: a timer's compare output or the port register).

/// Without a rising edge for this long the output is dead (an ESC then stops its motor;
/// ESCs of the period time out after 0.1-1 s).
pub const SIGNAL_LOST_US: u64 = 100_000;

#[derive(Clone, Copy, Debug, Default)]
pub struct PulseCapture {
    level: bool,
    rise_cycle: Option<u64>,
    /// Last complete pulse: width (cycles) and the cycle it started.
    last: Option<(u64, u64)>,
    /// Period between the last two rising edges, cycles.
    pub period_cycles: Option<u64>,
    pub pulses: u64,
}

impl PulseCapture {
    pub fn edge(&mut self, cycle: u64, level: bool) {
        if level == self.level {
            return;
        }
        self.level = level;
        if level {
            if let Some(prev) = self.rise_cycle {
                self.period_cycles = Some(cycle - prev);
            }
            self.rise_cycle = Some(cycle);
        } else if let Some(r) = self.rise_cycle {
            self.last = Some((cycle - r, r));
            self.pulses += 1;
        }
    }

    /// Width of the last pulse in microseconds, if one started within [`SIGNAL_LOST_US`].
    pub fn width_us(&self, now_cycle: u64, cycles_per_us: u64) -> Option<f64> {
        let (w, start) = self.last?;
        let recent = now_cycle.saturating_sub(start) <= SIGNAL_LOST_US * cycles_per_us;
        // A pin held high for longer than a frame is no servo signal either.
        let stuck_high = self.level
            && self.rise_cycle.is_some_and(|r| now_cycle - r > SIGNAL_LOST_US * cycles_per_us);
        (recent && !stuck_high).then_some(w as f64 / cycles_per_us as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_and_loss() {
        let mut p = PulseCapture::default();
        assert_eq!(p.width_us(0, 16), None);
        p.edge(1_000, true);
        p.edge(1_000 + 1500 * 16, false);
        p.edge(1_000 + 20_000 * 16, true);
        p.edge(1_000 + 21_100 * 16, false);
        assert_eq!(p.width_us(1_000 + 22_000 * 16, 16), Some(1100.0));
        assert_eq!(p.period_cycles, Some(20_000 * 16));
        assert_eq!(p.width_us(1_000 + 20_000 * 16 + 100_001 * 16, 16), None, "no pulse for 100 ms");
        p.edge(5_000_000, true);
        assert_eq!(p.width_us(5_000_000 + 200_000 * 16, 16), None, "stuck high");
    }
}
