//! Pre-arm checks and the arming errors. Each failing check has a fixed STATUSTEXT
//! ("PreArm: ..."), as ArduPilot reports them.

use crate::battery::ArmBlock;

/// Bit set of failing pre-arm checks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PreArmFailures(pub u16);

impl PreArmFailures {
    pub const GYRO: u16 = 1 << 0;
    pub const ACCEL: u16 = 1 << 1;
    pub const AHRS: u16 = 1 << 2;
    pub const BARO: u16 = 1 << 3;
    pub const COMPASS: u16 = 1 << 4;
    pub const GPS: u16 = 1 << 5;
    pub const POSITION: u16 = 1 << 6;
    pub const THROTTLE: u16 = 1 << 7;
    pub const MODE: u16 = 1 << 8;
    pub const RC_FAILSAFE: u16 = 1 << 9;
    /// The battery monitor's check (`BatteryMonitor::arm_check`).
    pub const BATTERY_UNHEALTHY: u16 = 1 << 10;
    pub const BATTERY_LOW: u16 = 1 << 11;
    pub const BATTERY_FAILSAFE: u16 = 1 << 12;

    const TEXTS: [(u16, &'static str); 13] = [
        (Self::GYRO, "PreArm: Gyros not healthy"),
        (Self::ACCEL, "PreArm: Accels not healthy"),
        (Self::AHRS, "PreArm: AHRS not converged"),
        (Self::BARO, "PreArm: Baro not healthy"),
        (Self::COMPASS, "PreArm: Compass not healthy"),
        (Self::GPS, "PreArm: GPS no 3D fix"),
        (Self::POSITION, "PreArm: Position estimate not ready"),
        (Self::THROTTLE, "PreArm: Throttle not low"),
        (Self::MODE, "PreArm: Mode not armable"),
        (Self::RC_FAILSAFE, "PreArm: RC failsafe"),
        (Self::BATTERY_UNHEALTHY, ArmBlock::Unhealthy.text()),
        (Self::BATTERY_LOW, ArmBlock::LowVoltage.text()),
        (Self::BATTERY_FAILSAFE, ArmBlock::Failsafe.text()),
    ];

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    pub fn has(self, bit: u16) -> bool {
        self.0 & bit != 0
    }

    /// The STATUSTEXT of each failing check, in a fixed order.
    pub fn texts(self) -> impl Iterator<Item = &'static str> {
        Self::TEXTS.iter().filter(move |(b, _)| self.0 & b != 0).map(|(_, t)| *t)
    }
}

/// Why arming or disarming was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmError {
    /// One or more pre-arm checks failed (use `force` to override).
    PreArm(PreArmFailures),
    /// Disarming in flight needs `force`.
    Flying,
}

impl core::fmt::Display for ArmError {
    /// "PreArm: Gyros not healthy, Throttle not low" (one prefix, every failing check).
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ArmError::PreArm(fails) => {
                let mut first = true;
                for t in fails.texts() {
                    if first {
                        f.write_str(t)?;
                        first = false;
                    } else {
                        f.write_str(", ")?;
                        f.write_str(&t["PreArm: ".len()..])?;
                    }
                }
                if first {
                    f.write_str("PreArm: checks failed")?;
                }
                Ok(())
            }
            ArmError::Flying => f.write_str("Disarm refused: flying (force to override)"),
        }
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn display_lists_every_failure_with_one_prefix() {
        let e = ArmError::PreArm(PreArmFailures(PreArmFailures::GYRO | PreArmFailures::THROTTLE));
        assert_eq!(e.to_string(), "PreArm: Gyros not healthy, Throttle not low");
        for (_, t) in PreArmFailures::TEXTS {
            assert!(t.starts_with("PreArm: ") && t.len() <= 50);
        }
    }
}
