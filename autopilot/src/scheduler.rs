//! The task scheduler (thesis app. A): fast (100 Hz), outer (50 Hz), medium (10 Hz) and slow
//! (1 Hz) tasks on the core's clock, rates from SCHED_*_HZ. Like quinn-proto's timers: a fixed
//! table of deadlines; the next wake-up is the minimum.
//!
//! Each task keeps a fixed cadence (deadline += period); a task that fell more than one period
//! behind (a stalled shell) restarts from `now` instead of running a burst of catch-up steps.

use crate::params::{ParamId as P, Params};
use crate::types::time::Micros;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Task {
    Fast = 0,
    Outer = 1,
    Medium = 2,
    Slow = 3,
}

pub const TASKS: [Task; 4] = [Task::Fast, Task::Outer, Task::Medium, Task::Slow];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scheduler {
    next: [Micros; 4],
    period_us: [u64; 4],
}

fn period_us(hz: f32) -> u64 {
    (1.0e6 / hz) as u64
}

impl Scheduler {
    /// Tasks start staggered: fast at `now`, outer half a fast period later, medium one fast
    /// period later, slow three, so that with the default rates the outer task never shares a
    /// step with another task (medium and slow run in a fast step, which is short). On the
    /// ATmega2560 a step running the fast and the outer task together was 9-10 ms, over the
    /// worst-step budget of 8 ms (firmware/README.md, "Where the CPU goes"); apart, each fits
    /// in the half period and the loop sleeps between them.
    pub fn new(p: &Params, now: Micros) -> Self {
        let mut s = Scheduler { next: [now; 4], period_us: [0; 4] };
        s.refresh(p);
        let fast = s.period_us[Task::Fast as usize];
        s.next[Task::Outer as usize] = now.plus_us(fast / 2);
        s.next[Task::Medium as usize] = now.plus_us(fast);
        s.next[Task::Slow as usize] = now.plus_us(3 * fast);
        s
    }

    /// Re-read the rates (after a parameter change).
    pub fn refresh(&mut self, p: &Params) {
        self.period_us = [
            period_us(p.get(P::SCHED_FAST_HZ)),
            period_us(p.get(P::SCHED_OUTER_HZ)),
            period_us(p.get(P::SCHED_MED_HZ)),
            period_us(p.get(P::SCHED_SLOW_HZ)),
        ];
    }

    pub fn period_us(&self, t: Task) -> u64 {
        self.period_us[t as usize]
    }

    /// If `t` is due at `now`, advance its deadline and return true.
    pub fn take_due(&mut self, t: Task, now: Micros) -> bool {
        let i = t as usize;
        if now < self.next[i] {
            return false;
        }
        let next = self.next[i].plus_us(self.period_us[i]);
        self.next[i] = if next <= now { now.plus_us(self.period_us[i]) } else { next };
        true
    }

    /// The earliest deadline.
    pub fn poll_at(&self) -> Micros {
        self.next.iter().copied().min().unwrap_or(Micros::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_follow_parameters_and_keep_cadence() {
        let p = Params::defaults();
        let mut s = Scheduler::new(&p, Micros(0));
        let mut counts = [0u32; 4];
        let mut t = Micros(0);
        // Poll every 2.5 ms for 2 s (as the harness does).
        while t.0 < 2_000_000 {
            for task in TASKS {
                if s.take_due(task, t) {
                    counts[task as usize] += 1;
                }
            }
            t = t.plus_us(2_500);
        }
        assert_eq!(counts, [200, 100, 20, 2]);
        assert!(s.poll_at().0 >= 2_000_000);
        // Staggered: no other task runs in a step with the outer task (polled at each
        // deadline, every half fast period).
        let mut s = Scheduler::new(&p, Micros(0));
        let mut t = Micros(0);
        let mut outer_steps = 0;
        while t.0 < 2_000_000 {
            let outer = s.take_due(Task::Outer, t);
            let others =
                s.take_due(Task::Fast, t) | s.take_due(Task::Medium, t) | s.take_due(Task::Slow, t);
            assert!(!(outer && others), "the outer task and another together at {t:?}");
            outer_steps += u32::from(outer);
            t = t.plus_us(5_000);
        }
        assert_eq!(outer_steps, 100);
        // A stalled shell: one run, no burst.
        assert!(s.take_due(Task::Fast, Micros(3_000_000)));
        assert!(!s.take_due(Task::Fast, Micros(3_000_000)));
    }
}
