//! The task scheduler (thesis app. A): fast (100 Hz), outer (50 Hz; on the board in three
//! pieces, the estimate, the control and the fixed-wing blend, one fast period apart), medium
//! (10 Hz) and slow (1 Hz) tasks on the core's clock, rates from SCHED_*_HZ. Like
//! quinn-proto's timers: a fixed table of deadlines; the next wake-up is the minimum.
//!
//! Each task keeps a fixed cadence (deadline += period); a task that fell more than one period
//! behind (a stalled shell) skips the steps it missed instead of running a burst of catch-up
//! steps, and keeps its phase: the tasks' staggering (`Scheduler::new`) survives a stall such
//! as the boot's parameter load.

use crate::params::{ParamId as P, Params};
use crate::types::time::Micros;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Task {
    Fast = 0,
    Outer = 1,
    Medium = 2,
    Slow = 3,
    /// The outer task's second piece (mode logic, position control, fixed-wing guidance), at
    /// the outer rate.
    OuterControl = 4,
    /// The outer task's third piece: the fixed-wing guidance blended with the hover loops
    /// (`Vehicle::outer_blend`; nothing in hover), at the outer rate.
    OuterBlend = 5,
}

pub const TASKS: [Task; 6] =
    [Task::Fast, Task::Outer, Task::Medium, Task::Slow, Task::OuterControl, Task::OuterBlend];

/// The tasks after the fast one, in the order a step runs them.
const AFTER_FAST: [Task; 5] =
    [Task::Outer, Task::OuterControl, Task::OuterBlend, Task::Medium, Task::Slow];

/// Whether the outer task's pieces get steps of their own, apart from the fast task's:
/// on the ATmega2560, where a step of the fast task (about 4 ms) and the whole outer task
/// (about 5.5 ms) was over the 8 ms worst-step budget (firmware/README.md, "Where the CPU
/// goes"), and the fixed-wing control half (4.8 ms in a transition) did not fit after a
/// transition's fast step either. On the host all of it takes microseconds, and the
/// in-process scenarios were tuned with the pieces in the fast task's step: split there, the
/// transition-back scenario's wing angle of attack went 0.12 deg past its 13 deg bound on one
/// seed.
pub const SPLIT_STEPS: bool = cfg!(target_arch = "avr");

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scheduler {
    next: [Micros; 6],
    period_us: [u64; 6],
    /// Since when the board's loop has held the ground side's update (`Autopilot::update_ground`).
    ground_held: Option<Micros>,
    /// No piece has started since the last fast step: a piece held past [`MAX_HOLD_US`] may
    /// start without room now, and only now (see [`may_start`](Self::may_start)).
    first_after_fast: bool,
}

fn period_us(hz: f32) -> u64 {
    (1.0e6 / hz) as u64
}

impl Scheduler {
    /// The tasks as the build runs them: on the ATmega2560 each outer piece in a step of its
    /// own ([`SPLIT_STEPS`]), on the host as before.
    pub fn new(p: &Params, now: Micros) -> Self {
        Self::with_steps(p, now, SPLIT_STEPS)
    }

