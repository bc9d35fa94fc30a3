//! Battery monitor and low-battery failsafe, as ArduPilot's `AP_BattMonitor` (analog voltage
//! and current): consumed charge and energy by integrating the current, remaining percent from
//! BATT_CAPACITY, low / critical levels from voltage (held for BATT_LOW_TIMER) or consumed
//! charge, a latched failsafe level that only rises, and the battery's pre-arm check.
//!
//! The monitor counts as present once a sample has arrived (the in-process harness and a board
//! without a power module feed none), unhealthy when samples stop for [`TIMEOUT_US`].
//! Failsafes trigger only while armed, as in `AP_BattMonitor::check_failsafes`; what a new
//! level does is decided in `crate::failsafe::battery`.

use crate::params::{ParamId as P, Params};
use crate::types::sensors::{BatterySample, BATTERY_MAX_CELLS};
use crate::types::time::Micros;

/// No sample for this long: unhealthy (ArduPilot `AP_BATT_MONITOR_TIMEOUT`, 5000 ms).
pub const TIMEOUT_US: u64 = 5_000_000;

/// Failsafe levels in ArduPilot's order (they only rise).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    #[default]
    None,
    Low,
    Critical,
}

/// What the ground side reports (SYS_STATUS, BATTERY_STATUS).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BatteryReport {
    pub voltage_v: f32,
    /// A, `None` without a current sensor.
    pub current_a: Option<f32>,
    pub consumed_mah: f32,
    pub consumed_wh: f32,
    /// 0..100 from BATT_CAPACITY and the consumed charge; `None` without current or capacity.
    pub remaining_pct: Option<u8>,
    pub cells_mv: [u16; BATTERY_MAX_CELLS],
    pub healthy: bool,
    pub failsafe: Level,
}

/// Why the battery forbids arming (ArduPilot `AP_BattMonitor_Backend::arming_checks`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmBlock {
    Unhealthy,
    LowVoltage,
    Failsafe,
}

