//! The pilot's fixed-wing attitude modes side by side, and TAKEOFF: ArduPlane's FBWA (the
//! stick is a bank angle), STABILIZE (the stick is surface, the levelling added) and ACRO
//! (the stick is a rate, the attitude held with it centred), flown from the same cruise with
//! the same roll stick; and TAKEOFF from the ground to its loiter. Judged on the plant's truth.

use crate::report::Report;
use crate::scenarios_cruise::start_cruise_north_200;
use crate::scenarios_vtol::{Flight, STALL_M_S};
use pacflyer_autopilot::flight::takeoff::TKOFF_DIST_M;
use pacflyer_autopilot::flight::{LandedState, VtolState};
use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::ParamId as P;
use pacflyer_testkit::harness::rc_input;

scenario_table! {
    |seed|
    "cruise-stick-modes" => cruise_stick_modes(seed),
    "vtol-takeoff-mode" => vtol_takeoff_mode(seed),
    "vtol-takeoff-mode-air" => vtol_takeoff_mode_air(seed),
    "cruise-takeoff-mode" => cruise_takeoff_mode(seed),
}

/// The roll stick of the attitude phases, us (a quarter of the way out past the dead zone).
const ROLL_STICK_US: u16 = 1650;
/// FBWA's bank against its target (stick x ROLL_LIMIT_DEG), deg (assumed: the cruise roll
/// loop's steady error with its small integrator).
const FBWA_BANK_ERR_DEG: f64 = 2.0;
/// Sticks centred: wings level within this after the settling time, deg.
const LEVEL_DEG: f64 = 3.0;
/// STABILIZE banks at least this much further than FBWA for the same stick, deg: its stick
/// is surface (ArduPlane: only the levelling limits the bank), FBWA's a bank angle.
const STABILIZE_MORE_DEG: f64 = 5.0;
/// ACRO with the sticks centred holds the bank (estimated) of the release within this, deg.
const ACRO_HOLD_DEG: f64 = 3.0;
/// ACRO's roll rate against stick x ACRO_ROLL_RATE, share of the demand (assumed).
const ACRO_RATE_SHARE: f64 = 0.3;
/// TAKEOFF: the horizontal drift in the vertical climb, m (as hover-takeoff-land's 1 m,
/// judged in truth with the GPS error's 2 m on top).
const TKOFF_DRIFT_M: f64 = 3.0;
/// TAKEOFF's loiter: the radius and height against WP_LOITER_RAD and TKOFF_ALT, m (the
/// loiter scenario's bounds: cruise-loiter).
const TKOFF_RADIUS_M: f64 = 15.0;
const TKOFF_HEIGHT_M: f64 = 5.0;

fn roll_deg(f: &Flight) -> f64 {
    f.h.truth().euler_rad[0].to_degrees()
}

fn est_roll_deg(f: &Flight) -> f64 {
    (f.h.estimate().euler_rad.x as f64).to_degrees()
}

