//! Is the compass reading the earth's field? The field's strength does not change as the
//! aircraft turns, so a reading far from the strength learnt at start-up is something else:
//! current in a wire near the sensor, a magnet, a failing sensor. Such samples must not steer
//! the heading. (A disturbance that keeps the strength and only turns the field is not seen
//! here; ArduPilot catches it with its EKF's magnetometer innovations.)

/// Samples averaged for the reference strength (one second at 50 Hz, on the ground, still).
const REF_SAMPLES: u16 = 50;
/// Largest believable change of the strength, as a fraction of the reference (assumed: the
/// motors' and the battery current's field on an uncompensated compass is a few percent of the
/// earth's, 0.47 gauss at Zurich; a wire carrying 20 A 5 cm away adds 0.8 gauss).
const TOLERANCE: f32 = 0.25;
/// Bad samples in a row that make the compass inconsistent, and good ones that make it
/// consistent again (at 50 Hz: 0.5 s and 5 s).
const BAD_TO_FAIL: u16 = 25;
const GOOD_TO_RECOVER: u16 = 250;

/// 12 bytes of state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MagCheck {
    ref_sum: f32,
    ref_count: u16,
    run: u16,
    inconsistent: bool,
}

impl MagCheck {
    pub const fn new() -> Self {
        MagCheck { ref_sum: 0.0, ref_count: 0, run: 0, inconsistent: false }
    }

    /// One sample's field strength (any units, the same each time). True if the sample may be
    /// used for the heading.
    pub fn update(&mut self, strength: f32) -> bool {
        if self.ref_count < REF_SAMPLES {
            self.ref_sum += strength;
            self.ref_count += 1;
            return true;
        }
        let reference = self.ref_sum / REF_SAMPLES as f32;
        let good = (strength - reference).abs() <= TOLERANCE * reference;
        let (needed, counts) =
            if self.inconsistent { (GOOD_TO_RECOVER, good) } else { (BAD_TO_FAIL, !good) };
        self.run = if counts { self.run.saturating_add(1) } else { 0 };
        if self.run >= needed {
            self.inconsistent = !self.inconsistent;
            self.run = 0;
        }
        good && !self.inconsistent
    }

    pub fn inconsistent(&self) -> bool {
        self.inconsistent
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_strength_fails_in_half_a_second_and_recovers_after_five() {
        let mut c = MagCheck::new();
        for _ in 0..REF_SAMPLES + 100 {
            assert!(c.update(0.47));
        }
        // Turning changes nothing; a 0.3 gauss interference along the field does.
        let mut failed_after = None;
        for i in 1..=100 {
            assert!(!c.update(0.77));
            if c.inconsistent() && failed_after.is_none() {
                failed_after = Some(i);
            }
        }
        assert_eq!(failed_after, Some(BAD_TO_FAIL));
        let mut back_after = None;
        for i in 1..=400 {
            let usable = c.update(0.48);
            if !c.inconsistent() && back_after.is_none() {
                back_after = Some(i);
                assert!(usable);
            }
        }
        assert_eq!(back_after, Some(GOOD_TO_RECOVER));
    }

    #[test]
    fn single_spikes_are_dropped_but_not_a_failure() {
        let mut c = MagCheck::new();
        for _ in 0..REF_SAMPLES {
            c.update(0.47);
        }
        for _ in 0..100 {
            assert!(!c.update(2.0));
            for _ in 0..5 {
                assert!(c.update(0.47));
            }
        }
        assert!(!c.inconsistent());
    }
}
