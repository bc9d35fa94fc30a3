//! Scenario runner:
//!
//! - `scenario list`
//! - `scenario run NAME [--csv FILE] [--seed N] [--gps-tau S] [--judge-truth] [--verbose]
//!   [VARIATION...]`: one flight; `--gps-tau S` sets the plant GPS error's correlation time
//!   (default 30 s from the airframe file; 0.2 makes it white), `--judge-truth` judges
//!   hover-takeoff-land's 1 m in truth. VARIATION: a campaign's axes as options (`--wind-speed
//!   M_S`, `--wind-from DEG`, `--turbulence M_S`, `--mass-delta KG`, `--cog-x M`, `--cog-z M`,
//!   `--battery-charge F`, `--param NAME=VALUE`, `--pulse START,DUR,TX,TY,TZ[,FX,FY,FZ]`,
//!   `--gps-outage START,DUR`). The last line of output is one JSON object with the figures of
//!   merit and "pass"; the exit status is 0 on pass, 1 on fail, 2 on bad usage.
//! - `scenario campaign FILE --out DIR [--jobs N] [--shard I/N] [--no-report]` or with
//!   `--slurm [--shards N] [--cpus-per-task C] [--partition P] [--time LIMIT]`: every run of
//!   the campaign file (tests/src/campaign.rs), resumed from DIR/runs.jsonl; exit 0 when every
//!   run passed, 1 when some failed, 2 on bad usage or input, 3 when shards failed twice.
//! - `scenario report --out DIR [--seeds N] [--jobs N] [--quick] [--only NAME,...]`: the thesis
//!   report: every scenario over seeds 1-N (10; `--quick`: 1) on all cores, DIR/report.md with
//!   the thesis's figures drawn like-for-like (PNG) and the plant's trim table
//!   (tests/src/thesis_report.rs).
//! - `scenario report DIR`: a campaign's report, DIR/report.md and the figures from
//!   DIR/runs.jsonl.

use pacflyer_plant::server::bench::thread_cpu_s;
use pacflyer_testkit::harness;
use pacflyer_testkit::harness::Variation;
use pacflyer_tests::campaign::{self, Campaign};
use pacflyer_tests::scenarios::Options;
use pacflyer_tests::slurm::{self, SlurmOptions};
use std::path::PathBuf;

fn usage() -> ! {
    eprintln!(
        "usage: scenario list\n\
         \x20      scenario run NAME [--csv FILE] [--seed N] [--gps-tau S] [--judge-truth] [--verbose]\n\
         \x20           [--wind-speed M_S] [--wind-from DEG] [--turbulence M_S] [--mass-delta KG]\n\
         \x20           [--cog-x M] [--cog-z M] [--battery-charge F] [--param NAME=VALUE]...\n\
         \x20           [--pulse START,DUR,TX,TY,TZ[,FX,FY,FZ]]... [--gps-outage START,DUR]...\n\
         \x20      scenario campaign FILE --out DIR [--jobs N] [--shard I/N] [--no-report]\n\
         \x20      scenario campaign FILE --out DIR --slurm [--shards N] [--cpus-per-task C]\n\
         \x20           [--partition P] [--time LIMIT]\n\
         \x20      scenario report --out DIR [--seeds N] [--jobs N] [--quick] [--only NAME,...]\n\
         \x20      scenario report DIR"
    );
    std::process::exit(2);
}

fn bad(msg: &str) -> ! {
    eprintln!("scenario: {msg}");
    std::process::exit(2);
}

fn value<'a>(args: &'a [String], i: &mut usize) -> &'a str {
    *i += 1;
    args.get(*i).map(String::as_str).unwrap_or_else(|| usage())
}

fn number<T: std::str::FromStr>(args: &[String], i: &mut usize) -> T {
    let opt = args[*i].clone();
    let v = value(args, i);
    v.parse().unwrap_or_else(|_| bad(&format!("{opt}: `{v}` is not a valid number")))
}

