//! Q-assist's angle and height triggers (ArduPlane Q_ASSIST_ANGLE, Q_ASSIST_ALT;
//! `autopilot/src/flight/assist.rs`), flown in FBWA from the cruise air start of
//! [`crate::scenarios_cruise`]: each trigger fires and the rotors bring the aircraft back,
//! and commanded manoeuvres at the limits with both triggers armed do not fire them. The
//! airspeed trigger is cruise-assist's.

use crate::report::Report;
use crate::scenarios_cruise::{centred, cruise_config, pulse, start_cruise};
use crate::scenarios_vtol::Flight;
use pacflyer_autopilot::flight::assist::ENVELOPE_MARGIN_DEG;
use pacflyer_autopilot::flight::VtolState;
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::ParamId as P;
use pacflyer_testkit::harness::{rc_input, GcsLink};

scenario_table! {
    |seed|
    "cruise-assist-angle" => cruise_assist_angle(seed),
    "cruise-assist-alt" => cruise_assist_alt(seed),
    "cruise-assist-quiet" => cruise_assist_quiet(seed),
}

/// Plant time of the angle scenario's upset: the air start (6 s) and 14 s of FBWA to settle.
const UPSET_S: f64 = 20.0;
/// The upset: a roll torque just over what the ailerons hold at 20 m/s (a 29 N m torque
/// settles at 40 deg of bank, inside ROLL_LIMIT_DEG + 5 deg; this one goes past it), for
/// this long, N m and s.
const UPSET_TORQUE_NM: f64 = 33.0;
const UPSET_S_LONG: f64 = 10.0;
/// cruise-assist-angle's bounds: "Angle assist" this long after the true roll crossed the
/// envelope: Q_ASSIST_DELAY and the attitude estimate's lag behind the truth (assumed 0.25
/// s), s; the longest spell past the envelope after the text, s (the rotors tilt up in
/// 1.75 s and need about as long again to roll it back with the torque still on).
const ANGLE_TEXT_S: f64 = 0.75;
const ANGLE_BACK_INSIDE_S: f64 = 4.0;
/// How far past the envelope the true roll may sit and still count as back inside for that
/// bound, deg: the trigger sees the estimate, whose roll in a held 35 deg bank is within
/// about 0.5 deg of the truth (assumed 1 deg: the accelerometer's bias and the sideslip of
/// an uncoordinated bank). Once the assistance has cleared, the torque still on holds the
/// wing alone at the envelope's edge (seed 4: 35.3 deg true, 34.8-35.0 estimated, under the
/// trigger for the rest of the torque).
const ANGLE_EST_TOL_DEG: f64 = 1.0;

/// The height trigger's setting in cruise-assist-alt, m above home (home on the ground).
const ASSIST_ALT_M: f64 = 50.0;
/// cruise-assist-alt's bounds: the lowest height below Q_ASSIST_ALT (the descent's 3 m/s for
/// Q_ASSIST_DELAY and the 1.75 s the rotors take to tilt up, less what they climb), m.
const ALT_UNDERSHOOT_M: f64 = 10.0;

fn deg(r: f64) -> f64 {
    r.to_degrees()
}

/// FBWA with centred sticks after the cruise air start at `alt_m`, a ground station listening;
/// the trim sticks' throttle.
fn fbwa_cruise(r: &mut Report, seed: u64, alt_m: f64, upset: bool) -> Option<(Flight, u16)> {
    let d = if upset {
        vec![pulse(UPSET_S, UPSET_S_LONG, [UPSET_TORQUE_NM, 0.0, 0.0])]
    } else {
        vec![]
    };
    let (mut f, _est, trim) = start_cruise(r, cruise_config(seed, alt_m, 0.0, d), alt_m, None)?;
    if !f.mode(FlightMode::Fbwa) {
        r.require("FBWA", false);
        return None;
    }
    f.h.rc = Some(centred(&trim));
    f.gcs = Some(GcsLink::new());
    Some((f, trim.channels_us[2]))
}

/// What one upset showed.
struct Upset {
    peak_roll_deg: f64,
    alt_loss_m: f64,
    /// Seconds the roll spent past the envelope (ROLL_LIMIT_DEG + 5 deg) in all, and after
    /// "Angle assist" until its last exit from `ANGLE_EST_TOL_DEG` past it.
    outside_s: f64,
    back_inside_s: f64,
    /// Seconds from the roll crossing the envelope to "Angle assist".
    text_s: f64,
    back_in_fw: bool,
}

