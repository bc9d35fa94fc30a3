//! QACRO (ArduPlane mode 23): rate control in the hover with the pilot's throttle
//! (`autopilot/src/flight/hover.rs` `acro_target`). Flown from a QLOITER take-off with RC
//! sticks; judged on the plant's body rates and attitude.

use crate::report::Report;
use crate::scenarios_vtol::Flight;
use pacflyer_autopilot::flight::VtolState;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::ParamId as P;
use pacflyer_testkit::harness::rc_input;

scenario_table! {
    |seed|
    "vtol-qacro" => vtol_qacro(seed),
}

/// A stick deflection a quarter of the way out (past RC_DEADZONE), us either side of 1500.
const STICK_US: u16 = 140;
/// Each input lasts this long, s; the rate is judged after the first RATE_RISE_S of it (the
/// rate loop's rise).
const INPUT_S: f64 = 0.8;
const RATE_RISE_S: f64 = 0.3;
/// The holds with the sticks centred, between an input and its return and after the
/// return, s; each judged after HOLD_SETTLE_S.
const HOLD_OUT_S: f64 = 1.5;
const HOLD_BACK_S: f64 = 3.0;
const HOLD_SETTLE_S: f64 = 0.5;
/// vtol-qacro's bounds. The law: a roll or pitch input of stick x Q_A_RATE_*_MAX for INPUT_S
/// moves the attitude estimate by their product within this share (assumed: the rate loops'
/// tracking with the feed-forward, and the estimate's noise). The aircraft turns faster than
/// its estimate while banked at the pilot's throttle: the attitude filter's accelerometer
/// correction takes the sideways acceleration for level and drags the estimate back (about 6
/// deg/s at 15 deg of bank), so the truth's rate share is looser and a banked hold creeps on
/// (autopilot/OPEN-WORK.md). A centred stick: the roll and pitch body-rate RMS, deg/s, and how
/// far roll and pitch move in a hold, deg (assumed: the hover loops' noise and that creep over
/// the 1-2.5 s judged). The heading (yaw input and drift) is reported, not judged: the hover's
/// yaw authority is the rear tilt, and the fuselage weathervanes in the sideways drift.
const RATE_SHARE: f64 = 0.1;
const TRUTH_RATE_SHARE: f64 = 0.4;
const HOLD_RATE_RMS_DEG_S: f64 = 5.0;
const HOLD_ATT_DEG: f64 = 4.0;
/// QHOVER after QACRO: level within this 10 s later, deg (assumed: the hover tilt the wind
/// and the position drift need, well inside Q_ANGLE_MAX).
const QHOVER_LEVEL_DEG: f64 = 5.0;

/// What the holds showed: the worst roll and pitch body-rate RMS, deg/s, attitude drift in roll and pitch
/// and in heading, deg, and the height band seen, m.
#[derive(Default)]
struct Holds {
    rate_rms_deg_s: f64,
    drift_deg: f64,
    yaw_drift_deg: f64,
    low_m: f64,
    high_m: f64,
}

fn wrap_deg(d: f64) -> f64 {
    (d + 180.0).rem_euclid(360.0) - 180.0
}

/// Sticks centred for `secs` (the throttle at `throttle_us`), judged after HOLD_SETTLE_S.
fn hold(f: &mut Flight, throttle_us: u16, secs: f64, h: &mut Holds) {
    f.h.rc = Some(rc_input(1500, 1500, throttle_us, 1500));
    f.fly(HOLD_SETTLE_S, |_| {});
    let e0 = f.h.truth().euler_rad.map(f64::to_degrees);
    let (mut sq, mut n, mut moved, mut yawed) = (0.0, 0usize, 0.0f64, 0.0f64);
    let (mut low, mut high) = (h.low_m, h.high_m);
    f.fly(secs - HOLD_SETTLE_S, |f| {
        let t = f.h.truth();
        sq += t.rates_body_rad_s[..2].iter().map(|x| x.to_degrees().powi(2)).sum::<f64>();
        n += 1;
        let e = t.euler_rad.map(f64::to_degrees);
        moved = moved.max((e[0] - e0[0]).abs()).max((e[1] - e0[1]).abs());
        yawed = yawed.max(wrap_deg(e[2] - e0[2]).abs());
        low = low.min(f.alt_m());
        high = high.max(f.alt_m());
    });
    h.rate_rms_deg_s = h.rate_rms_deg_s.max((sq / n.max(1) as f64).sqrt());
    h.drift_deg = h.drift_deg.max(moved);
    h.yaw_drift_deg = h.yaw_drift_deg.max(yawed);
    (h.low_m, h.high_m) = (low, high);
}

