//! The six-position accelerometer calibration (PREFLIGHT_CALIBRATION param5 = 1), ArduPilot's
//! AP_AccelCal as ground stations drive it: the vehicle asks for each position in turn, level,
//! on its left side, its right side, nose down, nose up, on its back
//! (`MAV_CMD_ACCELCAL_VEHICLE_POS` 1-6, sent to the ground every second while it waits, and
//! the STATUSTEXT "Place vehicle level and press any key." until the ground station answers
//! in the new form); the ground station answers when the vehicle is placed, with
//! COMMAND_LONG ACCELCAL_VEHICLE_POS and that position (Mission Planner, QGC) or with any
//! COMMAND_ACK of command 0-6 and result 1 (MAVProxy's and old QGC's form, taken only until the
//! new form is seen, as ArduPilot does). The vehicle then waits until it is still, averages
//! the raw specific force over `COLLECT_S`, checks it is the position asked for, and asks for
//! the next. After the sixth it fits the offsets and scale factors (INS_ACCOFFS_*,
//! INS_ACCSCAL_*: corrected = (raw - offset) * scale, ArduPilot's convention), takes the
//! board-level trim from the level position (AHRS_TRIM_X/Y, as ArduPilot's default
//! INS_TRIM_OPTION 1 does; left as it was if over 10 deg, as there) and reports
//! success or failure (ACCELCAL_VEHICLE_POS 16777215 / 16777216, "Calibration successful" /
//! "Calibration FAILED"). A failure keeps the calibration in force.
//!
//! State: the six means and one running sum (about 120 bytes), no samples buffered; the work
//! is a few operations per outer step while disarmed, and the fit once at the end.

use crate::flash::FlashStr;
use crate::math::{Vec3, GRAVITY_M_S2};
use crate::texts;

use super::accel_cal::{level_trim, MAX_OFFSET_M_S2};

/// ACCELCAL_VEHICLE_POS values for the result (ArduPilot's ACCELCAL_VEHICLE_POS_SUCCESS and
/// _FAILED).
pub const POS_SUCCESS: u32 = 16_777_215;
pub const POS_FAILED: u32 = 16_777_216;
/// The positions, 1-6 in ArduPilot's order.
pub const POSITIONS: usize = 6;

/// Still for this long (s, the rest detector's `still_s`) before the mean is taken: the hand
/// that placed the vehicle has let go.
const SETTLE_S: f32 = 1.0;
/// The mean is taken over this long, s (the MPU-6000's noise averages to about 0.005 m/s^2).
const COLLECT_S: f32 = 2.0;
/// A position not held still within this long after the answer fails the calibration, s.
const PLACE_TIMEOUT_S: f32 = 30.0;
/// The position is re-asked for this often while the vehicle waits, s (ArduPilot's 1 s).
const ASK_EVERY_S: f32 = 1.0;
/// The result is sent this many times, a second apart (a ground station that missed one).
const RESULT_REPORTS: u8 = 3;
/// A reading more than about 37 deg (cos 0.8) off the position asked for is another position.
const POSITION_COS: f32 = 0.8;
/// ArduPilot's limits on the scale factors (INS_ACCSCAL_* range, AccelCalibrator's
/// accept_result).
pub const MIN_SCALE: f32 = 0.8;
pub const MAX_SCALE: f32 = 1.2;

/// Why the six-position calibration failed (the calibration in force is kept).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SixError {
    /// A position was not held still within `PLACE_TIMEOUT_S`.
    NotStill,
    /// The reading was not the position asked for.
    WrongPosition,
    /// The fit did not converge, or its scales or offsets are past ArduPilot's limits.
    BadFit,
    /// Armed during the calibration.
    Armed,
}

impl SixError {
    /// The STATUSTEXT that says why.
    pub fn text(self) -> FlashStr {
        match self {
            SixError::NotStill => texts::ACCEL6_NOT_STILL,
            SixError::WrongPosition => texts::ACCEL6_WRONG_POSITION,
            SixError::BadFit => texts::ACCEL6_BAD_FIT,
            SixError::Armed => texts::CAL_ARMED,
        }
    }
}

