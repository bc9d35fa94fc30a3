//! Pre-arm checks and the arming errors. Each failing check has a fixed STATUSTEXT
//! ("PreArm: ..."), as ArduPilot reports them.

use crate::battery::ArmBlock;
use crate::flash::{FlashStr, FlashTable};
use crate::flash_str;
use crate::texts;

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
    /// A stick channel's RCn_MIN/TRIM/MAX are not in order (ARMING_CHECK bit 64, RC).
    pub const RC_CALIBRATION: u16 = 1 << 13;
    /// Outside an enabled fence (`crate::fence`), or its horizontal fences without position.
    pub const FENCE_OUTSIDE: u16 = 1 << 14;
    pub const FENCE_NO_POSITION: u16 = 1 << 15;

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    pub fn has(self, bit: u16) -> bool {
        self.0 & bit != 0
    }

    /// The STATUSTEXT of each failing check, in a fixed order.
    pub fn texts(self) -> impl Iterator<Item = FlashStr> {
        PREARM_TEXTS.iter().filter(move |(b, _)| self.0 & b != 0).map(|(_, t)| t)
    }
}

/// Each check's bit and text, in flash on the AVR (ArduPilot's words where it has the check).
#[cfg_attr(target_arch = "avr", link_section = ".progmem.data")]
static PREARM_TEXTS: FlashTable<(u16, FlashStr), 16> = FlashTable::new([
    (PreArmFailures::GYRO, flash_str!("PreArm: Gyros not healthy")),
    (PreArmFailures::ACCEL, flash_str!("PreArm: Accels not healthy")),
    (PreArmFailures::AHRS, flash_str!("PreArm: AHRS not converged")),
    (PreArmFailures::BARO, flash_str!("PreArm: Baro not healthy")),
    (PreArmFailures::COMPASS, flash_str!("PreArm: Compass not healthy")),
    (PreArmFailures::GPS, flash_str!("PreArm: GPS no 3D fix")),
    (PreArmFailures::POSITION, flash_str!("PreArm: Position estimate not ready")),
    (PreArmFailures::THROTTLE, flash_str!("PreArm: Throttle not low")),
    (PreArmFailures::MODE, flash_str!("PreArm: Mode not armable")),
    (PreArmFailures::RC_FAILSAFE, flash_str!("PreArm: RC failsafe")),
    (PreArmFailures::BATTERY_UNHEALTHY, ArmBlock::Unhealthy.text()),
    (PreArmFailures::BATTERY_LOW, ArmBlock::LowVoltage.text()),
    (PreArmFailures::BATTERY_FAILSAFE, ArmBlock::Failsafe.text()),
    (
        PreArmFailures::RC_CALIBRATION,
        flash_str!("PreArm: RC not calibrated (RCn_MIN < TRIM < MAX)"),
    ),
    (PreArmFailures::FENCE_OUTSIDE, flash_str!("PreArm: Fence: vehicle outside fence")),
    (PreArmFailures::FENCE_NO_POSITION, flash_str!("PreArm: Fence requires position")),
]);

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
                        t.fmt(f)?;
                        first = false;
                    } else {
                        texts::LIST_SEPARATOR.fmt(f)?;
                        t.skip(texts::PREARM.len()).fmt(f)?;
                    }
                }
                if first {
                    texts::PREARM_CHECKS_FAILED.fmt(f)?;
                }
                Ok(())
            }
            ArmError::Flying => texts::DISARM_REFUSED_FLYING.fmt(f),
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
        assert_eq!(ArmError::PreArm(PreArmFailures(0)).to_string(), "PreArm: checks failed");
        assert_eq!(ArmError::Flying.to_string(), "Disarm refused: flying (force to override)");
    }

    #[test]
    fn every_check_has_its_text() {
        let want = [
            "PreArm: Gyros not healthy",
            "PreArm: Accels not healthy",
            "PreArm: AHRS not converged",
            "PreArm: Baro not healthy",
            "PreArm: Compass not healthy",
            "PreArm: GPS no 3D fix",
            "PreArm: Position estimate not ready",
            "PreArm: Throttle not low",
            "PreArm: Mode not armable",
            "PreArm: RC failsafe",
            "PreArm: Battery 1 unhealthy",
            "PreArm: Battery 1 below minimum arming voltage",
            "PreArm: Battery failsafe",
            "PreArm: RC not calibrated (RCn_MIN < TRIM < MAX)",
            "PreArm: Fence: vehicle outside fence",
            "PreArm: Fence requires position",
        ];
        assert_eq!(PREARM_TEXTS.len(), want.len());
        for (i, want) in want.into_iter().enumerate() {
            let got: Vec<String> = PreArmFailures(1 << i).texts().map(|t| t.to_string()).collect();
            assert_eq!(got, [want]);
            assert!(want.starts_with("PreArm: ") && want.len() <= 50);
        }
        let all = PreArmFailures(((1u32 << want.len()) - 1) as u16).texts().count();
        assert_eq!(all, want.len());
    }
}