/// cruise-stick-modes: from cruise at 200 m (throttle stick at the trim), each of FBWA,
/// STABILIZE and ACRO: sticks centred, then the roll stick at [`ROLL_STICK_US`]: FBWA for 8 s
/// (the bank over the last 3 s against stick x ROLL_LIMIT_DEG), centred 8 s (level);
/// STABILIZE the same (a steeper bank, level again); ACRO the stick for 1 s (the roll rate
/// of its second half against stick x ACRO_ROLL_RATE), centred 1 s (the stop) and 5 s (the
/// bank held), the stick the other way
/// for 1 s, centred 3 s, FBWA.
pub fn cruise_stick_modes(seed: u64) -> Report {
    let mut r = Report::new("cruise-stick-modes");
    let Some((mut f, _est, trim)) = start_cruise_north_200(&mut r, seed) else {
        return r;
    };
    let thr = trim.channels_us[2];
    let stick = |roll_us: u16| rc_input(roll_us, 1500, thr, 1500);
    let s = f.stick_of(ROLL_STICK_US);
    let mut v_min = f64::MAX;
    let mut alt_min = f64::MAX;
    // `secs` with the roll stick at `us`: the mean bank over the last `tail_s`.
    let mut hold = |f: &mut Flight, us: u16, secs: f64, tail_s: f64| {
        f.h.rc = Some(stick(us));
        let t0 = f.h.time_s();
        let (mut sum, mut n) = (0.0, 0.0);
        f.fly(secs, |f| {
            let t = f.h.truth();
            v_min = v_min.min(t.airspeed_m_s);
            alt_min = alt_min.min(-t.position_ned_m[2]);
            if f.h.time_s() - t0 >= secs - tail_s {
                sum += t.euler_rad[0].to_degrees();
                n += 1.0;
            }
        });
        sum / f64::max(n, 1.0)
    };

    f.h.rc = Some(stick(1500));
    r.require("FBWA accepted", f.mode(FlightMode::Fbwa));
    hold(&mut f, 1500, 10.0, 1.0);
    let limit = f.h.core.params().get(P::ROLL_LIMIT_DEG) as f64;
    let fbwa = hold(&mut f, ROLL_STICK_US, 8.0, 3.0);
    r.set("fbwa_bank_deg", fbwa);
    r.at_most("fbwa_bank_err_deg", (fbwa - s * limit).abs(), FBWA_BANK_ERR_DEG);
    hold(&mut f, 1500, 8.0, 1.0);
    r.at_most("fbwa_level_deg", roll_deg(&f).abs(), LEVEL_DEG);

    r.require("STABILIZE accepted", f.mode(FlightMode::Stabilize));
    hold(&mut f, 1500, 5.0, 1.0);
    let stab = hold(&mut f, ROLL_STICK_US, 8.0, 3.0);
    r.set("stabilize_bank_deg", stab);
    r.at_least("stabilize_bank_over_fbwa_deg", stab - fbwa, STABILIZE_MORE_DEG);
    hold(&mut f, 1500, 8.0, 1.0);
    r.at_most("stabilize_level_deg", roll_deg(&f).abs(), LEVEL_DEG);

    r.require("ACRO accepted", f.mode(FlightMode::Acro));
    r.require("ACRO is fixed-wing", f.h.core.vehicle().vtol_state() == VtolState::Fw);
    hold(&mut f, 1500, 3.0, 1.0);
    hold(&mut f, ROLL_STICK_US, 0.5, 0.0);
    let mid = roll_deg(&f);
    hold(&mut f, ROLL_STICK_US, 0.5, 0.0);
    let released = roll_deg(&f);
    let rate = f.h.core.params().get(P::ACRO_ROLL_RATE) as f64;
    // The rate over the stick's second half second (the first spins the roll up).
    let got = (released - mid) / 0.5;
    r.set("acro_roll_rate_deg_s", got);
    r.at_most("acro_rate_err_share", (got - s * rate).abs() / (s * rate), ACRO_RATE_SHARE);
    // Released: the roll stops within a second (reported), then the bank is held.
    f.h.rc = Some(stick(1500));
    f.fly(1.0, |_| {});
    let held = roll_deg(&f);
    r.set("acro_release_bank_deg", released);
    r.set("acro_stop_overshoot_deg", held - released);
    // Judged on the estimate: the controller holds what it sees; in a 35 deg turn the
    // estimate's roll is about 6 deg under the truth and that error moves (the truth's
    // drift is reported; autopilot/OPEN-WORK.md).
    let held_est = est_roll_deg(&f);
    let (mut dev, mut truth_dev): (f64, f64) = (0.0, 0.0);
    f.fly(5.0, |f| {
        dev = dev.max((est_roll_deg(f) - held_est).abs());
        truth_dev = truth_dev.max((roll_deg(f) - held).abs());
    });
    r.set("acro_held_bank_deg", held);
    r.set("acro_hold_truth_dev_deg", truth_dev);
    r.at_most("acro_hold_dev_deg", dev, ACRO_HOLD_DEG);
    hold(&mut f, 3000 - ROLL_STICK_US, 1.0, 0.0);
    hold(&mut f, 1500, 3.0, 1.0);
    r.set("acro_final_bank_deg", roll_deg(&f));
    r.require("FBWA again", f.mode(FlightMode::Fbwa));
    hold(&mut f, 1500, 8.0, 1.0);
    r.at_most("final_level_deg", roll_deg(&f).abs(), LEVEL_DEG);
    r.set("min_alt_m", alt_min);
    r.at_least("min_airspeed_m_s", v_min, STALL_M_S);
    r
}