/// What the ground side is to send ([`SixPosition::poll`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SixEvent {
    /// Ask for position `pos` (1-6) with ACCELCAL_VEHICLE_POS; `prompt`: and with the
    /// STATUSTEXT (the ground station has not answered in the new form yet).
    Ask { pos: u8, prompt: bool },
    /// Done: store these (INS_ACCOFFS_*, INS_ACCSCAL_*, and AHRS_TRIM_X/Y if `trim`) and
    /// report POS_SUCCESS.
    Done { offsets: Vec3, scales: Vec3, trim: Option<(f32, f32)> },
    /// Failed: report POS_FAILED and why.
    Failed(SixError),
    /// The result again (POS_SUCCESS or POS_FAILED), for a ground station that missed it.
    Result(u32),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    Idle,
    /// Waiting for the ground station's answer that position `step` (0-5) is placed.
    Waiting,
    /// Answered: averaging once still.
    Collecting,
    /// The outcome is ready for `poll`.
    Finished(Result<(Vec3, Vec3), SixError>),
    /// Reporting the result again (`RESULT_REPORTS` times).
    Reporting(u32),
}

/// The calibration's state machine, driven by the estimator's outer step (`update`), the
/// ground's answers (`answer`) and the ground side's `poll`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SixPosition {
    state: State,
    /// The position asked for now, 0-5.
    step: u8,
    /// The old COMMAND_ACK answer is still taken (no ACCELCAL_VEHICLE_POS seen yet).
    snoop: bool,
    /// The STATUSTEXT prompt for `step` is still to be sent.
    prompt: bool,
    /// Time since the last ask (or result report), s.
    since_ask_s: f32,
    /// Time since the answer, s.
    since_answer_s: f32,
    /// Results left to report.
    reports: u8,
    sum: Vec3,
    sum_s: f32,
    means: [Vec3; POSITIONS],
}

impl Default for SixPosition {
    fn default() -> Self {
        Self::new()
    }
}

/// What a still vehicle's accelerometer reads in position `step` (0-5), m/s^2.
fn expected(step: u8) -> Vec3 {
    let g = GRAVITY_M_S2;
    match step {
        0 => Vec3::new(0.0, 0.0, -g), // level
        1 => Vec3::new(0.0, g, 0.0),  // on its left side (rolled -90 deg)
        2 => Vec3::new(0.0, -g, 0.0), // on its right side
        3 => Vec3::new(-g, 0.0, 0.0), // nose down
        4 => Vec3::new(g, 0.0, 0.0),  // nose up
        _ => Vec3::new(0.0, 0.0, g),  // on its back
    }
}

impl SixPosition {
    pub const fn new() -> Self {
        SixPosition {
            state: State::Idle,
            step: 0,
            snoop: true,
            prompt: false,
            since_ask_s: 0.0,
            since_answer_s: 0.0,
            reports: 0,
            sum: Vec3::ZERO,
            sum_s: 0.0,
            means: [Vec3::ZERO; POSITIONS],
        }
    }

    /// Start (again, from the first position).
    pub fn start(&mut self) {
        *self = SixPosition {
            state: State::Waiting,
            prompt: true,
            since_ask_s: ASK_EVERY_S,
            ..SixPosition::new()
        };
    }

    /// A calibration is under way (not idle, not only reporting its result).
    pub fn running(&self) -> bool {
        matches!(self.state, State::Waiting | State::Collecting)
    }

    /// Armed: a calibration under way fails.
    pub fn armed(&mut self) {
        if self.running() {
            self.state = State::Finished(Err(SixError::Armed));
        }
    }

    /// The ground station's answer: `Some(pos)` from ACCELCAL_VEHICLE_POS (accepted if it is
    /// the position asked for), `None` from a COMMAND_ACK (taken only until the new form was
    /// seen). Returns whether it was taken.
    pub fn answer(&mut self, pos: Option<f32>) -> bool {
        if pos.is_some() {
            self.snoop = false;
        }
        let taken = self.state == State::Waiting
            && match pos {
                Some(p) => p == f32::from(self.step + 1),
                None => self.snoop,
            };
        if taken {
            self.state = State::Collecting;
            self.sum = Vec3::ZERO;
            self.sum_s = 0.0;
            self.since_answer_s = 0.0;
        }
        taken
    }

