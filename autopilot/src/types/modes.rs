//! Flight modes, numbered as ArduPlane numbers them (the HEARTBEAT `custom_mode`), so every
//! ground station that knows ArduPlane shows the right names.

use crate::flash::{FlashStr, FlashTable};
use crate::flash_str;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum FlightMode {
    /// Sticks straight to the surfaces (cruise) / rotors (thesis §4.2.1 Manual).
    Manual = 0,
    /// A gentle circle at a third of ROLL_LIMIT_DEG holding the height it was entered at;
    /// needs no position (ArduPlane CIRCLE, its failsafe circle).
    Circle = 1,
    /// The sticks on the surfaces, the levelling of the cruise attitude controller added and
    /// faded out as the stick moves out (ArduPlane STABILIZE's direct stick mixing): centred
    /// sticks fly wings level, full stick is full surface; no bank or pitch limit.
    Stabilize = 2,
    /// Body rates from the sticks (ACRO_ROLL_RATE, ACRO_PITCH_RATE at full stick); with a
    /// stick centred the attitude of its release is held (ArduPlane ACRO with ACRO_LOCKING).
    /// No VTOL help, as MANUAL (ArduPlane QuadPlane).
    Acro = 4,
    /// Fly-by-wire A: the sticks set roll and pitch within ROLL_LIMIT_DEG / PTCH_LIM_*, the
    /// pilot sets the throttle (the thesis's Stabilize law).
    Fbwa = 5,
    /// Fly-by-wire B: roll as FBWA; the pitch stick a climb or sink rate up to
    /// FBWB_CLIMB_RATE, the height held with it centred; the throttle stick the airspeed
    /// between AIRSPEED_MIN and AIRSPEED_MAX (ArduPlane with an airspeed sensor).
    Fbwb = 6,
    /// As FBWB, and with the roll stick centred the ground course it had when the stick was
    /// released is held (ArduPlane CRUISE's heading lock).
    Cruise = 7,
    /// Fly the stored mission.
    Auto = 10,
    /// Return to launch (thesis: also the RC-loss action).
    Rtl = 11,
    /// Circle the point where the mode was entered at WP_LOITER_RAD, at the height it had
    /// then, on the wing (ArduPlane LOITER; from hover the forward transition comes first).
    Loiter = 12,
    /// Vertical climb to TKOFF_ALT, forward transition, then loiter on the wing TKOFF_DIST
    /// ahead at TKOFF_ALT (a QuadPlane's VTOL take-off, autopilot/README.md "TAKEOFF").
    Takeoff = 13,
    /// Go to and hold a commanded point (MAVLink takeoff/reposition).
    Guided = 15,
    /// Hover, pilot controls attitude and throttle.
    QStabilize = 17,
    /// Hover, altitude held, pilot controls attitude.
    QHover = 18,
    /// Hover, position and altitude held.
    QLoiter = 19,
    /// Vertical descent, touchdown detection, disarm.
    QLand = 20,
    /// VTOL return to launch.
    QRtl = 21,
    /// Hover, body rates from the sticks (full stick: Q_A_RATE_R_MAX, Q_A_RATE_P_MAX,
    /// Q_A_RATE_Y_MAX), the attitude held where a centred stick leaves it, the pilot's
    /// throttle (ArduPlane QACRO; its Q_ACRO_*_RATE would be clipped to those limits).
    QAcro = 23,
    /// Motor off, circling in the lift found while soaring, the circle moved onto the
    /// thermal's core (flight/soaring.rs; ArduPlane THERMAL, entered by the soaring logic).
    Thermal = 24,
}

impl FlightMode {
    pub const ALL: [FlightMode; 19] = [
        FlightMode::Manual,
        FlightMode::Circle,
        FlightMode::Stabilize,
        FlightMode::Acro,
        FlightMode::Fbwa,
        FlightMode::Fbwb,
        FlightMode::Cruise,
        FlightMode::Auto,
        FlightMode::Rtl,
        FlightMode::Loiter,
        FlightMode::Takeoff,
        FlightMode::Guided,
        FlightMode::QStabilize,
        FlightMode::QHover,
        FlightMode::QLoiter,
        FlightMode::QLand,
        FlightMode::QRtl,
        FlightMode::QAcro,
        FlightMode::Thermal,
    ];

    /// The ArduPlane mode number (HEARTBEAT `custom_mode`).
    pub const fn number(self) -> u32 {
        self as u32
    }

    /// Mode from an ArduPlane mode number; `None` for numbers this aircraft does not fly.
    pub fn from_number(n: u32) -> Option<FlightMode> {
        MODES.iter().map(|row| row.mode).find(|m| m.number() == n)
    }

    /// The name ArduPlane ground stations display ("QLOITER").
    pub fn name(self) -> FlashStr {
        self.row().name
    }

    /// The STATUSTEXT of a change to this mode ("Mode QLOITER", as ArduPlane).
    pub fn change_text(self) -> FlashStr {
        self.row().change_text
    }

    fn row(self) -> ModeRow {
        // Every mode has a row (the test below), so the fallback is never used.
        MODES.iter().find(|row| row.mode == self).unwrap_or(ModeRow {
            mode: self,
            name: FlashStr::EMPTY,
            change_text: FlashStr::EMPTY,
        })
    }

    /// True for the VTOL (hover) modes.
    pub const fn is_vtol(self) -> bool {
        matches!(
            self,
            FlightMode::QStabilize
                | FlightMode::QHover
                | FlightMode::QLoiter
                | FlightMode::QLand
                | FlightMode::QRtl
                | FlightMode::QAcro
        )
    }

