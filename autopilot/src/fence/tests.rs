use super::*;

fn params(types: u8, action: u8) -> Params {
    let mut p = Params::defaults();
    p.set(P::FENCE_ENABLE, 1.0).unwrap();
    p.set(P::FENCE_TYPE, types as f32).unwrap();
    p.set(P::FENCE_ACTION, action as f32).unwrap();
    p
}

fn flying(alt: f32, home_dist: f32, mode: FlightMode) -> Input {
    Input {
        alt_rel_m: Some(alt),
        home_dist_m: Some(home_dist),
        zones: Zones { present: true, ..Zones::default() },
        home: Some((473_977_420, 85_455_940)),
        has_position: true,
        armed: true,
        flying: true,
        landing: false,
        mode,
    }
}

fn t(s: f64) -> Micros {
    Micros((s * 1e6) as u64)
}

#[test]
fn altitude_and_home_circle_breaches_with_status() {
    let p = params(kind::ALT_MAX | kind::CIRCLE, action::RTL);
    let mut f = Fence::new(&p);
    let d = f.check(t(1.0), &p, &flying(99.0, 299.0, FlightMode::QLoiter));
    assert_eq!(d, Decision::default());
    let d = f.check(t(2.0), &p, &flying(101.0, 100.0, FlightMode::QLoiter));
    assert_eq!(d.new_breaches, kind::ALT_MAX);
    assert_eq!(d.action, Some(Action::Rtl));
    let s = f.status();
    assert_eq!((s.breaches, s.breach_count, s.breach_type, s.breach_time_ms), (1, 1, 2, 2000));
    assert!(s.present && s.enabled);
    // Also outside the circle: a second, new breach (the action is not taken again while
    // the vehicle flies RTL).
    f.action_taken(FlightMode::Rtl);
    let d = f.check(t(3.0), &p, &flying(101.0, 301.0, FlightMode::Rtl));
    assert_eq!((d.new_breaches, d.action), (kind::CIRCLE, None));
    assert_eq!(f.status().breach_type, breach_type::BOUNDARY);
    assert_eq!(f.status().breach_count, 2);
    assert!(f.status().mitigating);
    // Back inside both: cleared.
    let d = f.check(t(4.0), &p, &flying(90.0, 250.0, FlightMode::QRtl));
    assert!(d.cleared);
    assert_eq!(f.status().breaches, 0);
}

#[test]
fn pilot_can_fly_away_and_the_action_returns_only_for_a_new_breach() {
    let p = params(kind::POLYGON | kind::ALT_MAX, action::RTL);
    let mut f = Fence::new(&p);
    let mut out = flying(50.0, 0.0, FlightMode::Fbwa);
    out.zones.breached = true;
    assert_eq!(f.check(t(1.0), &p, &out).action, Some(Action::Rtl));
    f.action_taken(FlightMode::Rtl);
    // The pilot takes over in FBWA while still outside: no action, however long.
    for k in 0..10 {
        let d = f.check(t(2.0 + k as f64), &p, &out);
        assert_eq!(d.action, None, "check {k}");
        assert!(!f.status().mitigating);
    }
    // A new kind of breach while outside: acts again.
    let high = Input { alt_rel_m: Some(120.0), ..out };
    let d = f.check(t(20.0), &p, &high);
    assert_eq!((d.new_breaches, d.action), (kind::ALT_MAX, Some(Action::Rtl)));
    // Clear, then breach again: acts again.
    f.check(t(21.0), &p, &flying(50.0, 0.0, FlightMode::Fbwa));
    assert_eq!(f.check(t(22.0), &p, &out).action, Some(Action::Rtl));
}

#[test]
fn report_only_guided_return_point_and_no_action_on_the_ground() {
    let mut p = params(kind::POLYGON, action::REPORT_ONLY);
    let mut out = flying(50.0, 0.0, FlightMode::Auto);
    out.zones.breached = true;
    let mut f = Fence::new(&p);
    let d = f.check(t(1.0), &p, &out);
    assert_eq!((d.new_breaches, d.action), (kind::POLYGON, None));
    // GUIDED: to the return point, half way between floor+margin and ceiling-margin.
    p.set(P::FENCE_ACTION, action::GUIDED as f32).unwrap();
    out.zones.return_point = Some((1, 2));
    let mut f = Fence::new(&p);
    let want = (-10.0 + 2.0 + 100.0 - 2.0) / 2.0;
    assert_eq!(
        f.check(t(1.0), &p, &out).action,
        Some(Action::Guided { lat_e7: 1, lon_e7: 2, alt_rel_m: want })
    );
    // FENCE_RET_ALT overrides; no return point: home.
    p.set(P::FENCE_RET_ALT, 70.0).unwrap();
    out.zones.return_point = None;
    let mut f = Fence::new(&p);
    assert_eq!(
        f.check(t(1.0), &p, &out).action,
        Some(Action::Guided { lat_e7: 473_977_420, lon_e7: 85_455_940, alt_rel_m: 70.0 })
    );
    // Copter's actions report only on a plane.
    p.set(P::FENCE_ACTION, 2.0).unwrap();
    let mut f = Fence::new(&p);
    assert_eq!(f.check(t(1.0), &p, &out).action, None);
    // Disarmed or on the ground: the breach is recorded (pre-arm), never acted on.
    p.set(P::FENCE_ACTION, action::RTL as f32).unwrap();
    let mut f = Fence::new(&p);
    let ground = Input { armed: false, flying: false, ..out };
    let d = f.check(t(1.0), &p, &ground);
    assert_eq!((d.new_breaches, d.action), (kind::POLYGON, None));
    assert_eq!(f.arm_check(true, &p), Some(ArmBlock::Outside));
}