    /// One outer step while disarmed: the raw specific force (before the calibration in force)
    /// and how long the vehicle has been still (`RestAccel`).
    pub fn update(&mut self, raw_m_s2: Vec3, still_s: f32, dt_s: f32) {
        self.since_ask_s += dt_s;
        if self.state != State::Collecting {
            return;
        }
        self.since_answer_s += dt_s;
        // Still since before the mean began (half a step of margin for the sums' rounding).
        if still_s + 0.5 * dt_s >= SETTLE_S + self.sum_s {
            self.sum += raw_m_s2 * dt_s;
            self.sum_s += dt_s;
        } else {
            // Moved while averaging: start the mean again once still.
            self.sum = Vec3::ZERO;
            self.sum_s = 0.0;
        }
        if self.since_answer_s > PLACE_TIMEOUT_S {
            self.state = State::Finished(Err(SixError::NotStill));
            return;
        }
        if self.sum_s < COLLECT_S {
            return;
        }
        let mean = self.sum * (1.0 / self.sum_s);
        let e = expected(self.step);
        if mean.dot(e) < POSITION_COS * mean.norm() * GRAVITY_M_S2 {
            self.state = State::Finished(Err(SixError::WrongPosition));
            return;
        }
        self.means[usize::from(self.step)] = mean;
        self.step += 1;
        if usize::from(self.step) == POSITIONS {
            self.state = State::Finished(fit(&self.means));
        } else {
            self.state = State::Waiting;
            self.prompt = true;
            self.since_ask_s = ASK_EVERY_S;
        }
    }

    /// The next thing for the ground side to send, if any (called every ground update).
    pub fn poll(&mut self) -> Option<SixEvent> {
        match self.state {
            State::Finished(outcome) => {
                let pos = if outcome.is_ok() { POS_SUCCESS } else { POS_FAILED };
                self.state = State::Reporting(pos);
                self.reports = RESULT_REPORTS - 1;
                self.since_ask_s = 0.0;
                Some(match outcome {
                    Ok((offsets, scales)) => {
                        let level = (self.means[0] - offsets).hadamard(scales);
                        SixEvent::Done { offsets, scales, trim: level_trim(level).ok() }
                    }
                    Err(e) => SixEvent::Failed(e),
                })
            }
            State::Reporting(pos) if self.since_ask_s >= ASK_EVERY_S => {
                self.since_ask_s = 0.0;
                self.reports = self.reports.saturating_sub(1);
                if self.reports == 0 {
                    self.state = State::Idle;
                }
                Some(SixEvent::Result(pos))
            }
            State::Waiting if self.since_ask_s >= ASK_EVERY_S => {
                self.since_ask_s = 0.0;
                let prompt = self.prompt && self.snoop;
                self.prompt = false;
                Some(SixEvent::Ask { pos: self.step + 1, prompt })
            }
            _ => None,
        }
    }

    /// The result could not be stored: report a failure instead of the success.
    pub fn not_saved(&mut self) {
        self.state = State::Reporting(POS_FAILED);
    }
}