    /// Tasks start staggered: medium one fast period after `now`, slow three, so that with
    /// the default rates neither shares a step with the outer task (they run in a fast step).
    /// With `split`, the outer task's estimate piece starts half a fast period after the fast
    /// task, its control piece one fast period after that and its blend one more, so that at
    /// the board's outer rate (10 Hz) none shares a step with another task; without, all
    /// three run in the fast task's step, in that order.
    pub fn with_steps(p: &Params, now: Micros, split: bool) -> Self {
        let mut s = Scheduler {
            next: [now; 6],
            period_us: [0; 6],
            ground_held: None,
            first_after_fast: false,
        };
        s.refresh(p);
        let fast = s.period_us[Task::Fast as usize];
        if split {
            s.next[Task::Outer as usize] = now.plus_us(fast / 2);
            s.next[Task::OuterControl as usize] = now.plus_us(fast + fast / 2);
            s.next[Task::OuterBlend as usize] = now.plus_us(2 * fast + fast / 2);
        }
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
            period_us(p.get(P::SCHED_OUTER_HZ)),
            period_us(p.get(P::SCHED_OUTER_HZ)),
        ];
    }

    pub fn period_us(&self, t: Task) -> u64 {
        self.period_us[t as usize]
    }

    /// The tasks other than the fast one that are due at `now` (bit `1 << task as u8`), each
    /// deadline advanced, in the order outer, outer control, outer blend, medium, slow. One
    /// out-of-line call: `take_due` inlined at four callers was about 1.5 KB of the AVR's
    /// flash, and out of line a call each cost 170 cycles there.
    #[inline(never)]
    pub fn take_due_after_fast(&mut self, now: Micros) -> u8 {
        let mut due = 0;
        for t in AFTER_FAST {
            if self.take_due(t, now) {
                due |= 1 << t as u8;
            }
        }
        due
    }

    /// If `t` is due at `now`, advance its deadline and return true.
    pub fn take_due(&mut self, t: Task, now: Micros) -> bool {
        let i = t as usize;
        if now < self.next[i] {
            if t == Task::Fast {
                // A pass of the board's loop without the fast step: a held piece waits for
                // the next one, where the most room is.
                self.first_after_fast = false;
            }
            return false;
        }
        let period = self.period_us[i].max(1);
        let mut next = self.next[i].plus_us(period);
        // Additions, not a division: a 64-bit divider is 2.7 KB of the AVR's flash, and a
        // stall is a few periods.
        while next <= now {
            next = next.plus_us(period);
        }
        self.next[i] = next;
        if t == Task::Fast {
            self.first_after_fast = true;
        }
        true
    }

    /// The earliest deadline.
    pub fn poll_at(&self) -> Micros {
        self.next.iter().copied().min().unwrap_or(Micros::ZERO)
    }

    /// Task `t`'s next deadline (it is due from then on).
    pub fn next_at(&self, t: Task) -> Micros {
        self.next[t as usize]
    }

    /// Microseconds from `now` to the fast task's next deadline (0 once it is due).
    pub fn room_us(&self, now: Micros) -> u64 {
        self.next[Task::Fast as usize].0.saturating_sub(now.0)
    }

    /// Whether work expected to take `cost_us` may start at `now` on the board's loop: it ends
    /// [`ROOM_MARGIN_US`] before the fast task's next deadline.
    pub fn fits(&self, now: Micros, cost_us: u32) -> bool {
        self.room_us(now) >= u64::from(cost_us) + ROOM_MARGIN_US
    }

    /// Whether work due at `due` and expected to take `cost_us` may start at `now`: it fits, or
    /// it has been held [`MAX_HOLD_US`] and nothing has started since the fast step. A held
    /// piece so starts where the most room is, right after a fast step, and one a period:
    /// started without room behind another piece, it made the longest steps (in the VTOL
    /// survey's back transition the telemetry snapshot, held 50 ms, after the outer control
    /// half: 9.1 ms). The caller that starts the work says so ([`started`](Self::started)).
    pub fn may_start(&self, due: Micros, now: Micros, cost_us: u32) -> bool {
        self.fits(now, cost_us) || (self.held_past_limit(due, now) && held_too_long())
    }

    fn held_past_limit(&self, due: Micros, now: Micros) -> bool {
        self.first_after_fast && now.0 >= due.0 + MAX_HOLD_US
    }

    /// A piece of deferrable work starts at this pass (after [`may_start`](Self::may_start)).
    pub fn started(&mut self) {
        self.first_after_fast = false;
    }

    /// Whether the ground side's update may run at `now` ([`may_start`](Self::may_start), held
    /// since the first call that found no room); a true answer ends the hold.
    pub fn ground_may_start(&mut self, now: Micros, cost_us: u32) -> bool {
        let since = *self.ground_held.get_or_insert(now);
        let go = self.may_start(since, now, cost_us);
        if go {
            self.ground_held = None;
            self.started();
        }
        go
    }

    /// When the board's loop should next wake for work expected to take `cost_us` that is due
    /// at `due` (a task's deadline, a stream's due time): then (or `now`, if that is later) if
    /// the work fits there, else the fast deadline, after whose step the most room is left
    /// (or the end of its hold, if that comes first in a period where nothing has started
    /// since the fast step).
    pub fn wake_for(&self, due: Micros, now: Micros, cost_us: u32) -> Micros {
        let at = due.max(now);
        if self.fits(at, cost_us) {
            at
        } else {
            self.hold_ends_at()
        }
    }

    /// Where a piece that does not fit waits for: the fast deadline. A held piece starts
    /// without room only in the pass of a fast step ([`may_start`](Self::may_start)), never
    /// at the end of its hold later in a period: started there behind a frame, the telemetry
    /// snapshot made the VTOL survey's longest step (8.66 ms, in the back transition).
    fn hold_ends_at(&self) -> Micros {
        self.next[Task::Fast as usize]
    }
}

