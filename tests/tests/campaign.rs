//! The `scenario campaign` command through the real binary: a campaign killed (SIGKILL) part
//! way and run again ends with the same records as one flown without a break, a record's
//! replay command flies the same run alone, and a bad campaign file stops before flying with
//! the reason.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CAMPAIGN: &str = r#"
name = "resume-test"
scenarios = ["hover-attitude"]
[axes]
seed = { from = 1, to = 10 }
wind_speed_m_s = [0, 3]
"#;

fn scenario() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scenario"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pacflyer-campaign-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// key -> the record without its wall time (the only field two flights of a run may differ in).
fn records(dir: &Path) -> std::collections::BTreeMap<String, serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    text.lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_s");
            (v["key"].as_str().unwrap().to_string(), v)
        })
        .collect()
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map(|t| t.lines().count()).unwrap_or(0)
}

#[test]
fn a_killed_campaign_resumes_to_the_same_records() {
    let dir = tmp("resume");
    let file = dir.join("c.toml");
    std::fs::write(&file, CAMPAIGN).unwrap();
    let whole = dir.join("whole");
    let st = scenario()
        .args(["campaign", file.to_str().unwrap(), "--out", whole.to_str().unwrap(), "--jobs", "2"])
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(st.code() == Some(0) || st.code() == Some(1), "{st}");
    let want = records(&whole);
    assert_eq!(want.len(), 20);
    assert!(whole.join("report.md").exists());
    // A record's replay command flies that run alone to the same figures (printed to 4
    // decimals by `scenario run`).
    let rec = &want["hover-attitude wind_speed_m_s=3 seed=7"];
    let replay = rec["replay"].as_str().unwrap();
    let args: Vec<&str> =
        replay.strip_prefix("cargo run --release --bin scenario -- ").unwrap().split(' ').collect();
    assert!(args.contains(&"--wind-speed") && args.contains(&"--seed"), "{replay}");
    let out = scenario().args(&args).output().unwrap();
    let last = String::from_utf8_lossy(&out.stdout).lines().last().unwrap().to_string();
    let alone: serde_json::Value = serde_json::from_str(&last).unwrap();
    for (k, v) in rec["metrics"].as_object().unwrap() {
        let (a, b) = (v.as_f64().unwrap(), alone[k].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-4 * a.abs().max(1.0), "{k}: {a} in the campaign, {b} alone");
    }
    assert_eq!(alone["pass"], rec["pass"]);

    // One worker, killed once a few runs are written.
    let cut = dir.join("cut");
    let mut child = scenario()
        .args(["campaign", file.to_str().unwrap(), "--out", cut.to_str().unwrap(), "--jobs", "1"])
        .args(["--no-report"])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while lines(&cut.join("runs.jsonl")) < 5 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = lines(&cut.join("runs.jsonl"));
    assert!((5..20).contains(&before), "killed after {before} runs: make the campaign longer");
    let out = scenario()
        .args(["campaign", file.to_str().unwrap(), "--out", cut.to_str().unwrap(), "--jobs", "2"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&format!("resuming: {before} of 20 runs already")), "{err}");
    let got = records(&cut);
    assert_eq!(got.keys().collect::<Vec<_>>(), want.keys().collect::<Vec<_>>());
    for (k, v) in &want {
        assert_eq!(&got[k], v, "{k}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_campaign_file_stops_with_the_reason() {
    let dir = tmp("bad");
    let file = dir.join("c.toml");
    std::fs::write(
        &file,
        "scenarios = [\"hover-attitude\"]\n[axes.params]\nQ_A_RAT_RLL_PP = [1]\n",
    )
    .unwrap();
    let out = scenario()
        .args(["campaign", file.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown parameter `Q_A_RAT_RLL_PP`"), "{err}");
    assert!(!dir.join("o").join("runs.jsonl").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