fn fly_upset(r: &mut Report, seed: u64, assist: bool) -> Option<Upset> {
    let (mut f, _) = fbwa_cruise(r, seed, 200.0, true)?;
    if !assist {
        f.h.core.params_mut().set(P::Q_ASSIST_ANGLE, 0.0).expect("in range");
    }
    let p = f.h.core.params();
    let envelope = (p.get(P::ROLL_LIMIT_DEG) + ENVELOPE_MARGIN_DEG) as f64;
    f.fly(UPSET_S - f.h.time_s(), |_| {});
    let alt0 = f.alt_m();
    let mut u = Upset {
        peak_roll_deg: 0.0,
        alt_loss_m: 0.0,
        outside_s: 0.0,
        back_inside_s: 0.0,
        text_s: f64::INFINITY,
        back_in_fw: false,
    };
    let (mut crossed_s, mut last_out_s) = (None, None);
    let mut left_fw = false;
    f.fly(UPSET_S_LONG + 20.0, |f| {
        let t = f.h.time_s();
        let roll = deg(f.h.truth().euler_rad[0]).abs();
        u.peak_roll_deg = u.peak_roll_deg.max(roll);
        u.alt_loss_m = u.alt_loss_m.max(alt0 - f.alt_m());
        if roll > envelope {
            crossed_s.get_or_insert(t);
            u.outside_s += f.h.step_s;
        }
        if roll > envelope + ANGLE_EST_TOL_DEG {
            last_out_s = Some(t);
        }
        let st = f.h.core.vehicle().vtol_state();
        left_fw |= st != VtolState::Fw;
        u.back_in_fw = left_fw && st == VtolState::Fw;
    });
    if let Some(c) = crossed_s {
        u.text_s = f.said_after("Angle assist", c);
        u.back_inside_s = (last_out_s.unwrap_or(c) - (c + u.text_s)).max(0.0);
    }
    Some(u)
}

/// cruise-assist-angle: level FBWA at 200 m, then a 33 N m roll torque for 10 s, more than
/// the ailerons hold, rolls the aircraft past ROLL_LIMIT_DEG + 5 deg and Q_ASSIST_ANGLE off
/// its wings-level reference: "Angle assist", the rotors tilt up and help roll it back inside
/// the envelope with the torque still on, and once the trigger has been clear for twice
/// Q_ASSIST_DELAY the flight is back in FW. The same upset with Q_ASSIST_ANGLE 0 is reported
/// beside it: the wing alone comes back as soon, diving, and loses 2-3 m less (the rotors'
/// 0.45 m roll arm gives about a third of the ailerons' authority at 20 m/s, and the cruise
/// throttle fades out as they come in: autopilot/OPEN-WORK.md).
pub fn cruise_assist_angle(seed: u64) -> Report {
    let mut r = Report::new("cruise-assist-angle");
    let Some(on) = fly_upset(&mut r, seed, true) else {
        return r;
    };
    let Some(off) = fly_upset(&mut r, seed, false) else {
        return r;
    };
    r.set("peak_roll_deg", on.peak_roll_deg);
    r.at_most("angle_assist_after_crossing_s", on.text_s, ANGLE_TEXT_S);
    r.at_most("back_inside_envelope_after_assist_s", on.back_inside_s, ANGLE_BACK_INSIDE_S);
    r.require("back in FW after the assistance", on.back_in_fw);
    r.set("outside_envelope_s", on.outside_s);
    r.set("alt_loss_m", on.alt_loss_m);
    r.set("unassisted_peak_roll_deg", off.peak_roll_deg);
    r.set("unassisted_outside_envelope_s", off.outside_s);
    r.set("unassisted_alt_loss_m", off.alt_loss_m);
    r
}