/// A piece of work starts without room after [`MAX_HOLD_US`]. Its own function, out of line and
/// cold, so that the board simulator's profile counts these starts (`firmware/profile.py
/// --tree held_too_long`).
#[cold]
#[inline(never)]
fn held_too_long() -> bool {
    core::hint::black_box(true)
}

/// The board's worst-step rule: deferrable work starts only if it is expected to end this long
/// before the next fast deadline. The budget's 20 % of the 10 ms period (so that a loop step,
/// which starts at a fast deadline, ends within 8 ms), plus 0.4 ms for the rest of the loop's
/// pass after the last piece (the checks of what is held, the next wake-up time, the sleep's
/// set-up: 0.3 ms in the profile) and 0.3 ms for the interrupts that fall into the work.
pub const ROOM_MARGIN_US: u64 = 2_700;

/// A task or telemetry snapshot held this long past its due time runs even without room, so
/// that a phase in which it never fits (a longer fast step) slows it instead of stopping it.
pub const MAX_HOLD_US: u64 = 50_000;

/// What each piece of deferrable work is expected to take on the ATmega2560, in microseconds:
/// the longest seen in the board simulator's profile of the hover-box flight
/// (`firmware/profile.py --seconds 80 --longest 4 -- --mission
/// ../gcs-scripts/missions/hover-box.plan`, interrupts inside included; firmware/README.md
/// "Where the CPU goes").
pub mod cost_us {
    /// `Vehicle::outer_estimate` with the mission step before it: 2.0-2.9 ms.
    pub const OUTER_ESTIMATE: u32 = 2_900;
    /// `Vehicle::outer_control`: 3.0-3.2 ms (position control 1.7-1.8).
    pub const OUTER_CONTROL: u32 = 3_200;
    /// `Vehicle::outer_blend` after the fixed-wing guidance (the VTOL survey's profile:
    /// firmware/README.md "The VTOL survey's budgets").
    pub const OUTER_BLEND: u32 = 2_500;
    /// The medium task with the battery reports and the fence check: 1.0 ms (the task itself
    /// 0.63, the fence check 0.15).
    pub const MEDIUM: u32 = 1_000;
    /// The slow task: the rates re-read (five divisions) and the slow checks.
    pub const SLOW: u32 = 700;
    /// The ground side's update with the telemetry snapshot: 1.9-2.2 ms.
    pub const SNAPSHOT: u32 = 2_200;
    /// The ground side's update without a snapshot: texts taken from the vehicle, mission
    /// progress, transfer timeouts (0.4 ms when the disarm's texts come).
    pub const GROUND: u32 = 400;
    /// One telemetry frame rendered: 0.35-0.9 ms.
    pub const FRAME: u32 = 900;
    /// A barometer sample: the MS5611 compensation 0.36 ms, then the height (`pow`, 0.32) and
    /// its fusion (`fuse_down` 0.39, a covariance prediction 0.38).
    pub const BARO: u32 = 1_500;
    /// An analog reading (airspeed and power module) scaled and handed to the core: 0.37 ms.
    pub const ANALOG: u32 = 400;
    /// A compass reading: the TWI transfer 0.24 ms, the heading (a rotation, `atan2`) and its
    /// checks.
    pub const MAG: u32 = 1_200;
    /// A GPS fix's horizontal fusion (a covariance prediction, two gains, the attitude
    /// filter's turn reference): 2.0-2.1 ms in the VTOL survey's profile.
    pub const GPS: u32 = 2_300;
    /// Its down velocity's fusion, apart (`Autopilot::fuse_gps_vertical`): a covariance
    /// prediction (0.38 ms) and a gain (0.29).
    pub const GPS_VERTICAL: u32 = 900;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_piece_held_past_its_limit_starts_only_first_after_a_fast_step() {
        let p = Params::defaults();
        let mut s = Scheduler::new(&p, Micros(0));
        // Just after a fast step at 100 ms, with 9 ms of room: a piece that needs more than
        // that (9 ms + the margin) does not fit; held since 40 ms it is past its limit.
        let fast_at = Micros(100_000);
        while s.next_at(Task::Fast) <= fast_at {
            s.take_due(Task::Fast, fast_at);
        }
        let now = Micros(101_000);
        let (held_since, big) = (Micros(40_000), 9_000);
        assert!(!s.fits(now, big));
        assert!(s.may_start(held_since, now, big), "first after the fast step");
        // The loop does not wake for a held piece before the next fast deadline: a later pass
        // of this period (one without the fast step) may not start it.
        assert_eq!(s.wake_for(held_since, now, big), s.next_at(Task::Fast));
        let mut later = s;
        assert!(!later.take_due(Task::Fast, now.plus_us(2_000)));
        assert!(
            !later.may_start(held_since, now.plus_us(2_000), big),
            "a pass without the fast step"
        );
        // Once a piece has started in this period, a second held one waits for the next fast
        // step, and the loop sleeps until then.
        s.started();
        assert!(!s.may_start(held_since, now, big));
        assert_eq!(s.wake_for(held_since, now, big), s.next_at(Task::Fast));
        // Work that fits starts as before.
        assert!(s.may_start(held_since, now, 1_000));
        // The next fast step opens the slot again.
        let next = s.next_at(Task::Fast);
        s.take_due(Task::Fast, next);
        assert!(s.may_start(held_since, next.plus_us(3_000), big));
        // Not yet past its limit: held.
        assert!(!s.may_start(Micros(next.0 - 10_000), next.plus_us(3_000), big));
    }

