//! Control-loop cost benchmark: the core flies a hover flight (pre-arm wait, QLOITER take-off to
//! 20 m, hold) against the plant library in one process, and reports how many core steps ran
//! and the core's share of the CPU time. Instruction counts come from running this binary under
//! callgrind (`tests/bench/loop_cost.sh`): wall time on these shared machines is noise, counted
//! instructions are not.
//!
//! `loop-cost [--hold-s S]`; the last line is one JSON object.

use pacflyer_autopilot::modes::FlightMode;
use pacflyer_autopilot::params::ParamId;
use pacflyer_plant::SimConfig;
use pacflyer_testkit::harness::Harness;
use std::time::Instant;

fn main() {
    let mut hold_s = 30.0;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match (a.as_str(), args.next().and_then(|v| v.parse().ok())) {
            ("--hold-s", Some(v)) => hold_s = v,
            _ => {
                eprintln!("usage: loop-cost [--hold-s S]");
                std::process::exit(2);
            }
        }
    }
    let mut h = Harness::new(SimConfig { seed: 1, ..SimConfig::default() });
    let t0 = Instant::now();
    if !h.run_until(30.0, |_| {}, |h| h.core.vehicle().status().prearm_ok) {
        eprintln!("pre-arm checks did not pass");
        std::process::exit(1);
    }
    let now = h.now();
    let v = h.core.vehicle_mut();
    let started = v
        .request_mode(now, FlightMode::QLoiter)
        .map_err(|e| e.to_string())
        .and_then(|_| v.request_arm(now, false).map_err(|e| e.to_string()))
        .and_then(|_| v.request_takeoff(now, 20.0).map_err(|e| e.to_string()));
    if let Err(e) = started {
        eprintln!("take-off refused: {e}");
        std::process::exit(1);
    }
    let steps_before = (h.time_s() / h.step_s).round() as u64;
    h.run_for(hold_s + 15.0, |_| {});
    let sim_s = h.time_s();
    let steps = (sim_s / h.step_s).round() as u64;
    let wall_s = t0.elapsed().as_secs_f64();
    let alt_m = h.estimate().alt_rel_m;
    if (alt_m - 20.0).abs() > 2.0 || !h.core.vehicle().armed() {
        eprintln!("flight went wrong: altitude {alt_m:.1} m, armed {}", h.core.vehicle().armed());
        std::process::exit(1);
    }
    println!(
        "{{\"sim_s\": {sim_s:.2}, \"core_steps\": {steps}, \"airborne_steps\": {}, \"step_s\": {}, \
         \"fast_loop_hz\": {}, \"wall_s\": {wall_s:.3}, \"speedup\": {:.1}}}",
        steps - steps_before,
        h.step_s,
        h.core.params().get(ParamId::SCHED_FAST_HZ),
        sim_s / wall_s
    );
}
