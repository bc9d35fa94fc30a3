//! Scenario runner: `scenario list`, `scenario run NAME [--csv FILE] [--seed N] [--verbose]`;
//! `--gps-tau S` sets the plant GPS error's correlation time (default 30 s from the airframe
//! file; 0.2 makes it white), `--judge-truth` judges hover-takeoff-land's 1 m in truth.
//! The last line of output is one JSON object with the figures of merit and "pass"; the exit
//! status is 0 on pass, 1 on fail, 2 on bad usage.

use pacflyer_plant::server::bench::thread_cpu_s;
use pacflyer_testkit::harness;
use pacflyer_tests::scenarios::{self, Options, NAMES};

fn usage() -> ! {
    eprintln!("usage: scenario list | scenario run NAME [--csv FILE] [--seed N] [--gps-tau S] [--judge-truth] [--verbose]");
    std::process::exit(2);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("list") => {
            for n in NAMES {
                println!("{n}");
            }
            for n in pacflyer_tests::scenarios_cruise::NAMES {
                println!("{n}");
            }
            for n in pacflyer_tests::scenarios_vtol::NAMES {
                println!("{n}");
            }
        }
        Some("run") => {
            let Some(name) = args.get(1) else { usage() };
            let mut opts = Options::default();
            let mut i = 2;
            while i < args.len() {
                match args[i].as_str() {
                    "--csv" => {
                        i += 1;
                        opts.csv = Some(args.get(i).unwrap_or_else(|| usage()).into());
                    }
                    "--seed" => {
                        i += 1;
                        opts.seed = Some(
                            args.get(i).and_then(|s| s.parse().ok()).unwrap_or_else(|| usage()),
                        );
                    }
                    "--gps-tau" => {
                        i += 1;
                        opts.gps_error_tau_s = Some(
                            args.get(i).and_then(|s| s.parse().ok()).unwrap_or_else(|| usage()),
                        );
                    }
                    "--judge-truth" => opts.judge_truth = true,
                    "--verbose" | "-v" => opts.verbose = true,
                    _ => usage(),
                }
                i += 1;
            }
            let started = std::time::Instant::now();
            let cpu0 = thread_cpu_s();
            let Some(mut report) = scenarios::run(name, &opts) else {
                eprintln!("unknown scenario {name}; try `scenario list`");
                std::process::exit(2);
            };
            for (k, v) in &report.figures {
                println!("{k:>24} = {v:.4}");
            }
            for f in &report.failures {
                println!("FAILED: {f}");
            }
            // Speed: every harness step of the run (simulated) against the wall clock and
            // this thread's CPU time (the scenarios run on the calling thread).
            let wall_s = started.elapsed().as_secs_f64();
            let sim_s = harness::simulated_s_total();
            report.set("simulated_s", sim_s);
            report.set("wall_s", wall_s);
            report.set("sim_s_per_wall_s", sim_s / wall_s);
            if let (Some(a), Some(b)) = (cpu0, thread_cpu_s()) {
                report.set("sim_s_per_cpu_s", sim_s / (b - a));
            }
            println!("{:>24} = {:.2}", "wall_time_s", wall_s);
            println!("{:>24} = {:.1}", "sim_s_per_wall_s", sim_s / wall_s);
            println!("{}", report.to_json());
            std::process::exit(if report.pass { 0 } else { 1 });
        }
        _ => usage(),
    }
}
