//! The campaign report: DIR/report.md from DIR/runs.jsonl (pass rate per axis value,
//! percentiles of the figures of merit per scenario, the worst runs with their replay command)
//! and the PNG figures drawn by tests/campaign_plots.py.

use crate::campaign::{hms, read_runs};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The figures of merit a campaign summarises, where a scenario reports them: (record key,
/// what it is). The one list the report and the plots share (the plots get it as arguments).
pub const METRICS: [(&str, &str); 11] = [
    ("landing_error_m", "landing error, truth (m)"),
    ("landing_err_m", "landing error, truth (m)"),
    ("landing_err_nav_m", "landing error, navigation frame (m)"),
    ("touchdown_speed_m_s", "speed at the last ground contact (m/s)"),
    ("touchdown_sink_m_s", "sink rate at the last ground contact (m/s)"),
    ("peak_attitude_deg", "peak roll or pitch from the disturbances on (deg)"),
    ("touchdown_tilt_deg", "roll or pitch at the disarm after landing (deg)"),
    ("att_err_max_deg", "attitude estimate error, max (deg)"),
    ("forward_alt_loss_m", "altitude lost in the forward transition (m)"),
    ("back_alt_loss_m", "altitude lost in the back transition (m)"),
    ("energy_used_wh", "energy drawn from the battery (Wh)"),
];

/// Percentile `p` (0-100) of sorted `v` by linear interpolation between the closest ranks
/// (rank (n - 1) p / 100, as numpy's default); None for no values.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * p.clamp(0.0, 100.0) / 100.0;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// The finite values of metric `key` over `runs`, sorted, and how many runs lacked one.
fn values(runs: &[&Value], key: &str) -> (Vec<f64>, usize) {
    let mut v = Vec::new();
    let mut missing = 0;
    for r in runs {
        match r["metrics"].get(key) {
            Some(Value::Number(n)) => v.push(n.as_f64().unwrap_or(f64::NAN)),
            Some(Value::Null) => missing += 1,
            _ => {}
        }
    }
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    (v, missing)
}

fn axis_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Pass counts per value of each axis with more than one value (not the seed: a failed seed is
/// in the worst runs): axis -> [(value, runs, passed)], values in the order of first appearance
/// (the campaign's order when the records are in index order).
pub fn pass_by_axis(runs: &[&Value]) -> BTreeMap<String, Vec<(String, usize, usize)>> {
    let mut out: BTreeMap<String, Vec<(String, usize, usize)>> = BTreeMap::new();
    let scen = |r: &Value| Value::String(r["scenario"].as_str().unwrap_or("").into());
    for r in runs {
        let pass = r["pass"].as_bool().unwrap_or(false);
        let mut axes: Vec<(String, Value)> = vec![("scenario".into(), scen(r))];
        if let Some(m) = r["axes"].as_object() {
            axes.extend(
                m.iter().filter(|(k, _)| *k != "seed").map(|(k, v)| (k.clone(), v.clone())),
            );
        }
        for (name, v) in axes {
            let rows = out.entry(name).or_default();
            let t = axis_text(&v);
            match rows.iter_mut().find(|row| row.0 == t) {
                Some(row) => {
                    row.1 += 1;
                    row.2 += pass as usize;
                }
                None => rows.push((t, 1, pass as usize)),
            }
        }
    }
    out.retain(|_, rows| rows.len() > 1);
    out
}

fn fmt(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.3}"))
}

/// Write DIR/report.md (and the figures when python3 with matplotlib is there). Returns the
/// report's text.
pub fn write_report(dir: &Path) -> Result<String, String> {
    let mut all = read_runs(&dir.join("runs.jsonl"))?;
    all.sort_by_key(|v| v["index"].as_u64().unwrap_or(u64::MAX));
    if all.is_empty() {
        return Err(format!("{}: no runs to report", dir.join("runs.jsonl").display()));
    }
    let runs: Vec<&Value> = all.iter().collect();
    let passed = runs.iter().filter(|r| r["pass"].as_bool() == Some(true)).count();
    let wall: f64 = runs.iter().filter_map(|r| r["wall_s"].as_f64()).sum();
    let sim: f64 = runs.iter().filter_map(|r| r["metrics"]["simulated_s"].as_f64()).sum();
    let mut commits: Vec<&str> = runs.iter().filter_map(|r| r["commit"].as_str()).collect();
    commits.sort();
    commits.dedup();
    let mut md = String::new();
    let name = std::fs::read_to_string(dir.join("campaign.toml"))
        .ok()
        .and_then(|t| crate::campaign::Campaign::parse(&t).ok())
        .map(|c| c.name)
        .unwrap_or_else(|| "campaign".into());
    let _ = writeln!(md, "# Campaign report: {name}\n");
    let _ = writeln!(
        md,
        "{} runs, {passed} passed ({:.1} %), {} failed. Flight time simulated {}, run time {} \
         (summed over the runs; `wall_s` per run). Commit{}: {}.\n",
        runs.len(),
        100.0 * passed as f64 / runs.len() as f64,
        runs.len() - passed,
        hms(sim),
        hms(wall),
        if commits.len() > 1 { "s (mixed: the runs were flown by different builds)" } else { "" },
        commits.join(", ")
    );
    let _ = writeln!(md, "## Pass rate per axis value\n");
    let by_axis = pass_by_axis(&runs);
    if by_axis.is_empty() {
        let _ = writeln!(md, "Every axis has one value.\n");
    }
    for (axis, rows) in &by_axis {
        let _ = writeln!(md, "| {axis} | runs | passed | pass rate |\n|---|---:|---:|---:|");
        for (v, n, p) in rows {
            let _ = writeln!(md, "| {v} | {n} | {p} | {:.1} % |", 100.0 * *p as f64 / *n as f64);
        }
        md.push('\n');
    }
    let mut scenarios: Vec<&str> = runs.iter().filter_map(|r| r["scenario"].as_str()).collect();
    scenarios.sort();
    scenarios.dedup();
    let _ = writeln!(md, "## Figures of merit per scenario\n");
    let _ = writeln!(
        md,
        "Percentiles by linear interpolation between ranks; `n` runs had the figure (a run that \
         stopped early may lack it).\n"
    );
    for s in &scenarios {
        let rs: Vec<&Value> = runs.iter().copied().filter(|r| r["scenario"] == *s).collect();
        let p = rs.iter().filter(|r| r["pass"].as_bool() == Some(true)).count();
        let _ = writeln!(md, "### {s}: {} runs, {p} passed\n", rs.len());
        let _ =
            writeln!(md, "| figure | n | p50 | p90 | p99 | max |\n|---|---:|---:|---:|---:|---:|");
        let mut any = false;
        for (key, what) in METRICS {
            let (v, _) = values(&rs, key);
            if v.is_empty() {
                continue;
            }
            any = true;
            let _ = writeln!(
                md,
                "| {what} `{key}` | {} | {} | {} | {} | {} |",
                v.len(),
                fmt(percentile(&v, 50.0)),
                fmt(percentile(&v, 90.0)),
                fmt(percentile(&v, 99.0)),
                fmt(v.last().copied())
            );
        }
        if !any {
            let _ = writeln!(md, "| (none of the campaign figures) | | | | | |");
        }
        md.push('\n');
    }
    let _ = writeln!(md, "## Worst runs\n");
    let failed: Vec<&Value> =
        runs.iter().copied().filter(|r| r["pass"].as_bool() != Some(true)).collect();
    if failed.is_empty() {
        let _ = writeln!(md, "No run failed.\n");
    } else {
        let _ = writeln!(
            md,
            "Failed runs (first 20 of {}), with why and the command that flies each alone:\n",
            failed.len()
        );
        for r in failed.iter().take(20) {
            let why: Vec<String> = r["failures"]
                .as_array()
                .map(|a| a.iter().filter_map(|f| f.as_str().map(String::from)).collect())
                .unwrap_or_default();
            let _ = writeln!(
                md,
                "- `{}`: {}\n  `{}`",
                r["key"].as_str().unwrap_or(""),
                why.join("; "),
                r["replay"].as_str().unwrap_or("")
            );
        }
        md.push('\n');
    }
    let _ = writeln!(md, "Largest value of each figure (per scenario, top 3):\n");
    for s in &scenarios {
        let rs: Vec<&Value> = runs.iter().copied().filter(|r| r["scenario"] == *s).collect();
        for (key, _) in METRICS {
            let mut with: Vec<(f64, &Value)> =
                rs.iter().filter_map(|r| r["metrics"][key].as_f64().map(|x| (x, *r))).collect();
            if with.is_empty() {
                continue;
            }
            with.sort_by(|a, b| b.0.total_cmp(&a.0));
            for (x, r) in with.iter().take(3) {
                let _ = writeln!(
                    md,
                    "- {s} `{key}` = {x:.3} ({}): `{}`",
                    if r["pass"].as_bool() == Some(true) { "passed" } else { "failed" },
                    r["replay"].as_str().unwrap_or("")
                );
            }
        }
    }
    md.push('\n');
    match plots(dir) {
        Ok(pngs) if !pngs.is_empty() => {
            let _ = writeln!(md, "## Figures\n");
            for p in pngs {
                let _ = writeln!(md, "![{p}]({p})\n");
            }
        }
        Ok(_) => {}
        Err(e) => {
            eprintln!("report: no figures: {e}");
            let _ = writeln!(md, "## Figures\n\nNot drawn: {e}\n");
        }
    }
    std::fs::write(dir.join("report.md"), &md)
        .map_err(|e| format!("cannot write {}: {e}", dir.join("report.md").display()))?;
    Ok(md)
}

/// Draw the PNGs with tests/campaign_plots.py; the file names it wrote (relative to `dir`).
fn plots(dir: &Path) -> Result<Vec<String>, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaign_plots.py");
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let mut cmd = std::process::Command::new(&python);
    cmd.arg(&script).arg(dir);
    for (key, what) in METRICS {
        cmd.arg("--metric").arg(format!("{key}={what}"));
    }
    let out = cmd.output().map_err(|e| format!("cannot run {python}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{} {} failed: {}",
            python,
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).lines().map(str::to_string).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn percentiles_interpolate_between_ranks() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), Some(50.5));
        assert!((percentile(&v, 90.0).unwrap() - 90.1).abs() < 1e-12);
        assert!((percentile(&v, 99.0).unwrap() - 99.01).abs() < 1e-12);
        assert_eq!(percentile(&v, 100.0), Some(100.0));
        assert_eq!(percentile(&v, 0.0), Some(1.0));
        assert_eq!(percentile(&[3.0], 90.0), Some(3.0));
        assert_eq!(percentile(&[1.0, 3.0], 25.0), Some(1.5));
        assert_eq!(percentile(&[], 50.0), None);
    }

    #[test]
    fn pass_rate_per_axis_value() {
        let r = |seed: u64, w: f64, pass: bool| json!({"scenario": "s", "axes": {"seed": seed, "wind_speed_m_s": w}, "pass": pass});
        let all = [r(1, 0.0, true), r(2, 0.0, true), r(1, 5.0, false), r(2, 5.0, true)];
        let refs: Vec<&Value> = all.iter().collect();
        let t = pass_by_axis(&refs);
        assert_eq!(t["wind_speed_m_s"], vec![("0.0".into(), 2, 2), ("5.0".into(), 2, 1)]);
        assert!(!t.contains_key("seed"));
        // One scenario only: no scenario table.
        assert!(!t.contains_key("scenario"));
        let (v, missing) = values(
            &[
                &json!({"metrics": {"x": 2.0}}),
                &json!({"metrics": {"x": null}}),
                &json!({"metrics": {"x": 1.0}}),
            ],
            "x",
        );
        assert_eq!((v, missing), (vec![1.0, 2.0], 1));
    }
}