/// vtol-takeoff-mode: TKOFF_ALT 30 m; converged on the ground, TAKEOFF chosen and armed: the
/// vertical climb (drift judged), the forward transition at 30 m, and the loiter about the
/// point TKOFF_DIST ahead of where it stood, along the heading it stood at: the radius and
/// height over 30 s once on the circle against WP_LOITER_RAD and TKOFF_ALT.
pub fn vtol_takeoff_mode(seed: u64) -> Report {
    takeoff_mode(Report::new("vtol-takeoff-mode"), seed, false)
}

/// vtol-takeoff-mode-air: as vtol-takeoff-mode, but TAKEOFF is chosen hovering at 10 m in
/// QLOITER (a QLOITER take-off): the climb from there to TKOFF_ALT above home, the rest alike.
pub fn vtol_takeoff_mode_air(seed: u64) -> Report {
    takeoff_mode(Report::new("vtol-takeoff-mode-air"), seed, true)
}

fn takeoff_mode(mut r: Report, seed: u64, from_air: bool) -> Report {
    let mut f = Flight::new(seed);
    f.h.core.params_mut().set(P::TKOFF_ALT, 30.0).expect("in range");
    r.require("pre-arm", f.until(30.0, |_| {}, |f| f.h.core.vehicle().status().prearm_ok));
    let ground = f.alt_m();
    if from_air {
        r.require("QLOITER take-off", f.take_off(FlightMode::QLoiter, 10.0));
        f.fly(3.0, |_| {});
    }
    let t = f.h.truth();
    let (n0, e0, yaw0) = (t.position_ned_m[0], t.position_ned_m[1], t.euler_rad[2]);
    r.require("TAKEOFF accepted", f.mode(FlightMode::Takeoff));
    if !from_air {
        let now = f.h.now();
        r.require("armed in TAKEOFF", f.h.core.vehicle_mut().request_arm(now, false).is_ok());
    }
    let mut drift: f64 = 0.0;
    let climbed = f.until(
        40.0,
        |f| {
            if f.h.core.vehicle().vtol_state() == VtolState::Mc {
                drift = drift.max(f.horizontal_m((n0, e0)));
            }
        },
        |f| f.h.core.vehicle().vtol_state() != VtolState::Mc,
    );
    r.require("transition after the climb", climbed);
    r.set("transition_at_s", f.h.time_s());
    r.at_most("climb_drift_m", drift, TKOFF_DRIFT_M);
    r.at_most("transition_height_err_m", (f.alt_m() - ground - 30.0).abs(), 1.0);
    r.require("in FW", f.until_vtol_state(VtolState::Fw, 20.0));
    r.require("in the air", f.h.core.vehicle().landed_state() == LandedState::InAir);
    let centre = (n0 + TKOFF_DIST_M as f64 * yaw0.cos(), e0 + TKOFF_DIST_M as f64 * yaw0.sin());
    let rad = f.h.core.params().get(P::WP_LOITER_RAD) as f64;
    // Out to the circle and settled on it (a full turn takes about 20 s).
    f.fly(40.0, |_| {});
    let (mut r_err, mut h_err, mut v_min): (f64, f64, f64) = (0.0, 0.0, f64::MAX);
    f.fly(30.0, |f| {
        r_err = r_err.max((f.horizontal_m(centre) - rad).abs());
        h_err = h_err.max((f.alt_m() - ground - 30.0).abs());
        v_min = v_min.min(f.h.truth().airspeed_m_s);
    });
    r.at_most("loiter_radius_err_m", r_err, TKOFF_RADIUS_M);
    r.at_most("loiter_height_err_m", h_err, TKOFF_HEIGHT_M);
    r.at_least("loiter_min_airspeed_m_s", v_min, STALL_M_S);
    r.require("still TAKEOFF", f.h.core.vehicle().mode() == FlightMode::Takeoff);
    r
}