/// vtol-qacro: QLOITER take-off to 30 m, QACRO with the throttle stick at Q_THR_MID; a quarter
/// of full stick for 0.8 s in roll, centred 1.5 s, the opposite stick back to level, centred 3
/// s; the same in pitch, then yaw. With a stick out the body rate follows stick x
/// Q_A_RATE_*_MAX; centred, the rates are zero and the attitude stays where the stick left it.
/// QHOVER at the end takes the aircraft back.
pub fn vtol_qacro(seed: u64) -> Report {
    let mut r = Report::new("vtol-qacro");
    let mut f = Flight::new(seed);
    let mid = f.h.core.params().get(P::Q_THR_MID) as f64;
    let throttle_us = (1000.0 + 1000.0 * mid).round() as u16;
    r.require("took off", f.take_off(FlightMode::QLoiter, 30.0));
    // Then the radio: centred sticks hold QLOITER's height; in QACRO the throttle stick at
    // Q_THR_MID is the hover thrust.
    f.h.rc = Some(rc_input(1500, 1500, throttle_us, 1500));
    f.fly(5.0, |_| {});
    let alt0 = f.alt_m();
    r.require("QACRO accepted", f.mode(FlightMode::QAcro));
    r.require("HEARTBEAT custom_mode 23", f.h.core.vehicle().mode().number() == 23);
    let p = f.h.core.params();
    let max_deg_s = [
        p.get(P::Q_A_RATE_R_MAX) as f64,
        p.get(P::Q_A_RATE_P_MAX) as f64,
        p.get(P::Q_A_RATE_Y_MAX) as f64,
    ];
    let (hi, lo) = (1500 + STICK_US, 1500 - STICK_US);
    let mut h = Holds { low_m: alt0, high_m: alt0, ..Default::default() };
    let (mut worst_share, mut worst_est, mut worst_yaw): (f64, f64, f64) = (0.0, 0.0, 0.0);
    hold(&mut f, throttle_us, HOLD_BACK_S, &mut h);
    // (axis, stick us, hold after): out, back; roll, pitch (nose up first), yaw.
    for (axis, us, after_s) in [
        (0usize, hi, HOLD_OUT_S),
        (0, lo, HOLD_BACK_S),
        (1, hi, HOLD_OUT_S),
        (1, lo, HOLD_BACK_S),
        (2, hi, HOLD_OUT_S),
        (2, lo, HOLD_BACK_S),
    ] {
        let mut ch = [1500u16; 3];
        ch[axis] = us;
        f.h.rc = Some(rc_input(ch[0], ch[1], throttle_us, ch[2]));
        let want = f.stick_of(us) * max_deg_s[axis];
        let est_deg = |f: &Flight| {
            let e = f.h.core.vehicle().estimate().euler_rad;
            [e.x, e.y, e.z][axis].to_degrees() as f64
        };
        let est0 = est_deg(&f);
        f.fly(RATE_RISE_S, |_| {});
        let (mut sum, mut n) = (0.0, 0usize);
        f.fly(INPUT_S - RATE_RISE_S, |f| {
            sum += f.h.truth().rates_body_rad_s[axis].to_degrees();
            n += 1;
        });
        let got = sum / n.max(1) as f64;
        worst_share = worst_share.max(((got - want) / want).abs());
        hold(&mut f, throttle_us, after_s, &mut h);
        // The stick's rate for INPUT_S: the attitude target (and the estimate that follows it)
        // moves by their product.
        let moved = wrap_deg(est_deg(&f) - est0);
        let share = ((moved - want * INPUT_S) / (want * INPUT_S)).abs();
        if axis < 2 {
            worst_est = worst_est.max(share);
        } else {
            worst_yaw = worst_yaw.max(share);
        }
        let name = ["roll", "pitch", "yaw"][axis];
        r.set(&format!("{name}_{us}_want_deg_s"), want);
        r.set(&format!("{name}_{us}_truth_deg_s"), got);
        r.set(&format!("{name}_{us}_estimate_moved_deg"), moved);
    }
    r.at_most("estimate_angle_error_share", worst_est, RATE_SHARE);
    r.set("estimate_heading_error_share", worst_yaw);
    r.at_most("truth_rate_error_share", worst_share, TRUTH_RATE_SHARE);
    r.at_most("hold_rate_rms_deg_s", h.rate_rms_deg_s, HOLD_RATE_RMS_DEG_S);
    r.at_most("hold_attitude_drift_deg", h.drift_deg, HOLD_ATT_DEG);
    r.set("hold_heading_drift_deg", h.yaw_drift_deg);
    r.set("height_band_m", (h.high_m - alt0).max(alt0 - h.low_m));
    r.require("still hovering", f.h.core.vehicle().vtol_state() == VtolState::Mc);
    r.require("QHOVER accepted", f.mode(FlightMode::QHover));
    f.fly(10.0, |_| {});
    let e = f.h.truth().euler_rad;
    r.at_most(
        "qhover_tilt_deg",
        e[0].to_degrees().abs().max(e[1].to_degrees().abs()),
        QHOVER_LEVEL_DEG,
    );
    r
}