    #[test]
    fn rates_follow_parameters_and_keep_cadence() {
        let p = Params::defaults();
        let mut s = Scheduler::new(&p, Micros(0));
        let mut counts = [0u32; 6];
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
        assert_eq!(counts, [200, 100, 20, 2, 100, 100]);
        assert!(s.poll_at().0 >= 2_000_000);
        // Unsplit (the host): neither the medium nor the slow task runs in a step with the
        // outer task, and both outer halves run in one step.
        let mut s = Scheduler::with_steps(&p, Micros(0), false);
        let mut t = Micros(0);
        while t.0 < 2_000_000 {
            let outer = s.take_due(Task::Outer, t);
            assert_eq!(s.take_due(Task::OuterControl, t), outer, "at {t:?}");
            assert_eq!(s.take_due(Task::OuterBlend, t), outer, "at {t:?}");
            let slower = s.take_due(Task::Medium, t) | s.take_due(Task::Slow, t);
            assert!(!(outer && slower), "outer and medium/slow together at {t:?}");
            s.take_due(Task::Fast, t);
            t = t.plus_us(10_000);
        }
        // Split (the board, its outer rate): no other task runs in a step with a piece of the
        // outer task (polled at each deadline, every half fast period), and each piece follows
        // the one before one fast period later.
        let mut board = Params::defaults();
        board.set(P::SCHED_OUTER_HZ, 10.0).unwrap();
        let mut s = Scheduler::with_steps(&board, Micros(0), true);
        let mut t = Micros(0);
        let mut outer_steps = 0;
        let (mut last_estimate, mut last_control) = (None, None);
        while t.0 < 2_000_000 {
            let estimate = s.take_due(Task::Outer, t);
            let control = s.take_due(Task::OuterControl, t);
            let blend = s.take_due(Task::OuterBlend, t);
            let others =
                s.take_due(Task::Fast, t) | s.take_due(Task::Medium, t) | s.take_due(Task::Slow, t);
            let pieces = u8::from(estimate) + u8::from(control) + u8::from(blend);
            assert!(!(pieces > 0 && others), "an outer piece and another task at {t:?}");
            assert!(pieces <= 1, "two outer pieces at {t:?}");
            if estimate {
                last_estimate = Some(t);
            }
            if control {
                assert_eq!(last_estimate.map(|e| t.0 - e.0), Some(10_000), "at {t:?}");
                last_control = Some(t);
            }
            if blend {
                assert_eq!(last_control.map(|c| t.0 - c.0), Some(10_000), "at {t:?}");
            }
            outer_steps += u32::from(estimate);
            t = t.plus_us(5_000);
        }
        assert_eq!(outer_steps, 20);
        // A stalled shell: one run, no burst, and each task on its own phase afterwards.
        let stall = Micros(3_003_000);
        assert!(s.take_due(Task::Fast, stall));
        assert!(!s.take_due(Task::Fast, stall));
        for task in AFTER_FAST {
            assert!(s.take_due(task, stall), "{task:?}");
        }
        assert_eq!(s.poll_at(), Micros(3_005_000), "the outer half's phase");
        assert!(s.take_due(Task::Outer, Micros(3_005_000)));
        assert_eq!(s.poll_at(), Micros(3_010_000), "the fast task's phase");
    }
}