    /// True for the modes flown only on the wing, whatever the aircraft did before (RTL and
    /// AUTO are not among them: they fly hover or wing as their items and Q_RTL_MODE say).
    pub const fn is_wing_only(self) -> bool {
        matches!(
            self,
            FlightMode::Manual
                | FlightMode::Stabilize
                | FlightMode::Acro
                | FlightMode::Fbwa
                | FlightMode::Fbwb
                | FlightMode::Cruise
                | FlightMode::Circle
                | FlightMode::Loiter
                | FlightMode::Thermal
        )
    }
}

/// A mode's texts, a row of [`MODES`].
#[derive(Clone, Copy)]
struct ModeRow {
    mode: FlightMode,
    name: FlashStr,
    change_text: FlashStr,
}

/// The texts of every mode, in flash on the AVR (a `match` over the modes would put its
/// texts, and perhaps a lookup table of them, in SRAM).
#[cfg_attr(target_arch = "avr", link_section = ".progmem.data")]
static MODES: FlashTable<ModeRow, 19> = FlashTable::new([
    row(FlightMode::Manual, flash_str!("MANUAL"), flash_str!("Mode MANUAL")),
    row(FlightMode::Circle, flash_str!("CIRCLE"), flash_str!("Mode CIRCLE")),
    row(FlightMode::Stabilize, flash_str!("STABILIZE"), flash_str!("Mode STABILIZE")),
    row(FlightMode::Acro, flash_str!("ACRO"), flash_str!("Mode ACRO")),
    row(FlightMode::Fbwa, flash_str!("FBWA"), flash_str!("Mode FBWA")),
    row(FlightMode::Fbwb, flash_str!("FBWB"), flash_str!("Mode FBWB")),
    row(FlightMode::Cruise, flash_str!("CRUISE"), flash_str!("Mode CRUISE")),
    row(FlightMode::Auto, flash_str!("AUTO"), flash_str!("Mode AUTO")),
    row(FlightMode::Rtl, flash_str!("RTL"), flash_str!("Mode RTL")),
    row(FlightMode::Loiter, flash_str!("LOITER"), flash_str!("Mode LOITER")),
    row(FlightMode::Takeoff, flash_str!("TAKEOFF"), flash_str!("Mode TAKEOFF")),
    row(FlightMode::Guided, flash_str!("GUIDED"), flash_str!("Mode GUIDED")),
    row(FlightMode::QStabilize, flash_str!("QSTABILIZE"), flash_str!("Mode QSTABILIZE")),
    row(FlightMode::QHover, flash_str!("QHOVER"), flash_str!("Mode QHOVER")),
    row(FlightMode::QLoiter, flash_str!("QLOITER"), flash_str!("Mode QLOITER")),
    row(FlightMode::QLand, flash_str!("QLAND"), flash_str!("Mode QLAND")),
    row(FlightMode::QRtl, flash_str!("QRTL"), flash_str!("Mode QRTL")),
    row(FlightMode::QAcro, flash_str!("QACRO"), flash_str!("Mode QACRO")),
    row(FlightMode::Thermal, flash_str!("THERMAL"), flash_str!("Mode THERMAL")),
]);

const fn row(mode: FlightMode, name: FlashStr, change_text: FlashStr) -> ModeRow {
    ModeRow { mode, name, change_text }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_and_match_arduplane() {
        for m in FlightMode::ALL {
            assert_eq!(FlightMode::from_number(m.number()), Some(m));
        }
        assert_eq!(FlightMode::QLoiter.number(), 19);
        assert_eq!(FlightMode::Loiter.number(), 12);
        assert_eq!(FlightMode::Fbwb.number(), 6);
        assert_eq!(FlightMode::Cruise.number(), 7);
        assert_eq!(FlightMode::Circle.number(), 1);
        assert_eq!(FlightMode::Acro.number(), 4);
        assert_eq!(FlightMode::Takeoff.number(), 13);
        assert_eq!(FlightMode::Thermal.number(), 24);
        assert_eq!(FlightMode::QAcro.number(), 23);
        assert_eq!(FlightMode::from_number(3), None); // TRAINING is not flown
    }

    #[test]
    fn wing_only_and_vtol_modes_are_apart_and_leave_the_mixed_ones() {
        let mixed = [FlightMode::Auto, FlightMode::Rtl, FlightMode::Takeoff, FlightMode::Guided];
        for m in FlightMode::ALL {
            assert!(!(m.is_vtol() && m.is_wing_only()), "{m:?}");
            assert_eq!(!m.is_vtol() && !m.is_wing_only(), mixed.contains(&m), "{m:?}");
        }
    }

    #[test]
    fn every_mode_has_its_arduplane_name_and_change_text() {
        let want = [
            "MANUAL",
            "CIRCLE",
            "STABILIZE",
            "ACRO",
            "FBWA",
            "FBWB",
            "CRUISE",
            "AUTO",
            "RTL",
            "LOITER",
            "TAKEOFF",
            "GUIDED",
            "QSTABILIZE",
            "QHOVER",
            "QLOITER",
            "QLAND",
            "QRTL",
            "QACRO",
            "THERMAL",
        ];
        assert_eq!(MODES.len(), FlightMode::ALL.len());
        for (m, name) in FlightMode::ALL.into_iter().zip(want) {
            assert_eq!(m.name().to_string(), name);
            assert_eq!(m.change_text().to_string(), format!("Mode {name}"));
        }
    }
}
