//! Loop statistics: how the control loop keeps time, logged every few seconds so a run (and
//! the bad-input tests) can show that ground traffic does not disturb it.

use std::time::{Duration, Instant};

#[derive(Clone, Debug)]
pub struct LoopStats {
    since_wall: Instant,
    since_sim_us: u64,
    steps: u64,
    rtt_sum_us: u64,
    rtt_max_us: u64,
    late_max_us: u64,
    late_sum_us: u64,
    /// Realtime mode: steps that were more than the catch-up limit behind the wall clock.
    pub overruns: u64,
    link_events: u64,
    link_bytes: u64,
    /// Link events left for the next step because the per-step budget was spent.
    deferred: u64,
}

/// One interval's numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StatsReport {
    pub wall_s: f64,
    pub sim_s: f64,
    /// Simulated seconds per wall second.
    pub speed: f64,
    pub steps_per_s: f64,
    pub rtt_avg_us: f64,
    pub rtt_max_us: u64,
    /// Realtime mode: how late steps ran against their wall-clock deadline.
    pub late_avg_us: f64,
    pub late_max_us: u64,
    pub overruns: u64,
    pub link_msgs_per_s: f64,
    pub link_bytes_per_s: f64,
    pub deferred: u64,
}

impl LoopStats {
    pub fn new(sim_us: u64) -> Self {
        Self {
            since_wall: Instant::now(),
            since_sim_us: sim_us,
            steps: 0,
            rtt_sum_us: 0,
            rtt_max_us: 0,
            late_max_us: 0,
            late_sum_us: 0,
            overruns: 0,
            link_events: 0,
            link_bytes: 0,
            deferred: 0,
        }
    }

    /// One plant round trip (actuators sent -> sensors received).
    pub fn step(&mut self, rtt: Duration) {
        let us = rtt.as_micros() as u64;
        self.steps += 1;
        self.rtt_sum_us += us;
        self.rtt_max_us = self.rtt_max_us.max(us);
    }

    /// Realtime mode: a step ran `late` after its deadline (zero if on time).
    pub fn lateness(&mut self, late: Duration) {
        let us = late.as_micros() as u64;
        self.late_sum_us += us;
        self.late_max_us = self.late_max_us.max(us);
    }

    pub fn link_event(&mut self, bytes: usize) {
        self.link_events += 1;
        self.link_bytes += bytes as u64;
    }

    pub fn deferred(&mut self) {
        self.deferred += 1;
    }

    pub fn wall_elapsed(&self) -> Duration {
        self.since_wall.elapsed()
    }

    /// The numbers since the last report; starts a new interval at `sim_us`.
    pub fn report(&mut self, sim_us: u64) -> StatsReport {
        let wall_s = self.since_wall.elapsed().as_secs_f64().max(1e-9);
        let sim_s = sim_us.saturating_sub(self.since_sim_us) as f64 * 1e-6;
        let steps = self.steps.max(1) as f64;
        let r = StatsReport {
            wall_s,
            sim_s,
            speed: sim_s / wall_s,
            steps_per_s: self.steps as f64 / wall_s,
            rtt_avg_us: self.rtt_sum_us as f64 / steps,
            rtt_max_us: self.rtt_max_us,
            late_avg_us: self.late_sum_us as f64 / steps,
            late_max_us: self.late_max_us,
            overruns: self.overruns,
            link_msgs_per_s: self.link_events as f64 / wall_s,
            link_bytes_per_s: self.link_bytes as f64 / wall_s,
            deferred: self.deferred,
        };
        *self = Self::new(sim_us);
        r
    }
}

impl std::fmt::Display for StatsReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "speed={:.2} sim_s={:.2} wall_s={:.2} steps_per_s={:.0} rtt_avg_us={:.0} rtt_max_us={} \
             late_avg_us={:.0} late_max_us={} overruns={} link_in_per_s={:.0} link_bytes_per_s={:.0} deferred={}",
            self.speed,
            self.sim_s,
            self.wall_s,
            self.steps_per_s,
            self.rtt_avg_us,
            self.rtt_max_us,
            self.late_avg_us,
            self.late_max_us,
            self.overruns,
            self.link_msgs_per_s,
            self.link_bytes_per_s,
            self.deferred
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_computes_rates_and_resets() {
        let mut s = LoopStats::new(1_000_000);
        s.step(Duration::from_micros(100));
        s.step(Duration::from_micros(300));
        s.lateness(Duration::from_micros(50));
        s.link_event(40);
        std::thread::sleep(Duration::from_millis(20));
        let r = s.report(1_020_000);
        assert!((r.sim_s - 0.02).abs() < 1e-9);
        assert!(r.speed > 0.0 && r.speed < 1.1, "{r}");
        assert_eq!(r.rtt_max_us, 300);
        assert!((r.rtt_avg_us - 200.0).abs() < 1e-9);
        assert_eq!(r.late_max_us, 50);
        let r2 = s.report(1_020_000);
        assert_eq!(r2.rtt_max_us, 0);
        assert_eq!(r2.sim_s, 0.0);
        assert!(format!("{r}").starts_with("speed="));
    }
}