/// cruise-takeoff-mode: TAKEOFF entered on the wing at home's height (the air start arms at
/// 200 m: home is there), below TKOFF_ALT (50 m): ArduPlane's rule, a climb to TKOFF_ALT above
/// home on the loiter about the point TKOFF_DIST ahead along the ground course; judged over
/// 30 s from 60 s after the entry, as vtol-takeoff-mode's loiter; the climb's lowest height
/// against the entry's (the airspeed it fell to and whether Q-assist came reported).
pub fn cruise_takeoff_mode(seed: u64) -> Report {
    let mut r = Report::new("cruise-takeoff-mode");
    let Some((mut f, _est, trim)) = start_cruise_north_200(&mut r, seed) else {
        return r;
    };
    f.h.rc = Some(rc_input(1500, 1500, trim.channels_us[2], 1500));
    f.fly(4.0, |_| {});
    let t = f.h.truth();
    let (n0, e0, alt0) = (t.position_ned_m[0], t.position_ned_m[1], f.alt_m());
    let course = t.velocity_ned_m_s[1].atan2(t.velocity_ned_m_s[0]);
    r.require("TAKEOFF accepted", f.mode(FlightMode::Takeoff));
    r.require("still FW", f.h.core.vehicle().vtol_state() == VtolState::Fw);
    let p = f.h.core.params();
    let (alt, rad) = (p.get(P::TKOFF_ALT) as f64, p.get(P::WP_LOITER_RAD) as f64);
    let centre = (n0 + TKOFF_DIST_M as f64 * course.cos(), e0 + TKOFF_DIST_M as f64 * course.sin());
    // The climb: the navigator pitches up to its limit with no energy control, the airspeed
    // falls under Q_ASSIST_SPEED and the rotors help (reported; autopilot/OPEN-WORK.md).
    let (mut v_min, mut low) = (f64::MAX, f64::MAX);
    let mut assisted = false;
    f.fly(60.0, |f| {
        v_min = v_min.min(f.h.truth().airspeed_m_s);
        low = low.min(f.alt_m());
        assisted |= f.h.core.vehicle().vtol_state() != VtolState::Fw;
    });
    r.set("climb_min_airspeed_m_s", v_min);
    r.set("climb_assisted", if assisted { 1.0 } else { 0.0 });
    r.at_least("climb_height_kept_m", low - alt0, -TKOFF_HEIGHT_M);
    // Home is where the air start armed, at 200 m.
    let (mut r_err, mut h_err, mut v_loiter): (f64, f64, f64) = (0.0, 0.0, f64::MAX);
    f.fly(30.0, |f| {
        r_err = r_err.max((f.horizontal_m(centre) - rad).abs());
        h_err = h_err.max((f.alt_m() - 200.0 - alt).abs());
        v_loiter = v_loiter.min(f.h.truth().airspeed_m_s);
    });
    r.at_most("loiter_radius_err_m", r_err, TKOFF_RADIUS_M);
    r.at_most("loiter_height_err_m", h_err, TKOFF_HEIGHT_M);
    r.at_least("loiter_min_airspeed_m_s", v_loiter, STALL_M_S);
    r.require("still TAKEOFF", f.h.core.vehicle().mode() == FlightMode::Takeoff);
    r
}