/// cruise-assist-alt: Q_ASSIST_ALT 50 m with home on the ground; FBWA at 80 m, the throttle
/// closed and the nose pushed down (about 3 m/s of sink). Below 50 m for Q_ASSIST_DELAY: "Alt
/// assist", the pilot centres the sticks, the rotors lift the aircraft back over Q_ASSIST_ALT
/// and, clear of it for twice the delay, the flight is back in FW above it.
pub fn cruise_assist_alt(seed: u64) -> Report {
    let mut r = Report::new("cruise-assist-alt");
    let Some((mut f, throttle)) = fbwa_cruise(&mut r, seed, 80.0, false) else {
        return r;
    };
    arm_alt_assist(&mut f);
    f.fly(6.0, |_| {});
    f.h.rc = Some(rc_input(1500, 1300, 1000, 1500));
    let t0 = f.h.time_s();
    let mut crossed_s = None;
    let fired = f.until(
        60.0,
        |f| {
            if f.alt_m() < ASSIST_ALT_M && crossed_s.is_none() {
                crossed_s = Some(f.h.time_s());
            }
        },
        |f| f.said_after("Alt assist", t0).is_finite(),
    );
    r.require("Alt assist", fired);
    let crossed = crossed_s.unwrap_or(t0);
    r.set("alt_assist_after_crossing_s", f.said_after("Alt assist", crossed));
    // The pilot lets go once the rotors come in.
    f.h.rc = Some(rc_input(1500, 1500, throttle, 1500));
    let mut low = f.alt_m();
    let mut left_fw = false;
    let mut back_s = f64::INFINITY;
    f.fly(30.0, |f| {
        low = low.min(f.alt_m());
        let st = f.h.core.vehicle().vtol_state();
        left_fw |= st != VtolState::Fw;
        if left_fw && st == VtolState::Fw && back_s.is_infinite() {
            back_s = f.h.time_s() - crossed;
        }
    });
    r.at_least("lowest_height_m", low, ASSIST_ALT_M - ALT_UNDERSHOOT_M);
    r.require("back in FW", f.h.core.vehicle().vtol_state() == VtolState::Fw && left_fw);
    r.set("back_in_fw_after_crossing_s", back_s);
    r.at_least("final_height_m", f.alt_m(), ASSIST_ALT_M);
    r
}

/// The height trigger armed: Q_ASSIST_ALT `ASSIST_ALT_M` above home, and home on the ground
/// below the air start (the air start arms at its height, so home is there), at the plant's
/// origin.
fn arm_alt_assist(f: &mut Flight) {
    let o = f.h.sim.config().origin;
    let now = f.h.now();
    f.h.core.vehicle_mut().set_home(
        now,
        (o.lat_deg * 1e7).round() as i32,
        (o.lon_deg * 1e7).round() as i32,
        o.alt_msl_m as f32,
    );
    f.h.core.params_mut().set(P::Q_ASSIST_ALT, ASSIST_ALT_M as f32).expect("in range");
}

/// cruise-assist-quiet: both triggers armed (Q_ASSIST_ALT 50 m, home on the ground), FBWA at
/// 100 m flown as a pilot does: full roll each way for 8 s (a turn at ROLL_LIMIT_DEG), half
/// nose-up and half nose-down at the trim throttle for 3 s each, centred between (a longer
/// full pull-up bleeds the airspeed under Q_ASSIST_SPEED, rightly). No assistance starts and the flight stays
/// in FW: a manoeuvre the envelope allows is not an upset.
pub fn cruise_assist_quiet(seed: u64) -> Report {
    let mut r = Report::new("cruise-assist-quiet");
    let Some((mut f, throttle)) = fbwa_cruise(&mut r, seed, 100.0, false) else {
        return r;
    };
    arm_alt_assist(&mut f);
    f.fly(4.0, |_| {});
    let t0 = f.h.time_s();
    let (mut roll_max, mut pitch_max, mut pitch_min, mut low) =
        (0.0f64, f64::MIN, f64::MAX, f64::MAX);
    let mut left_fw = false;
    for (roll_us, pitch_us, secs) in [
        (2000, 1500, 8.0),
        (1500, 1500, 6.0),
        (1000, 1500, 8.0),
        (1500, 1500, 6.0),
        (1500, 1750, 3.0),
        (1500, 1500, 6.0),
        (1500, 1250, 3.0),
        (1500, 1500, 8.0),
    ] {
        f.h.rc = Some(rc_input(roll_us, pitch_us, throttle, 1500));
        f.fly(secs, |f| {
            let e = f.h.truth().euler_rad;
            roll_max = roll_max.max(deg(e[0]).abs());
            pitch_max = pitch_max.max(deg(e[1]));
            pitch_min = pitch_min.min(deg(e[1]));
            low = low.min(f.alt_m());
            left_fw |= f.h.core.vehicle().vtol_state() != VtolState::Fw;
        });
    }
    r.set("max_roll_deg", roll_max);
    r.set("max_pitch_deg", pitch_max);
    r.set("min_pitch_deg", pitch_min);
    r.set("lowest_height_m", low);
    for text in ["Angle assist", "Alt assist", "Assist: airspeed low"] {
        r.require(&format!("no {text}"), f.said_after(text, t0).is_infinite());
    }
    r.require("stayed in FW", !left_fw);
    r
}
