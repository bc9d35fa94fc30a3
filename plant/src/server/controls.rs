//! Checking the actuator vector that arrives in `HIL_ACTUATOR_CONTROLS.controls`.
//!
//! The order and ranges are the wire contract of `autopilot/src/types/actuators.rs` (also in
//! `plant/README.md`, "Wire contract"): 0 front-right, 1 front-left, 2 rear motor (0..1);
//! 3 rear tilt (-1..1); 4 front tilt (0..1); 5 aileron, 6 elevator, 7 rudder (-1..1).
//! Indices 8..15 are unused and ignored.

/// Channels in use on the wire.
pub const CHANNELS: usize = 8;

/// Lower and upper bound of channel `i` (the same table as `ActuatorCommands::range`).
pub const fn range(i: usize) -> (f32, f32) {
    match i {
        0..=2 | 4 => (0.0, 1.0),
        _ => (-1.0, 1.0),
    }
}

/// What was wrong with one actuator vector.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ControlsCheck {
    /// Channels that were NaN (replaced by 0: motor off, servo centred, tilt up).
    pub nan: u32,
    /// Channels outside their range, including +-infinity (clamped to the bound).
    pub clamped: u32,
}

impl ControlsCheck {
    /// True when every channel was usable as sent.
    pub fn is_clean(&self) -> bool {
        self.nan == 0 && self.clamped == 0
    }
}

/// The first [`CHANNELS`] values, made safe to feed to the simulation.
///
/// NaN becomes 0 rather than "last good value" so that a broken autopilot cannot keep a motor
/// running by sending garbage; out-of-range values are clamped, as a real ESC or servo would.
pub fn sanitize(raw: &[f32; 16]) -> ([f32; CHANNELS], ControlsCheck) {
    let mut out = [0.0f32; CHANNELS];
    let mut check = ControlsCheck::default();
    for (i, (o, &v)) in out.iter_mut().zip(raw.iter()).enumerate() {
        let (lo, hi) = range(i);
        if v.is_nan() {
            check.nan += 1;
            *o = 0.0;
        } else if v < lo || v > hi {
            check.clamped += 1;
            *o = v.clamp(lo, hi);
        } else {
            *o = v;
        }
    }
    (out, check)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_range_values_pass_unchanged() {
        let mut raw = [0.0f32; 16];
        raw[..8].copy_from_slice(&[0.379, 0.379, 0.24, -0.5, 1.0, 0.1, -0.2, 0.3]);
        raw[12] = 55.0; // unused channels are ignored, not counted
        let (c, check) = sanitize(&raw);
        assert!(check.is_clean());
        assert_eq!(c, [0.379, 0.379, 0.24, -0.5, 1.0, 0.1, -0.2, 0.3]);
    }

    #[test]
    fn nan_is_zeroed_and_out_of_range_clamped() {
        let mut raw = [0.0f32; 16];
        raw[0] = f32::NAN;
        raw[1] = 1.5;
        raw[2] = f32::INFINITY;
        raw[3] = -7.0;
        raw[4] = -0.1;
        raw[7] = f32::NEG_INFINITY;
        let (c, check) = sanitize(&raw);
        assert_eq!(check, ControlsCheck { nan: 1, clamped: 5 });
        assert_eq!(c, [0.0, 1.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0]);
    }

    #[test]
    fn ranges_follow_the_wire_contract() {
        for i in 0..CHANNELS {
            let expect = if i <= 2 || i == 4 { (0.0, 1.0) } else { (-1.0, 1.0) };
            assert_eq!(range(i), expect, "channel {i}");
        }
    }
}