impl ArmBlock {
    pub const fn text(self) -> &'static str {
        match self {
            ArmBlock::Unhealthy => "PreArm: Battery 1 unhealthy",
            ArmBlock::LowVoltage => "PreArm: Battery 1 below minimum arming voltage",
            ArmBlock::Failsafe => "PreArm: Battery failsafe",
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct BatteryMonitor {
    /// Time of the last sample (`None`: never seen, no monitor).
    last_at: Option<Micros>,
    sample: BatterySample,
    consumed_mah: f32,
    consumed_wh: f32,
    /// When the voltage went below BATT_LOW_VOLT / BATT_CRT_VOLT (reset when above).
    low_since: Option<Micros>,
    crit_since: Option<Micros>,
    failsafe: Level,
}

/// Below a threshold that is switched on (> 0), with a real reading (> 0).
fn below(v: f32, threshold: f32) -> bool {
    threshold > 0.0 && v > 0.0 && v < threshold
}

impl BatteryMonitor {
    pub const fn new() -> Self {
        BatteryMonitor {
            last_at: None,
            sample: BatterySample {
                voltage_v: 0.0,
                current_a: None,
                cells_mv: [0; BATTERY_MAX_CELLS],
            },
            consumed_mah: 0.0,
            consumed_wh: 0.0,
            low_since: None,
            crit_since: None,
            failsafe: Level::None,
        }
    }

    /// A new sample: integrates the current since the last one (trapezoid; a gap longer
    /// than [`TIMEOUT_US`] counts as that long). Non-finite or negative readings are dropped.
    pub fn handle_sample(&mut self, now: Micros, s: &BatterySample) {
        let current_ok = s.current_a.is_none_or(|a| a.is_finite());
        if !(s.voltage_v.is_finite() && s.voltage_v >= 0.0 && current_ok) {
            return;
        }
        if let (Some(t0), Some(a1)) = (self.last_at, s.current_a) {
            let dt_s = now.0.saturating_sub(t0.0).min(TIMEOUT_US) as f32 * 1e-6;
            let a0 = self.sample.current_a.unwrap_or(a1);
            let amps = 0.5 * (a0 + a1);
            self.consumed_mah += amps * dt_s * (1000.0 / 3600.0);
            self.consumed_wh += amps * 0.5 * (self.sample.voltage_v + s.voltage_v) * dt_s / 3600.0;
        }
        self.sample = *s;
        self.last_at = Some(now);
    }

    pub fn present(&self) -> bool {
        self.last_at.is_some()
    }

    fn healthy(&self, now: Micros) -> bool {
        self.last_at.is_some_and(|t| now.0.saturating_sub(t.0) <= TIMEOUT_US)
    }

    /// `None` until the first sample.
    pub fn report(&self, now: Micros, p: &Params) -> Option<BatteryReport> {
        self.last_at?;
        let capacity = p.get(P::BATT_CAPACITY);
        let remaining_pct = match self.sample.current_a {
            Some(_) if capacity > 0.0 => {
                Some((100.0 * (1.0 - self.consumed_mah / capacity)).clamp(0.0, 100.0) as u8)
            }
            _ => None,
        };
        Some(BatteryReport {
            voltage_v: self.sample.voltage_v,
            current_a: self.sample.current_a,
            consumed_mah: self.consumed_mah,
            consumed_wh: self.consumed_wh,
            remaining_pct,
            cells_mv: self.sample.cells_mv,
            healthy: self.healthy(now),
            failsafe: self.failsafe,
        })
    }

    /// The level the readings are at now (voltage held below its threshold for
    /// BATT_LOW_TIMER, or consumed charge past BATT_CAPACITY - BATT_*_MAH), updating the timers.
    fn level_now(&mut self, now: Micros, p: &Params) -> Level {
        let v = self.sample.voltage_v;
        let timer_us = (p.get(P::BATT_LOW_TIMER) * 1e6) as u64;
        let held = |since: &mut Option<Micros>, is_below: bool| {
            if !is_below {
                *since = None;
                return false;
            }
            let t0 = *since.get_or_insert(now);
            now.0.saturating_sub(t0.0) >= timer_us
        };
        let crit_v = held(&mut self.crit_since, below(v, p.get(P::BATT_CRT_VOLT)));
        let low_v = held(&mut self.low_since, below(v, p.get(P::BATT_LOW_VOLT)));
        let capacity = p.get(P::BATT_CAPACITY);
        let left_mah = capacity - self.consumed_mah;
        let mah_below = |reserve: f32| {
            self.sample.current_a.is_some() && capacity > 0.0 && reserve > 0.0 && left_mah < reserve
        };
        if crit_v || mah_below(p.get(P::BATT_CRT_MAH)) {
            Level::Critical
        } else if low_v || mah_below(p.get(P::BATT_LOW_MAH)) {
            Level::Low
        } else {
            Level::None
        }
    }

    /// The failsafe check (medium task): while armed and healthy, a level above the latched
    /// one is latched and returned (once); the caller announces it and applies
    /// `failsafe::battery::on_level`.
    pub fn update(&mut self, now: Micros, p: &Params, armed: bool) -> Option<Level> {
        if !self.healthy(now) {
            self.low_since = None;
            self.crit_since = None;
            return None;
        }
        let level = self.level_now(now, p);
        if !armed || level <= self.failsafe {
            return None;
        }
        self.failsafe = level;
        Some(level)
    }

    /// The battery's arming check: healthy, above max(BATT_ARM_VOLT, BATT_LOW_VOLT) (stricter
    /// than ArduPilot, which checks BATT_ARM_VOLT only: a pack already at the low level would
    /// trigger the failsafe right after take-off), no failsafe latched. No monitor: no check.
    pub fn arm_check(&self, now: Micros, p: &Params) -> Result<(), ArmBlock> {
        if self.last_at.is_none() {
            return Ok(());
        }
        if !self.healthy(now) {
            return Err(ArmBlock::Unhealthy);
        }
        if self.failsafe != Level::None {
            return Err(ArmBlock::Failsafe);
        }
        let min_v = p.get(P::BATT_ARM_VOLT).max(p.get(P::BATT_LOW_VOLT));
        if below(self.sample.voltage_v, min_v) {
            return Err(ArmBlock::LowVoltage);
        }
        Ok(())
    }

    /// The STATUSTEXT of a new failsafe level, ArduPilot's "Battery 1 is low 14.02V used
    /// 3012 mAh" (integers only: no float formatting in the core).
    pub fn failsafe_text(&self, level: Level) -> FailsafeText {
        FailsafeText {
            critical: level == Level::Critical,
            centivolts: (self.sample.voltage_v * 100.0 + 0.5) as u32,
            mah: (self.consumed_mah + 0.5) as u32,
        }
    }
}

/// See [`BatteryMonitor::failsafe_text`].
pub struct FailsafeText {
    critical: bool,
    centivolts: u32,
    mah: u32,
}

impl core::fmt::Display for FailsafeText {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let level = if self.critical { "critical" } else { "low" };
        let (v, cv) = (self.centivolts / 100, self.centivolts % 100);
        write!(f, "Battery 1 is {level} {v}.{}{}V used {} mAh", cv / 10, cv % 10, self.mah)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(v: f32, a: f32) -> BatterySample {
        BatterySample { voltage_v: v, current_a: Some(a), cells_mv: [0; BATTERY_MAX_CELLS] }
    }

    #[test]
    fn integrates_charge_and_energy() {
        let p = Params::defaults();
        let mut m = BatteryMonitor::new();
        assert!(m.report(Micros(0), &p).is_none());
        // 36 A for 100 s at 15 V, 10 Hz samples: 1000 mAh, 15 Wh.
        for i in 0..=1000u64 {
            m.handle_sample(Micros(i * 100_000), &sample(15.0, 36.0));
        }
        let r = m.report(Micros(100_000_000), &p).unwrap();
        assert!((r.consumed_mah - 1000.0).abs() < 0.5, "{}", r.consumed_mah);
        assert!((r.consumed_wh - 15.0).abs() < 0.01, "{}", r.consumed_wh);
        let cap = p.get(P::BATT_CAPACITY);
        assert_eq!(r.remaining_pct, Some((100.0 * (1.0 - r.consumed_mah / cap)) as u8));
        assert!(r.healthy);
        assert!(!m.report(Micros(106_000_000), &p).unwrap().healthy, "stale after 5 s");
        // NaN is dropped, not integrated.
        m.handle_sample(Micros(100_100_000), &sample(f32::NAN, 36.0));
        assert_eq!(m.report(Micros(100_100_000), &p).unwrap().voltage_v, 15.0);
    }

    #[test]
    fn low_then_critical_after_the_timer_only_when_armed() {
        let p = Params::defaults();
        let low = p.get(P::BATT_LOW_VOLT);
        let crit = p.get(P::BATT_CRT_VOLT);
        let timer_us = (p.get(P::BATT_LOW_TIMER) * 1e6) as u64;
        let mut m = BatteryMonitor::new();
        let mut t = 0u64;
        let feed = |m: &mut BatteryMonitor, t: &mut u64, v: f32, dur_us: u64, armed: bool| {
            let mut got = None;
            let end = *t + dur_us;
            while *t < end {
                m.handle_sample(Micros(*t), &sample(v, 10.0));
                got = got.or(m.update(Micros(*t), &p, armed));
                *t += 100_000;
            }
            got
        };
        // Disarmed: never triggers, whatever the voltage.
        assert_eq!(feed(&mut m, &mut t, crit - 1.0, 2 * timer_us, false), None);
        // The timers run disarmed too; a good reading resets them.
        assert_eq!(feed(&mut m, &mut t, low + 1.0, 1_000_000, false), None);
        // A dip shorter than the timer does nothing.
        assert_eq!(feed(&mut m, &mut t, low - 0.1, timer_us / 2, true), None);
        assert_eq!(feed(&mut m, &mut t, low + 1.0, 1_000_000, true), None);
        assert!(m.arm_check(Micros(t), &p).is_ok());
        assert_eq!(feed(&mut m, &mut t, low - 0.1, timer_us + 500_000, true), Some(Level::Low));
        assert_eq!(m.arm_check(Micros(t), &p), Err(ArmBlock::Failsafe));
        // Latched: back above the threshold it stays low, and does not fire again.
        assert_eq!(feed(&mut m, &mut t, low + 1.0, 1_000_000, true), None);
        assert_eq!(
            feed(&mut m, &mut t, crit - 0.1, timer_us + 500_000, true),
            Some(Level::Critical)
        );
        assert_eq!(m.report(Micros(t), &p).unwrap().failsafe, Level::Critical);
        let text = m.failsafe_text(Level::Critical).to_string();
        assert!(text.starts_with("Battery 1 is critical ") && text.ends_with(" mAh"), "{text}");
    }

    #[test]
    fn arming_checks_and_text_format() {
        let p = Params::defaults();
        let mut m = BatteryMonitor::new();
        assert!(m.arm_check(Micros(0), &p).is_ok(), "no monitor, no check");
        m.handle_sample(Micros(0), &sample(p.get(P::BATT_LOW_VOLT) - 0.01, 0.5));
        assert_eq!(m.arm_check(Micros(0), &p), Err(ArmBlock::LowVoltage));
        m.handle_sample(Micros(100_000), &sample(16.8, 0.5));
        assert!(m.arm_check(Micros(100_000), &p).is_ok());
        assert_eq!(m.arm_check(Micros(100_000 + TIMEOUT_US + 1), &p), Err(ArmBlock::Unhealthy));
        let t = FailsafeText { critical: false, centivolts: 1402, mah: 3012 };
        assert_eq!(t.to_string(), "Battery 1 is low 14.02V used 3012 mAh");
        let t = FailsafeText { critical: false, centivolts: 1405, mah: 0 };
        assert_eq!(t.to_string(), "Battery 1 is low 14.05V used 0 mAh");
        for b in [ArmBlock::Unhealthy, ArmBlock::LowVoltage, ArmBlock::Failsafe] {
            assert!(b.text().len() <= 50);
        }
    }

    #[test]
    fn capacity_reserve_triggers_without_the_timer() {
        let mut p = Params::defaults();
        let cap = p.get(P::BATT_CAPACITY);
        p.set(P::BATT_LOW_MAH, cap - 10.0).unwrap();
        let mut m = BatteryMonitor::new();
        // 36 A: 10 mAh per second.
        let mut fired = None;
        for i in 0..30u64 {
            m.handle_sample(Micros(i * 100_000), &sample(16.0, 36.0));
            fired = fired.or(m.update(Micros(i * 100_000), &p, true).map(|l| (i, l)));
        }
        let (i, level) = fired.expect("capacity failsafe");
        assert_eq!(level, Level::Low);
        assert!((10..=12).contains(&i), "after about 1 s: sample {i}");
    }
}
