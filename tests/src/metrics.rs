//! Figures of merit and the estimator-versus-truth error of a flight.

use pacflyer_autopilot::estimation::Health;
use pacflyer_autopilot::math::{Vec3, RAD_TO_DEG};
use pacflyer_plant::geo::NedFrame;
use pacflyer_plant::GeoOrigin;
use pacflyer_testkit::harness::{truth_pos, truth_quat, Harness};

/// Root mean square accumulator.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rms {
    sum_sq: f64,
    n: u64,
    max: f64,
}

impl Rms {
    pub fn add(&mut self, x: f64) {
        self.sum_sq += x * x;
        self.n += 1;
        self.max = self.max.max(x.abs());
    }

    pub fn rms(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.sum_sq / self.n as f64).sqrt()
        }
    }

    pub fn max(&self) -> f64 {
        self.max
    }
}

/// Estimator error against the plant's ground truth: attitude (deg), horizontal position (m,
/// compared in the plant's frame through the estimate's geodetic position) and altitude (m,
/// relative to where each was at the start: the core's baro zero is the start height).
#[derive(Clone, Debug)]
pub struct EstimatorError {
    pub attitude_deg: Rms,
    pub horizontal_m: Rms,
    pub vertical_m: Rms,
    frame: NedFrame,
    truth_down0: Option<f64>,
    est_down0: Option<f64>,
}

impl EstimatorError {
    pub fn new(origin: GeoOrigin) -> Self {
        EstimatorError {
            attitude_deg: Rms::default(),
            horizontal_m: Rms::default(),
            vertical_m: Rms::default(),
            frame: NedFrame::new(&origin),
            truth_down0: None,
            est_down0: None,
        }
    }

    /// Sample now (once the estimate is valid).
    pub fn sample(&mut self, h: &Harness) {
        let t = h.truth();
        let e = h.estimate();
        if e.health.has(Health::ATTITUDE) {
            let err = truth_quat(&t).error_to(e.attitude).norm() as f64 * RAD_TO_DEG as f64;
            self.attitude_deg.add(err);
        }
        if e.health.has(Health::HORIZ_POS) {
            let p = self.estimate_in_plant_frame(h);
            let tp = truth_pos(&t);
            let d = Vec3::new(p.x - tp.x, p.y - tp.y, 0.0);
            self.horizontal_m.add(d.norm() as f64);
        }
        if e.health.has(Health::VERT_POS) {
            let td0 = *self.truth_down0.get_or_insert(t.position_ned_m[2]);
            let ed0 =
                *self.est_down0.get_or_insert(e.pos_ned_m.z as f64 - (t.position_ned_m[2] - td0));
            let err = (e.pos_ned_m.z as f64 - ed0) - (t.position_ned_m[2] - td0);
            self.vertical_m.add(err);
        }
    }

    /// The estimated position expressed in the plant's NED frame (m).
    pub fn estimate_in_plant_frame(&self, h: &Harness) -> Vec3 {
        let e = h.estimate();
        let ned =
            self.frame.to_ned(e.lat_e7 as f64 * 1e-7, e.lon_e7 as f64 * 1e-7, e.alt_msl_m as f64);
        Vec3::new(ned[0] as f32, ned[1] as f32, ned[2] as f32)
    }
}

/// Seconds from `release_s` until `err` last exceeded `band` within `[release_s, end_s]`
/// (0 when it never did after the release).
pub fn recovery_time(samples: &[(f64, f64)], release_s: f64, end_s: f64, band: f64) -> f64 {
    let mut last_out = release_s;
    for &(t, e) in samples {
        if t >= release_s && t <= end_s && e.abs() > band {
            last_out = t;
        }
    }
    last_out - release_s
}

/// Largest |err| within `[from_s, to_s]`.
pub fn peak(samples: &[(f64, f64)], from_s: f64, to_s: f64) -> f64 {
    samples.iter().filter(|(t, _)| *t >= from_s && *t <= to_s).fold(0.0, |m, (_, e)| m.max(e.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovery_and_peak() {
        let s: Vec<(f64, f64)> =
            (0..100).map(|i| (i as f64 * 0.1, if i < 55 { 5.0 } else { 0.5 })).collect();
        assert!((recovery_time(&s, 5.0, 9.0, 2.0) - 0.4).abs() < 1e-9);
        assert_eq!(peak(&s, 0.0, 10.0), 5.0);
        let mut r = Rms::default();
        r.add(3.0);
        r.add(-4.0);
        assert!((r.rms() - 12.5f64.sqrt()).abs() < 1e-12 && r.max() == 4.0);
    }
}