#[test]
fn floor_counts_after_climbing_above_it_and_not_while_landing() {
    let mut p = params(kind::ALT_MIN, action::RTL);
    p.set(P::FENCE_ALT_MIN, 20.0).unwrap();
    let mut f = Fence::new(&p);
    // Taking off below the floor: no breach.
    for (k, alt) in [0.0, 5.0, 15.0, 21.0].into_iter().enumerate() {
        let d = f.check(t(k as f64), &p, &flying(alt, 0.0, FlightMode::QHover));
        assert_eq!(d.new_breaches, 0, "{alt} m");
    }
    // 22 m = floor + margin: armed; then below it.
    f.check(t(5.0), &p, &flying(22.0, 0.0, FlightMode::QHover));
    let d = f.check(t(6.0), &p, &flying(19.0, 0.0, FlightMode::QHover));
    assert_eq!((d.new_breaches, d.action), (kind::ALT_MIN, Some(Action::Rtl)));
    assert_eq!(f.status().breach_type, breach_type::MINALT);
    // Landing: the floor no longer counts, the breach clears.
    let landing = Input { landing: true, ..flying(5.0, 0.0, FlightMode::QLand) };
    assert!(f.check(t(7.0), &p, &landing).cleared);
    // The floor is not an arming fence.
    assert_eq!(f.arm_check(true, &p), None);
    // Disarming resets the floor.
    let ground = Input { armed: false, flying: false, ..flying(0.0, 0.0, FlightMode::QHover) };
    f.check(t(8.0), &p, &ground);
    assert_eq!(f.check(t(9.0), &p, &flying(10.0, 0.0, FlightMode::QHover)).new_breaches, 0);
}

#[test]
fn enable_by_parameter_and_command() {
    let mut p = params(kind::ALT_MAX, action::RTL);
    p.set(P::FENCE_ENABLE, 0.0).unwrap();
    let mut f = Fence::new(&p);
    let high = flying(150.0, 0.0, FlightMode::QLoiter);
    assert_eq!(f.check(t(1.0), &p, &high).new_breaches, 0);
    assert!(!f.status().enabled);
    assert_eq!(f.arm_check(false, &p), None);
    // DO_FENCE_ENABLE 1: on without touching FENCE_ENABLE.
    f.handle_enable(1.0).unwrap();
    assert_eq!(f.check(t(2.0), &p, &high).new_breaches, kind::ALT_MAX);
    assert_eq!(p.get(P::FENCE_ENABLE), 0.0);
    // Off: the breach clears.
    f.handle_enable(0.0).unwrap();
    assert!(f.check(t(3.0), &p, &high).cleared);
    assert_eq!(f.handle_enable(3.0), Err(BadEnable));
    assert_eq!(f.handle_enable(0.5), Err(BadEnable));
    // Setting the parameter switches it too.
    p.set(P::FENCE_ENABLE, 1.0).unwrap();
    assert_eq!(f.check(t(4.0), &p, &high).new_breaches, kind::ALT_MAX);
    // Without a position the horizontal fences cannot be checked: no arming.
    p.set(P::FENCE_TYPE, kind::POLYGON as f32).unwrap();
    assert_eq!(f.arm_check(false, &p), Some(ArmBlock::NoPosition));
    // DO_FENCE_ENABLE 2: the floor off.
    p.set(P::FENCE_TYPE, kind::ALT_MIN as f32).unwrap();
    p.set(P::FENCE_ALT_MIN, 20.0).unwrap();
    f.check(t(5.0), &p, &flying(30.0, 0.0, FlightMode::QLoiter));
    f.handle_enable(2.0).unwrap();
    assert_eq!(f.check(t(6.0), &p, &flying(10.0, 0.0, FlightMode::QLoiter)).new_breaches, 0);
}

#[test]
fn check_rate() {
    let p = params(kind::ALT_MAX, action::RTL);
    let mut f = Fence::new(&p);
    assert!(f.due(t(1.0)));
    assert!(!f.due(t(1.2)));
    assert!(f.due(t(1.34)));
}