/// Offsets and scale factors from the six means: corrected = (raw - offset) * scale has the
/// length of gravity in each.
///
/// Why a Newton fit and not the closed form: the closed form (offset = the mean of the two
/// opposite readings of an axis, scale = 2 g over their difference) takes each position as
/// exactly aligned with its axis; a vehicle set down 10 deg off reads g cos 10 deg along it,
/// a 1.5 % scale error. The fit uses all three components of every mean and assumes nothing
/// about the placement but that each was still. Six unknowns and six equations
/// |S (a_i - o)|^2 = g^2: Gauss-Newton's normal equations reduce to Newton's step J d = -r,
/// solved by elimination. The closed form is the starting point; from it the iteration
/// converges in 3-4 steps. Rejected past ArduPilot's limits (scales 0.8-1.2, offsets
/// 3.5 m/s^2) or if it does not converge.
pub fn fit(means: &[Vec3; POSITIONS]) -> Result<(Vec3, Vec3), SixError> {
    let g = GRAVITY_M_S2;
    let axis = |m: &Vec3, i: usize| [m.x, m.y, m.z][i];
    // The opposite positions of x, y, z: (reads +g, reads -g).
    let pairs = [(4, 3), (1, 2), (5, 0)];
    let mut x = [0.0f32; 6]; // offsets x, y, z, then scales x, y, z
    for (i, &(p, n)) in pairs.iter().enumerate() {
        let (hi, lo) = (axis(&means[p], i), axis(&means[n], i));
        if hi - lo < g {
            return Err(SixError::BadFit);
        }
        x[i] = 0.5 * (hi + lo);
        x[3 + i] = 2.0 * g / (hi - lo);
    }
    for _ in 0..10 {
        let mut a = [[0.0f32; 7]; 6]; // J | -r
        for (row, m) in a.iter_mut().zip(means) {
            let mut r = -g * g;
            for i in 0..3 {
                let d = axis(m, i) - x[i];
                let s = x[3 + i];
                r += s * s * d * d;
                row[i] = -2.0 * s * s * d;
                row[3 + i] = 2.0 * s * d * d;
            }
            row[6] = -r;
        }
        let step = solve(&mut a).ok_or(SixError::BadFit)?;
        let mut big = 0.0f32;
        for (xi, di) in x.iter_mut().zip(step) {
            *xi += di;
            big = big.max(di.abs());
        }
        if big < 1e-6 {
            break;
        }
    }
    let offsets = Vec3::new(x[0], x[1], x[2]);
    let scales = Vec3::new(x[3], x[4], x[5]);
    // Converged: every mean corrected has the length of gravity (within 0.1 %).
    for m in means {
        let c = (*m - offsets).hadamard(scales);
        let fits = (c.norm() - g).abs() < 1e-3 * g; // false for NaN too
        if !fits {
            return Err(SixError::BadFit);
        }
    }
    let ok_o = |v: f32| v.abs() <= MAX_OFFSET_M_S2;
    let ok_s = |v: f32| (MIN_SCALE..=MAX_SCALE).contains(&v);
    if x[..3].iter().all(|&v| ok_o(v)) && x[3..].iter().all(|&v| ok_s(v)) {
        Ok((offsets, scales))
    } else {
        Err(SixError::BadFit)
    }
}

