//! A scenario's result: named figures of merit, a pass flag, and the one-line JSON the runner
//! prints last (hand-written: flat keys and numbers only, no dependency needed).

use std::fmt::Write as _;

#[derive(Clone, Debug, Default)]
pub struct Report {
    pub scenario: String,
    pub figures: Vec<(String, f64)>,
    pub pass: bool,
    /// Why it failed (empty when it passed).
    pub failures: Vec<String>,
}

impl Report {
    pub fn new(scenario: &str) -> Self {
        Report { scenario: scenario.to_string(), pass: true, ..Report::default() }
    }

    pub fn set(&mut self, name: &str, value: f64) {
        self.figures.push((name.to_string(), value));
    }

    pub fn get(&self, name: &str) -> Option<f64> {
        self.figures.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }

    /// Record `value` and check it against an upper bound.
    pub fn at_most(&mut self, name: &str, value: f64, limit: f64) {
        self.set(name, value);
        // NaN fails too.
        if value.is_nan() || value > limit {
            self.pass = false;
            self.failures.push(format!("{name} = {value:.3} > {limit}"));
        }
    }

    /// Record `value` and check it against a lower bound.
    pub fn at_least(&mut self, name: &str, value: f64, limit: f64) {
        self.set(name, value);
        // NaN fails too.
        if value.is_nan() || value < limit {
            self.pass = false;
            self.failures.push(format!("{name} = {value:.3} < {limit}"));
        }
    }

    /// A condition that must hold.
    pub fn require(&mut self, what: &str, ok: bool) {
        if !ok {
            self.pass = false;
            self.failures.push(what.to_string());
        }
    }

    pub fn to_json(&self) -> String {
        let mut s = String::new();
        let _ = write!(s, "{{\"scenario\":\"{}\"", self.scenario);
        for (k, v) in &self.figures {
            if v.is_finite() {
                let _ = write!(s, ",\"{k}\":{}", round4(*v));
            } else {
                let _ = write!(s, ",\"{k}\":null");
            }
        }
        let _ = write!(s, ",\"failures\":[");
        for (i, f) in self.failures.iter().enumerate() {
            let sep = if i > 0 { "," } else { "" };
            let _ = write!(s, "{sep}\"{}\"", f.replace('"', "'"));
        }
        let _ = write!(s, "],\"pass\":{}}}", self.pass);
        s
    }
}

fn round4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_shape() {
        let mut r = Report::new("x");
        r.at_most("peak_deg", 3.0, 15.0);
        r.at_most("time_s", 5.0, 2.0);
        assert!(!r.pass);
        assert_eq!(
            r.to_json(),
            "{\"scenario\":\"x\",\"peak_deg\":3,\"time_s\":5,\"failures\":[\"time_s = 5.000 > 2\"],\"pass\":false}"
        );
    }
}
