//! Flight modes, numbered as ArduPlane numbers them (the HEARTBEAT `custom_mode`), so every
//! ground station that knows ArduPlane shows the right names.

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum FlightMode {
    /// Sticks straight to the surfaces (cruise) / rotors (thesis §4.2.1 Manual).
    Manual = 0,
    /// Roll and pitch held level by the cruise attitude controller (thesis Stabilize).
    Stabilize = 2,
    /// Fly-by-wire A: the sticks set roll and pitch within ROLL_LIMIT_DEG / PTCH_LIM_*, the
    /// pilot sets the throttle. This build's STABILIZE already flies these limited targets
    /// (the thesis's Stabilize), so FBWA is the same law under ArduPlane's number.
    Fbwa = 5,
    /// Fly the stored mission.
    Auto = 10,
    /// Return to launch (thesis: also the RC-loss action).
    Rtl = 11,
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
}

impl FlightMode {
    pub const ALL: [FlightMode; 11] = [
        FlightMode::Manual,
        FlightMode::Stabilize,
        FlightMode::Fbwa,
        FlightMode::Auto,
        FlightMode::Rtl,
        FlightMode::Guided,
        FlightMode::QStabilize,
        FlightMode::QHover,
        FlightMode::QLoiter,
        FlightMode::QLand,
        FlightMode::QRtl,
    ];

    /// The ArduPlane mode number (HEARTBEAT `custom_mode`).
    pub const fn number(self) -> u32 {
        self as u32
    }

    /// Mode from an ArduPlane mode number; `None` for numbers this aircraft does not fly.
    pub fn from_number(n: u32) -> Option<FlightMode> {
        Self::ALL.iter().copied().find(|m| m.number() == n)
    }

    /// The name ArduPlane ground stations display.
    pub const fn name(self) -> &'static str {
        match self {
            FlightMode::Manual => "MANUAL",
            FlightMode::Stabilize => "STABILIZE",
            FlightMode::Fbwa => "FBWA",
            FlightMode::Auto => "AUTO",
            FlightMode::Rtl => "RTL",
            FlightMode::Guided => "GUIDED",
            FlightMode::QStabilize => "QSTABILIZE",
            FlightMode::QHover => "QHOVER",
            FlightMode::QLoiter => "QLOITER",
            FlightMode::QLand => "QLAND",
            FlightMode::QRtl => "QRTL",
        }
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
        )
    }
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
        assert_eq!(FlightMode::from_number(1), None); // CIRCLE is not flown
    }
}