/// Gaussian elimination with partial pivoting of the 6x6 system in `a` (the right-hand side
/// in column 6); `None` if singular.
fn solve(a: &mut [[f32; 7]; 6]) -> Option<[f32; 6]> {
    for c in 0..6 {
        let p = (c..6).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        let pivot = a[p][c].abs() > 1e-9; // false for NaN too
        if !pivot {
            return None;
        }
        a.swap(c, p);
        let (top, below) = a.split_at_mut(c + 1);
        let pivot_row = &top[c];
        for row in below {
            let k = row[c] / pivot_row[c];
            for (x, &y) in row[c..].iter_mut().zip(&pivot_row[c..]) {
                *x -= k * y;
            }
        }
    }
    let mut x = [0.0f32; 6];
    for c in (0..6).rev() {
        let mut s = a[c][6];
        for j in c + 1..6 {
            s -= a[c][j] * x[j];
        }
        x[c] = s / a[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;

    /// A body at rest in attitude (roll, pitch) reads (raw) = f / scale + offset.
    fn reading(roll: f32, pitch: f32, offsets: Vec3, scales: Vec3) -> Vec3 {
        let q = Quat::from_euler(roll, pitch, 0.3);
        let f = q.rotate_inv(Vec3::new(0.0, 0.0, -GRAVITY_M_S2));
        Vec3::new(f.x / scales.x, f.y / scales.y, f.z / scales.z) + offsets
    }

    const D90: f32 = core::f32::consts::FRAC_PI_2;
    const D180: f32 = core::f32::consts::PI;
    /// Level, left side, right side, nose down, nose up, back.
    const POSES: [(f32, f32); 6] =
        [(0.0, 0.0), (-D90, 0.0), (D90, 0.0), (0.0, -D90), (0.0, D90), (D180, 0.0)];

    #[test]
    fn the_fit_finds_offsets_and_scales_from_imperfect_placements() {
        let (o, s) = (Vec3::new(0.3, -0.5, 0.8), Vec3::new(1.04, 0.97, 1.02));
        // Each position set down up to 12 deg off.
        let off =
            [(0.1, -0.05), (0.2, 0.1), (-0.15, 0.05), (0.08, 0.2), (-0.1, -0.12), (0.05, 0.1)];
        let means: [Vec3; 6] =
            core::array::from_fn(|i| reading(POSES[i].0 + off[i].0, POSES[i].1 + off[i].1, o, s));
        let (fo, fs) = fit(&means).unwrap();
        assert!((fo - o).norm() < 2e-3 && (fs - s).norm() < 2e-4, "{fo:?} {fs:?}");
    }

    #[test]
    fn a_fit_past_the_limits_or_degenerate_is_refused() {
        let z = Vec3::ZERO;
        let bad_scale: [Vec3; 6] =
            core::array::from_fn(|i| reading(POSES[i].0, POSES[i].1, z, Vec3::new(1.3, 1.0, 1.0)));
        assert_eq!(fit(&bad_scale), Err(SixError::BadFit));
        assert_eq!(fit(&[Vec3::new(0.0, 0.0, -GRAVITY_M_S2); 6]), Err(SixError::BadFit));
    }

    /// Runs the state machine through all six positions as a ground station of `new_form`.
    fn drive(six: &mut SixPosition, new_form: bool, o: Vec3, s: Vec3) -> Vec<SixEvent> {
        let mut events = Vec::new();
        six.start();
        for (i, &(r, p)) in POSES.iter().enumerate() {
            let raw = reading(r, p, o, s);
            for _ in 0..15 {
                six.update(raw, 0.0, 0.1);
                events.extend(six.poll());
            }
            let answer = if new_form { Some(i as f32 + 1.0) } else { None };
            if new_form {
                assert!(!six.answer(Some(i as f32 + 2.0)), "another position's answer");
            }
            assert!(six.answer(answer), "position {i}");
            // Moved at first, then still.
            let mut still = 0.0;
            for k in 0..40 {
                still = if k < 5 { 0.0 } else { still + 0.1 };
                six.update(raw, still, 0.1);
                events.extend(six.poll());
            }
        }
        for _ in 0..30 {
            six.update(Vec3::ZERO, 0.0, 0.1);
            events.extend(six.poll());
        }
        events
    }

    #[test]
    fn it_asks_for_each_position_in_turn_and_reports_the_fit() {
        let (o, s) = (Vec3::new(0.2, 0.1, -0.4), Vec3::new(0.98, 1.01, 1.03));
        for new_form in [false, true] {
            let mut six = SixPosition::new();
            let events = drive(&mut six, new_form, o, s);
            let asks: Vec<_> = events
                .iter()
                .filter_map(|e| match e {
                    SixEvent::Ask { pos, prompt: true } => Some(*pos),
                    _ => None,
                })
                .collect();
            // Prompted in text for each position until the new form answers.
            let want: &[u8] = if new_form { &[1] } else { &[1, 2, 3, 4, 5, 6] };
            assert_eq!(asks, want);
            let done = events.iter().find_map(|e| match e {
                SixEvent::Done { offsets, scales, trim: Some((x, y)) } => {
                    assert!(x.abs() < 1e-4 && y.abs() < 1e-4, "level: no trim {x} {y}");
                    Some((*offsets, *scales))
                }
                _ => None,
            });
            let (fo, fs) = done.expect("done");
            assert!((fo - o).norm() < 1e-3 && (fs - s).norm() < 1e-4, "{fo:?} {fs:?}");
            let results = events.iter().filter(|e| **e == SixEvent::Result(POS_SUCCESS)).count();
            assert_eq!(results, usize::from(RESULT_REPORTS) - 1);
            assert!(!six.running());
        }
    }

    #[test]
    fn the_wrong_position_or_one_never_still_fails_it() {
        let mut six = SixPosition::new();
        six.start();
        assert!(six.answer(Some(1.0)));
        let on_its_back = Vec3::new(0.0, 0.0, GRAVITY_M_S2);
        for k in 0..40 {
            six.update(on_its_back, k as f32 * 0.1, 0.1);
        }
        assert_eq!(six.poll(), Some(SixEvent::Failed(SixError::WrongPosition)));
        six.start();
        assert!(six.answer(None));
        for _ in 0..400 {
            six.update(Vec3::new(0.0, 0.0, -GRAVITY_M_S2), 0.2, 0.1);
        }
        assert_eq!(six.poll(), Some(SixEvent::Failed(SixError::NotStill)));
        six.start();
        six.armed();
        assert_eq!(six.poll(), Some(SixEvent::Failed(SixError::Armed)));
    }
}