fn campaign_cmd(args: &[String]) -> ! {
    let Some(file) = args.get(1) else { usage() };
    let mut out: Option<PathBuf> = None;
    let mut jobs = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let mut shard = None;
    let mut report = true;
    let mut use_slurm = false;
    let (mut shards, mut cpus, mut partition, mut time_limit) = (None, None, None, None);
    let mut i = 2;
    while i < args.len() {
        match args[i].as_str() {
            "--out" => out = Some(value(args, &mut i).into()),
            "--jobs" | "-j" => {
                jobs = number(args, &mut i);
                if jobs == 0 {
                    bad("--jobs must be at least 1");
                }
            }
            "--shard" => {
                shard = Some(campaign::parse_shard(value(args, &mut i)).unwrap_or_else(|e| bad(&e)))
            }
            "--no-report" => report = false,
            "--slurm" => use_slurm = true,
            "--shards" => shards = Some(number::<usize>(args, &mut i).max(1)),
            "--cpus-per-task" => cpus = Some(number::<usize>(args, &mut i).max(1)),
            "--partition" => partition = Some(value(args, &mut i).to_string()),
            "--time" => time_limit = Some(value(args, &mut i).to_string()),
            other => bad(&format!("campaign: unknown option `{other}`")),
        }
        i += 1;
    }
    let Some(out) = out else { bad("campaign: --out DIR is required") };
    let text = std::fs::read_to_string(file)
        .unwrap_or_else(|e| bad(&format!("cannot read campaign file {file}: {e}")));
    let c = Campaign::parse(&text).unwrap_or_else(|e| bad(&format!("{file}: {e}")));
    if use_slurm {
        if shard.is_some() {
            bad("--slurm and --shard do not go together (--slurm makes the shards)");
        }
        let o = SlurmOptions {
            shards: shards.or(c.slurm.shards).unwrap_or(4).min(c.run_count()),
            cpus_per_task: cpus.or(c.slurm.cpus_per_task).unwrap_or(1),
            partition: partition.or(c.slurm.partition.clone()),
            time_limit: time_limit.or(c.slurm.time_limit.clone()),
            poll: std::time::Duration::from_secs(2),
        };
        let exe = std::env::current_exe().unwrap_or_else(|e| bad(&format!("own path: {e}")));
        match slurm::run_on_slurm(&c, &text, &out, &exe, &o) {
            Ok(failed) => {
                finish_report(&out, report);
                std::process::exit(if failed == 0 { 0 } else { 1 });
            }
            Err(e) => {
                eprintln!("scenario: {e}");
                std::process::exit(3);
            }
        }
    }
    if shard.is_none() {
        // The campaign file beside its runs (the report's name, and what a resume flies).
        let _ = std::fs::create_dir_all(&out);
        let copy = out.join("campaign.toml");
        if let Ok(prev) = std::fs::read_to_string(&copy) {
            if prev != text {
                eprintln!(
                    "note: {} differs from {file}: runs already there that the new file lacks stay in runs.jsonl",
                    copy.display()
                );
            }
        }
        if let Err(e) = std::fs::write(&copy, &text) {
            bad(&format!("cannot write {}: {e}", copy.display()));
        }
    }
    let (flown, failed) = campaign::run_local(&c, &out, jobs, shard).unwrap_or_else(|e| bad(&e));
    eprintln!("{}: flew {flown} runs, {failed} failed", c.name);
    if shard.is_none() {
        finish_report(&out, report);
    }
    let all_failed = campaign::read_runs(&out.join("runs.jsonl"))
        .map(|r| r.iter().filter(|v| v["pass"].as_bool() != Some(true)).count())
        .unwrap_or(failed);
    std::process::exit(if all_failed == 0 { 0 } else { 1 });
}

fn thesis_report_cmd(args: &[String]) -> ! {
    let mut out: Option<PathBuf> = None;
    let mut o = pacflyer_tests::thesis_report::ReportOptions {
        seeds: 10,
        jobs: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        only: Vec::new(),
    };
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--out" => out = Some(value(args, &mut i).into()),
            "--seeds" => o.seeds = number::<u64>(args, &mut i).max(1),
            "--quick" => o.seeds = 1,
            "--jobs" | "-j" => o.jobs = number::<usize>(args, &mut i).max(1),
            "--only" => o.only = value(args, &mut i).split(',').map(str::to_string).collect(),
            other => bad(&format!("report: unknown option `{other}`")),
        }
        i += 1;
    }
    let Some(out) = out else { bad("report: --out DIR is required") };
    let started = std::time::Instant::now();
    match pacflyer_tests::thesis_report::write(&out, &o) {
        Ok(_) => {
            eprintln!(
                "report: {} ({:.0} s)",
                out.join("report.md").display(),
                started.elapsed().as_secs_f64()
            );
            std::process::exit(0);
        }
        Err(e) => {
            eprintln!("scenario: {e}");
            std::process::exit(2);
        }
    }
}

fn finish_report(out: &std::path::Path, report: bool) {
    if !report {
        return;
    }
    match pacflyer_tests::campaign_report::write_report(out) {
        Ok(_) => eprintln!("report: {}", out.join("report.md").display()),
        Err(e) => eprintln!("report: {e}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("list") => {
            for n in pacflyer_tests::scenarios::all_names() {
                println!("{n}");
            }
        }
        Some("run") => {
            let Some(name) = args.get(1) else { usage() };
            let mut opts = Options::default();
            let mut variation = Variation::default();
            let mut i = 2;
            while i < args.len() {
                match campaign::parse_variation_arg(&args, &mut i, &mut variation) {
                    Ok(true) => {
                        i += 1;
                        continue;
                    }
                    Ok(false) => {}
                    Err(e) => bad(&e),
                }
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
            let Some(mut report) = campaign::fly(name, &opts, &variation) else {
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
            // (`simulated_s` itself comes with the report, from the run's harnesses.)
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
        Some("campaign") => campaign_cmd(&args),
        Some("report") if args.iter().any(|a| a == "--out") => thesis_report_cmd(&args),
        Some("report") => {
            let Some(dir) = args.get(1) else { usage() };
            match pacflyer_tests::campaign_report::write_report(std::path::Path::new(dir)) {
                Ok(md) => print!("{md}"),
                Err(e) => bad(&e),
            }
        }
        _ => usage(),
    }
}
