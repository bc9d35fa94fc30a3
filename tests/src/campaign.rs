//! Campaigns: a TOML file naming scenarios and the axes to sweep, expanded to the cartesian
//! product of runs, flown on a pool of threads (or one shard of them), each run streamed as one
//! JSON line to `runs.jsonl` so a killed campaign resumes where it stopped.
//!
//! Every run is one scenario at one seed under a `Variation` (tests/kit/src/harness.rs) and is
//! reproducible alone: its line carries the `scenario run` command with the same axes.

use crate::report::Report;
use crate::scenarios::{self, Options};
use pacflyer_autopilot::params::{self, Params};
use pacflyer_plant::Disturbance;
use pacflyer_testkit::harness::{with_variation, GpsOutage, RunStats, Variation};
use serde_json::{json, Value};
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

/// The fault value meaning "no fault script".
pub const NO_FAULT: &str = "none";

/// One value of an axis.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisValue {
    Int(u64),
    Num(f64),
    Name(String),
}

impl std::fmt::Display for AxisValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AxisValue::Int(i) => write!(f, "{i}"),
            // Rust's shortest round-trip form: the same number always prints the same.
            AxisValue::Num(x) => write!(f, "{x}"),
            AxisValue::Name(s) => f.write_str(s),
        }
    }
}

impl AxisValue {
    fn num(&self) -> f64 {
        match self {
            AxisValue::Int(i) => *i as f64,
            AxisValue::Num(x) => *x,
            AxisValue::Name(_) => f64::NAN,
        }
    }

    fn to_json(&self) -> Value {
        match self {
            AxisValue::Int(i) => json!(i),
            AxisValue::Num(x) => json!(x),
            AxisValue::Name(s) => json!(s),
        }
    }
}

/// An axis: its name as it appears in run records (`seed`, `wind_speed_m_s`, ...,
/// `fault`, `param.NAME`) and its values in sweep order.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub name: String,
    pub values: Vec<AxisValue>,
}

/// A fault script: force/torque pulses and GPS outages, in plant time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fault {
    pub pulses: Vec<Disturbance>,
    pub gps_outages: Vec<GpsOutage>,
}

/// Defaults for `--slurm` (the command line overrides them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlurmSettings {
    pub shards: Option<usize>,
    pub cpus_per_task: Option<usize>,
    pub partition: Option<String>,
    pub time_limit: Option<String>,
}

/// A parsed and checked campaign file.
#[derive(Clone, Debug, PartialEq)]
pub struct Campaign {
    pub name: String,
    pub scenarios: Vec<String>,
    /// In expansion order (the last varies fastest); `seed` is always present.
    pub axes: Vec<Axis>,
    pub faults: BTreeMap<String, Fault>,
    pub slurm: SlurmSettings,
}

/// The numeric axes: (file and record name, `scenario run` option, lowest and highest value).
const NUMERIC_AXES: [(&str, &str, f64, f64); 7] = [
    ("wind_speed_m_s", "--wind-speed", 0.0, 60.0),
    ("wind_from_deg", "--wind-from", -360.0, 360.0),
    ("turbulence_m_s", "--turbulence", 0.0, 20.0),
    ("mass_delta_kg", "--mass-delta", -4.0, 10.0),
    ("cog_x_m", "--cog-x", -0.3, 0.3),
    ("cog_z_m", "--cog-z", -0.3, 0.3),
    ("battery_charge", "--battery-charge", 0.0, 1.0),
];

/// Set the numeric axis `name` of [`NUMERIC_AXES`] on `v`; false for any other name.
fn set_numeric_axis(v: &mut Variation, name: &str, x: f64) -> bool {
    match name {
        "wind_speed_m_s" => v.wind_speed_m_s = x,
        "wind_from_deg" => v.wind_from_deg = x,
        "turbulence_m_s" => v.turbulence_m_s = x,
        "mass_delta_kg" => v.mass_delta_kg = x,
        "cog_x_m" => v.cog_offset_m[0] = x,
        "cog_z_m" => v.cog_offset_m[1] = x,
        "battery_charge" => v.battery_charge = Some(x),
        _ => return false,
    }
    true
}

/// Longest product a campaign may expand to (a typo in a range step should not fill a disk).
pub const MAX_RUNS: usize = 10_000_000;

fn known_axes() -> String {
    let mut v = vec!["seed"];
    v.extend(NUMERIC_AXES.iter().map(|a| a.0));
    v.extend(["fault", "params"]);
    v.join(", ")
}

fn num_of(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(x) => Some(*x),
        _ => None,
    }
}

/// A numeric axis: a list `[a, b, c]` or a range `{ from, to, step }` (both ends included when
/// the steps land on `to`).
fn numeric_values(name: &str, v: &toml::Value) -> Result<Vec<f64>, String> {
    match v {
        toml::Value::Array(a) => {
            if a.is_empty() {
                return Err(format!("axis `{name}` is empty: give at least one value"));
            }
            a.iter()
                .map(|x| num_of(x).ok_or_else(|| format!("axis `{name}`: `{x}` is not a number")))
                .collect()
        }
        toml::Value::Table(t) => {
            for k in t.keys() {
                if !["from", "to", "step"].contains(&k.as_str()) {
                    return Err(format!(
                        "axis `{name}`: unknown key `{k}` (a range has from, to, step)"
                    ));
                }
            }
            let get = |k: &str| {
                t.get(k).and_then(num_of).ok_or_else(|| {
                    format!("axis `{name}`: a range needs a number `{k}` (from, to, step)")
                })
            };
            let (from, to, step) = (get("from")?, get("to")?, get("step")?);
            if step.is_nan() || step <= 0.0 || !step.is_finite() {
                return Err(format!("axis `{name}`: step must be > 0, got {step}"));
            }
            if to < from {
                return Err(format!("axis `{name}` is empty: to ({to}) < from ({from})"));
            }
            let n = ((to - from) / step + 1e-9).floor() as usize + 1;
            if n > MAX_RUNS {
                return Err(format!("axis `{name}`: {n} values is more than {MAX_RUNS}"));
            }
            // From the index, not by accumulation: 0.1 steps stay 0.1, 0.2, 0.3, ...
            Ok((0..n).map(|i| round12(from + i as f64 * step)).collect())
        }
        other => Err(format!(
            "axis `{name}`: expected a list or a {{ from, to, step }} range, got `{other}`"
        )),
    }
}

fn round12(x: f64) -> f64 {
    (x * 1e12).round() / 1e12
}

fn seed_values(v: &toml::Value) -> Result<Vec<u64>, String> {
    let as_seed = |x: &toml::Value| match x {
        toml::Value::Integer(i) if *i >= 0 => Ok(*i as u64),
        _ => Err(format!("axis `seed`: `{x}` is not a seed (an integer >= 0)")),
    };
    match v {
        toml::Value::Array(a) if a.is_empty() => {
            Err("axis `seed` is empty: give at least one seed".to_string())
        }
        toml::Value::Array(a) => a.iter().map(as_seed).collect(),
        toml::Value::Table(t) => {
            for k in t.keys() {
                if !["from", "to"].contains(&k.as_str()) {
                    return Err(format!(
                        "axis `seed`: unknown key `{k}` (a seed range has from, to)"
                    ));
                }
            }
            let get = |k: &str| {
                t.get(k)
                    .ok_or_else(|| format!("axis `seed`: a range needs `{k}`"))
                    .and_then(as_seed)
            };
            let (from, to) = (get("from")?, get("to")?);
            if to < from {
                return Err(format!("axis `seed` is empty: to ({to}) < from ({from})"));
            }
            if to - from >= MAX_RUNS as u64 {
                return Err(format!("axis `seed`: more than {MAX_RUNS} seeds"));
            }
            Ok((from..=to).collect())
        }
        other => {
            Err(format!("axis `seed`: expected a list or a {{ from, to }} range, got `{other}`"))
        }
    }
}

fn vec3(t: &toml::Table, key: &str, ctx: &str) -> Result<[f64; 3], String> {
    match t.get(key) {
        None => Ok([0.0; 3]),
        Some(toml::Value::Array(a)) if a.len() == 3 => {
            let mut out = [0.0; 3];
            for (o, x) in out.iter_mut().zip(a) {
                *o = num_of(x).ok_or_else(|| format!("{ctx}: `{key}` must be 3 numbers"))?;
            }
            Ok(out)
        }
        Some(_) => Err(format!("{ctx}: `{key}` must be 3 numbers [x, y, z]")),
    }
}

fn time_window(t: &toml::Table, ctx: &str) -> Result<(f64, f64), String> {
    let get =
        |k: &str| t.get(k).and_then(num_of).ok_or_else(|| format!("{ctx}: needs a number `{k}`"));
    let (start, dur) = (get("start_s")?, get("duration_s")?);
    if start.is_nan() || start < 0.0 || dur.is_nan() || dur <= 0.0 {
        return Err(format!("{ctx}: start_s must be >= 0 and duration_s > 0"));
    }
    Ok((start, dur))
}

fn parse_fault(name: &str, v: &toml::Value) -> Result<Fault, String> {
    let t = v.as_table().ok_or_else(|| format!("fault `{name}` must be a table"))?;
    let mut f = Fault::default();
    for (k, v) in t {
        let items = v
            .as_array()
            .ok_or_else(|| format!("fault `{name}`: `{k}` must be a list of tables"))?;
        for (i, item) in items.iter().enumerate() {
            let ctx = format!("fault `{name}` {k}[{i}]");
            let it = item.as_table().ok_or_else(|| format!("{ctx} must be a table"))?;
            match k.as_str() {
                "pulses" => {
                    for key in it.keys() {
                        if !["start_s", "duration_s", "torque_body_nm", "force_body_n"]
                            .contains(&key.as_str())
                        {
                            return Err(format!("{ctx}: unknown key `{key}` (start_s, duration_s, torque_body_nm, force_body_n)"));
                        }
                    }
                    let (start_s, duration_s) = time_window(it, &ctx)?;
                    f.pulses.push(Disturbance {
                        start_s,
                        duration_s,
                        torque_body_nm: vec3(it, "torque_body_nm", &ctx)?,
                        force_body_n: vec3(it, "force_body_n", &ctx)?,
                    });
                }
                "gps_outages" => {
                    for key in it.keys() {
                        if !["start_s", "duration_s"].contains(&key.as_str()) {
                            return Err(format!(
                                "{ctx}: unknown key `{key}` (start_s, duration_s)"
                            ));
                        }
                    }
                    let (start_s, duration_s) = time_window(it, &ctx)?;
                    f.gps_outages.push(GpsOutage { start_s, duration_s });
                }
                _ => {
                    return Err(format!(
                    "fault `{name}`: unknown key `{k}` (a fault script has pulses and gps_outages)"
                ))
                }
            }
        }
    }
    Ok(f)
}

impl Campaign {
    pub fn from_file(path: &Path) -> Result<Campaign, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read campaign file {}: {e}", path.display()))?;
        Campaign::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    pub fn parse(text: &str) -> Result<Campaign, String> {
        let top: toml::Table = toml::from_str(text).map_err(|e| format!("not valid TOML: {e}"))?;
        for k in top.keys() {
            if !["name", "scenarios", "axes", "faults", "slurm"].contains(&k.as_str()) {
                return Err(format!(
                    "unknown key `{k}` (a campaign has name, scenarios, axes, faults, slurm)"
                ));
            }
        }
        let name = match top.get("name") {
            None => "campaign".to_string(),
            Some(toml::Value::String(s)) => s.clone(),
            Some(_) => return Err("`name` must be a string".into()),
        };
        let known = scenarios::all_names();
        let scenarios: Vec<String> = match top.get("scenarios") {
            Some(toml::Value::Array(a)) if !a.is_empty() => a
                .iter()
                .map(|s| match s {
                    toml::Value::String(s) if known.contains(&s.as_str()) => Ok(s.clone()),
                    toml::Value::String(s) => {
                        Err(format!("unknown scenario `{s}` (known: {})", known.join(", ")))
                    }
                    _ => Err(format!("scenarios: `{s}` is not a name")),
                })
                .collect::<Result<_, _>>()?,
            Some(toml::Value::Array(_)) => return Err("`scenarios` is empty".into()),
            _ => return Err("`scenarios` (a list of scenario names) is missing".into()),
        };
        let mut faults = BTreeMap::new();
        if let Some(ft) = top.get("faults") {
            let ft = ft.as_table().ok_or("`faults` must be a table of fault scripts")?;
            for (name, v) in ft {
                if name == NO_FAULT {
                    return Err(format!("fault `{NO_FAULT}` is reserved for no fault"));
                }
                faults.insert(name.clone(), parse_fault(name, v)?);
            }
        }
        let empty = toml::Table::new();
        let axes_t = match top.get("axes") {
            None => &empty,
            Some(toml::Value::Table(t)) => t,
            Some(_) => return Err("`axes` must be a table".into()),
        };
        for k in axes_t.keys() {
            let k = k.as_str();
            if k != "seed"
                && k != "fault"
                && k != "params"
                && !NUMERIC_AXES.iter().any(|a| a.0 == k)
            {
                return Err(format!("unknown axis `{k}` (known: {})", known_axes()));
            }
        }
        let mut axes = Vec::new();
        // The expansion order is fixed (not the file's): the same campaign always gives the
        // same run indices, whatever order its keys were written in.
        for (name, _, lo, hi) in NUMERIC_AXES {
            if let Some(v) = axes_t.get(name) {
                let vals = numeric_values(name, v)?;
                if let Some(x) = vals.iter().find(|x| !(**x >= lo && **x <= hi)) {
                    return Err(format!("axis `{name}`: {x} is outside [{lo}, {hi}]"));
                }
                axes.push(Axis {
                    name: name.into(),
                    values: vals.into_iter().map(AxisValue::Num).collect(),
                });
            }
        }
        if let Some(v) = axes_t.get("fault") {
            let a = v.as_array().ok_or("axis `fault`: expected a list of fault names")?;
            if a.is_empty() {
                return Err(
                    "axis `fault` is empty: give at least one fault name (or \"none\")".into()
                );
            }
            let mut vals = Vec::new();
            for x in a {
                let s = x.as_str().ok_or_else(|| format!("axis `fault`: `{x}` is not a name"))?;
                if s != NO_FAULT && !faults.contains_key(s) {
                    return Err(format!(
                        "axis `fault`: unknown fault `{s}` (define it as [faults.{s}], or use \"{NO_FAULT}\")"
                    ));
                }
                vals.push(AxisValue::Name(s.to_string()));
            }
            axes.push(Axis { name: "fault".into(), values: vals });
        }
        if let Some(v) = axes_t.get("params") {
            let t = v.as_table().ok_or("`axes.params` must be a table NAME = values")?;
            for (pname, pv) in t {
                let Some(i) = Params::find(pname) else {
                    return Err(format!(
                        "unknown parameter `{pname}` (not in the parameter table, autopilot/src/params.rs)"
                    ));
                };
                let def = params::def(i).expect("found index");
                let vals = numeric_values(&format!("params.{pname}"), pv)?;
                for x in &vals {
                    if !(*x as f32 >= def.min && *x as f32 <= def.max) {
                        return Err(format!(
                            "parameter `{pname}` = {x} is outside its range [{}, {}]",
                            def.min, def.max
                        ));
                    }
                }
                axes.push(Axis {
                    name: format!("param.{pname}"),
                    values: vals.into_iter().map(AxisValue::Num).collect(),
                });
            }
        }
        let seeds = match axes_t.get("seed") {
            Some(v) => seed_values(v)?,
            None => vec![1],
        };
        // Seeds vary fastest: a partial campaign has covered every other combination a little.
        axes.push(Axis {
            name: "seed".into(),
            values: seeds.into_iter().map(AxisValue::Int).collect(),
        });
        let mut slurm = SlurmSettings::default();
        if let Some(s) = top.get("slurm") {
            let s = s.as_table().ok_or("`slurm` must be a table")?;
            for (k, v) in s {
                match k.as_str() {
                    "shards" | "cpus_per_task" => {
                        let n = v
                            .as_integer()
                            .filter(|n| *n >= 1)
                            .ok_or_else(|| format!("slurm.{k} must be an integer >= 1"))?
                            as usize;
                        if k == "shards" {
                            slurm.shards = Some(n);
                        } else {
                            slurm.cpus_per_task = Some(n);
                        }
                    }
                    "partition" | "time_limit" => {
                        let s = v.as_str().ok_or_else(|| format!("slurm.{k} must be a string"))?;
                        if k == "partition" {
                            slurm.partition = Some(s.into());
                        } else {
                            slurm.time_limit = Some(s.into());
                        }
                    }
                    _ => {
                        return Err(format!(
                            "unknown key `slurm.{k}` (shards, cpus_per_task, partition, time_limit)"
                        ))
                    }
                }
            }
        }
        // A value twice would be two runs with one key: resume and merge could not tell them
        // apart.
        for (k, sc) in scenarios.iter().enumerate() {
            if scenarios[..k].contains(sc) {
                return Err(format!("scenario `{sc}` is listed twice"));
            }
        }
        for a in &axes {
            let mut seen = HashSet::new();
            for v in &a.values {
                if !seen.insert(v.to_string()) {
                    return Err(format!("axis `{}` lists {v} twice", a.name));
                }
            }
        }
        let c = Campaign { name, scenarios, axes, faults, slurm };
        let n = c.run_count();
        if n > MAX_RUNS {
            return Err(format!("the campaign expands to {n} runs, more than {MAX_RUNS}"));
        }
        Ok(c)
    }

    /// Runs in the product (scenarios x every axis).
    pub fn run_count(&self) -> usize {
        self.axes.iter().fold(self.scenarios.len(), |n, a| n.saturating_mul(a.values.len()))
    }

    /// Run `index` of the product: scenarios outermost, then the axes in order, the last
    /// (the seed) fastest.
    pub fn run(&self, index: usize) -> Run {
        let mut rest = index;
        let mut values = vec![AxisValue::Int(0); self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            values[k] = a.values[rest % a.values.len()].clone();
            rest /= a.values.len();
        }
        Run {
            index,
            scenario: self.scenarios[rest].clone(),
            axes: self.axes.iter().map(|a| a.name.clone()).zip(values).collect(),
        }
    }

    /// Every run, in index order.
    pub fn runs(&self) -> Vec<Run> {
        (0..self.run_count()).map(|i| self.run(i)).collect()
    }

    /// The runs of shard `shard` of `of`: every `of`-th run from `shard` (interleaved, so each
    /// shard gets its share of every scenario and axis value, and so of the cost).
    pub fn shard(&self, shard: usize, of: usize) -> Vec<Run> {
        (shard..self.run_count()).step_by(of.max(1)).map(|i| self.run(i)).collect()
    }

    /// The variation the run's axes describe.
    pub fn variation(&self, run: &Run) -> Variation {
        let mut v = Variation::default();
        for (name, value) in &run.axes {
            let x = value.num();
            match name.as_str() {
                "seed" => {}
                "fault" => {
                    if let Some(f) = self.faults.get(&value.to_string()) {
                        v.pulses.extend_from_slice(&f.pulses);
                        v.gps_outages.extend_from_slice(&f.gps_outages);
                    }
                }
                p if set_numeric_axis(&mut v, p, x) => {}
                p => {
                    let pname = p.strip_prefix("param.").expect("axis names are checked");
                    let i = Params::find(pname).expect("parameter names are checked");
                    v.params.push((i, x as f32));
                }
            }
        }
        v
    }
}

/// One run of a campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    pub index: usize,
    pub scenario: String,
    /// (axis name, value), in the campaign's axis order.
    pub axes: Vec<(String, AxisValue)>,
}

impl Run {
    pub fn seed(&self) -> u64 {
        match self.axes.iter().find(|a| a.0 == "seed").map(|a| &a.1) {
            Some(AxisValue::Int(s)) => *s,
            _ => 1,
        }
    }

    /// What identifies the run in runs.jsonl (resume skips the keys already there).
    pub fn key(&self) -> String {
        let mut s = self.scenario.clone();
        for (n, v) in &self.axes {
            let _ = write!(s, " {n}={v}");
        }
        s
    }

    /// The `scenario run` options that fly this run alone.
    pub fn replay_args(&self, c: &Campaign) -> Vec<String> {
        let mut a = vec!["run".to_string(), self.scenario.clone()];
        for (name, value) in &self.axes {
            match name.as_str() {
                "seed" => a.extend(["--seed".into(), value.to_string()]),
                "fault" => {
                    if let Some(f) = c.faults.get(&value.to_string()) {
                        for p in &f.pulses {
                            let [tx, ty, tz] = p.torque_body_nm;
                            let [fx, fy, fz] = p.force_body_n;
                            a.push("--pulse".into());
                            a.push(format!(
                                "{},{},{tx},{ty},{tz},{fx},{fy},{fz}",
                                p.start_s, p.duration_s
                            ));
                        }
                        for o in &f.gps_outages {
                            a.push("--gps-outage".into());
                            a.push(format!("{},{}", o.start_s, o.duration_s));
                        }
                    }
                }
                n => {
                    if let Some(p) = n.strip_prefix("param.") {
                        a.extend(["--param".into(), format!("{p}={value}")]);
                    } else if let Some(ax) = NUMERIC_AXES.iter().find(|ax| ax.0 == n) {
                        a.extend([ax.1.to_string(), value.to_string()]);
                    }
                }
            }
        }
        a
    }

    pub fn replay_command(&self, c: &Campaign) -> String {
        let mut s = "cargo run --release --bin scenario --".to_string();
        for arg in self.replay_args(c) {
            s.push(' ');
            s.push_str(&arg);
        }
        s
    }
}

/// `scenario run`'s variation options (the replay command's): parses `args[i]` (and its
/// value); Ok(false) when `args[i]` is not one of them.
pub fn parse_variation_arg(
    args: &[String],
    i: &mut usize,
    v: &mut Variation,
) -> Result<bool, String> {
    let opt = args[*i].as_str();
    let value = |i: &mut usize| -> Result<String, String> {
        *i += 1;
        args.get(*i).cloned().ok_or_else(|| format!("{opt} needs a value"))
    };
    let number = |s: &str| -> Result<f64, String> {
        s.parse::<f64>().map_err(|_| format!("{opt}: `{s}` is not a number"))
    };
    let numbers = |s: &str, n: &[usize]| -> Result<Vec<f64>, String> {
        let v: Vec<f64> = s.split(',').map(number).collect::<Result<_, _>>()?;
        if n.contains(&v.len()) {
            Ok(v)
        } else {
            Err(format!("{opt}: expected {n:?} comma-separated numbers, got `{s}`"))
        }
    };
    if let Some(ax) = NUMERIC_AXES.iter().find(|a| a.1 == opt) {
        let x = number(&value(i)?)?;
        if !(x >= ax.2 && x <= ax.3) {
            return Err(format!("{opt}: {x} is outside [{}, {}]", ax.2, ax.3));
        }
        set_numeric_axis(v, ax.0, x);
        return Ok(true);
    }
    match opt {
        "--param" => {
            let s = value(i)?;
            let (name, x) = s
                .split_once('=')
                .ok_or_else(|| format!("--param: expected NAME=VALUE, got `{s}`"))?;
            let idx = Params::find(name).ok_or_else(|| {
                format!("--param: unknown parameter `{name}` (autopilot/src/params.rs)")
            })?;
            let x = number(x)? as f32;
            let def = params::def(idx).expect("found index");
            if !(x >= def.min && x <= def.max) {
                return Err(format!("--param: {name} = {x} is outside [{}, {}]", def.min, def.max));
            }
            v.params.push((idx, x));
        }
        "--pulse" => {
            let p = numbers(&value(i)?, &[5, 8])?;
            if p[0].is_nan() || p[0] < 0.0 || p[1].is_nan() || p[1] <= 0.0 {
                return Err("--pulse: start must be >= 0 and duration > 0".into());
            }
            v.pulses.push(Disturbance {
                start_s: p[0],
                duration_s: p[1],
                torque_body_nm: [p[2], p[3], p[4]],
                force_body_n: if p.len() == 8 { [p[5], p[6], p[7]] } else { [0.0; 3] },
            });
        }
        "--gps-outage" => {
            let p = numbers(&value(i)?, &[2])?;
            if p[0].is_nan() || p[0] < 0.0 || p[1].is_nan() || p[1] <= 0.0 {
                return Err("--gps-outage: start must be >= 0 and duration > 0".into());
            }
            v.gps_outages.push(GpsOutage { start_s: p[0], duration_s: p[1] });
        }
        _ => return Ok(false),
    }
    Ok(true)
}

/// Fly `name` at `opts` under `v`; the scenario's report with the harness-wide figures
/// added (energy, touchdown, simulated time). A panic in the scenario is a failed run.
pub fn fly(name: &str, opts: &Options, v: &Variation) -> Option<Report> {
    let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        with_variation(v, || scenarios::run(name, opts))
    }));
    match res {
        Ok((report, stats)) => {
            let mut r = report?;
            add_stats(&mut r, &stats);
            Some(r)
        }
        Err(e) => {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "panic".into());
            let mut r = Report::new(name);
            r.require(&format!("scenario panicked: {msg}"), false);
            Some(r)
        }
    }
}

fn add_stats(r: &mut Report, s: &RunStats) {
    if s.energy_used_wh > 0.0 {
        r.set("energy_used_wh", s.energy_used_wh);
    }
    if let Some(x) = s.touchdown_speed_m_s {
        r.set("touchdown_speed_m_s", x);
    }
    if let Some(x) = s.touchdown_sink_m_s {
        r.set("touchdown_sink_m_s", x);
    }
    r.set("simulated_s", s.simulated_s);
}

/// The checkout's commit (short hash, `-dirty` with uncommitted changes), or "unknown".
pub fn commit() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(h) => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{h}-dirty")
            } else {
                h
            }
        }
        None => "unknown".into(),
    }
}

/// Fly one run: its record (one JSON object, the line of runs.jsonl).
pub fn execute(c: &Campaign, run: &Run, commit: &str) -> Value {
    let started = Instant::now();
    let opts = Options { seed: Some(run.seed()), ..Options::default() };
    let r = fly(&run.scenario, &opts, &c.variation(run)).expect("scenario names are checked");
    let wall_s = started.elapsed().as_secs_f64();
    let metrics: serde_json::Map<String, Value> = r
        .figures
        .iter()
        .map(|(k, v)| (k.clone(), if v.is_finite() { json!(v) } else { Value::Null }))
        .collect();
    let axes: serde_json::Map<String, Value> =
        run.axes.iter().map(|(n, v)| (n.clone(), v.to_json())).collect();
    json!({
        "key": run.key(),
        "index": run.index,
        "scenario": run.scenario,
        "seed": run.seed(),
        "axes": axes,
        "commit": commit,
        "pass": r.pass,
        "failures": r.failures,
        "metrics": metrics,
        "wall_s": (wall_s * 1e4).round() / 1e4,
        "replay": run.replay_command(c),
    })
}

/// The records of a runs.jsonl file (none when it does not exist). A last line cut short (the
/// campaign was killed while writing it) is cut off the file, so appending goes on cleanly; a
/// bad line anywhere else is an error (nothing is overwritten).
pub fn read_runs(path: &Path) -> Result<Vec<Value>, String> {
    let text = match std::fs::read(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
    };
    let complete = match text.iter().rposition(|b| *b == b'\n') {
        Some(i) => i + 1,
        None => 0,
    };
    if complete < text.len() {
        eprintln!(
            "{}: dropping a last line cut short ({} bytes; that run is flown again)",
            path.display(),
            text.len() - complete
        );
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| format!("cannot open {}: {e}", path.display()))?;
        f.set_len(complete as u64)
            .map_err(|e| format!("cannot truncate {}: {e}", path.display()))?;
    }
    let mut out = Vec::new();
    for (n, line) in text[..complete].lines().enumerate() {
        let line = line.map_err(|e| format!("{}: {e}", path.display()))?;
        if line.trim().is_empty() {
            continue;
        }
        let v: Value = serde_json::from_str(&line).map_err(|e| {
            format!("{} line {} is not a run record ({e}); fix or remove it", path.display(), n + 1)
        })?;
        if v.get("key").and_then(Value::as_str).is_none() {
            return Err(format!("{} line {} has no \"key\"", path.display(), n + 1));
        }
        out.push(v);
    }
    Ok(out)
}

/// The runs still to fly: those whose key is not among `done`.
pub fn pending(runs: Vec<Run>, done: &[Value]) -> Vec<Run> {
    let keys: HashSet<&str> = done.iter().filter_map(|v| v["key"].as_str()).collect();
    runs.into_iter().filter(|r| !keys.contains(r.key().as_str())).collect()
}

/// h:mm:ss
pub fn hms(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// Progress on stderr: one line rewritten in place on a terminal, a line every 10 s otherwise.
pub struct Progress {
    total: usize,
    already: usize,
    done: usize,
    failed: usize,
    started: Instant,
    last: Option<Instant>,
    tty: bool,
}

impl Progress {
    pub fn new(total: usize, already: usize) -> Progress {
        use std::io::IsTerminal;
        Progress {
            total,
            already,
            done: 0,
            failed: 0,
            started: Instant::now(),
            last: None,
            tty: std::io::stderr().is_terminal(),
        }
    }

    pub fn add(&mut self, pass: bool) {
        self.done += 1;
        if !pass {
            self.failed += 1;
        }
        let every_s = if self.tty { 0.2 } else { 10.0 };
        let due = self.last.is_none_or(|t| t.elapsed().as_secs_f64() >= every_s);
        if due || self.done + self.already == self.total {
            self.last = Some(Instant::now());
            self.print();
        }
    }

    pub fn line(&self) -> String {
        let el = self.started.elapsed().as_secs_f64();
        let rate = self.done as f64 / el.max(1e-9);
        let left = self.total - self.already - self.done;
        let eta = if self.done > 0 { hms(left as f64 / rate) } else { "?".into() };
        let n = self.already + self.done;
        format!(
            "[{n}/{}] {:.0}% | {} failed | {:.2} runs/s | elapsed {} | ETA {eta}",
            self.total,
            100.0 * n as f64 / self.total.max(1) as f64,
            self.failed,
            rate,
            hms(el)
        )
    }

    fn print(&self) {
        if self.tty {
            eprint!("\r{}\x1b[K", self.line());
            if self.done + self.already == self.total {
                eprintln!();
            }
        } else {
            eprintln!("{}", self.line());
        }
    }
}

/// Fly `runs` on `jobs` threads, appending each record to `out` as it completes (flushed, so
/// a kill loses at most the runs in flight). Returns (runs flown, of which failed).
pub fn fly_all(
    c: &Campaign,
    runs: &[Run],
    jobs: usize,
    out: &Path,
    already: usize,
    total: usize,
) -> Result<(usize, usize), String> {
    let commit = commit();
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(out)
        .map_err(|e| format!("cannot open {}: {e}", out.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<Value>();
    let mut progress = Progress::new(total, already);
    let jobs = jobs.clamp(1, runs.len().max(1));
    // Each scenario flies on the calling thread: its stack is the worker's. The main thread
    // only writes the lines.
    std::thread::scope(|s| -> Result<(), String> {
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, commit) = (&next, &commit);
            std::thread::Builder::new()
                .stack_size(16 << 20)
                .spawn_scoped(s, move || loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(run) = runs.get(i) else { break };
                    if tx.send(execute(c, run, commit)).is_err() {
                        break;
                    }
                })
                .map_err(|e| format!("cannot start a worker thread: {e}"))?;
        }
        drop(tx);
        for rec in rx {
            let line = serde_json::to_string(&rec).expect("json");
            writeln!(w, "{line}")
                .and_then(|_| w.flush())
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            progress.add(rec["pass"].as_bool().unwrap_or(false));
        }
        Ok(())
    })?;
    Ok((progress.done, progress.failed))
}

/// `campaign FILE --out DIR [--shard I/N]` without Slurm: fly what runs.jsonl lacks.
pub fn run_local(
    c: &Campaign,
    out_dir: &Path,
    jobs: usize,
    shard: Option<(usize, usize)>,
) -> Result<(usize, usize), String> {
    std::fs::create_dir_all(out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let runs_path = out_dir.join("runs.jsonl");
    let done = read_runs(&runs_path)?;
    let mine = match shard {
        Some((i, n)) => c.shard(i, n),
        None => c.runs(),
    };
    let total = mine.len();
    let todo = pending(mine, &done);
    let already = total - todo.len();
    if already > 0 {
        eprintln!("resuming: {already} of {total} runs already in {}", runs_path.display());
    }
    eprintln!("{}: {} runs to fly on {jobs} worker threads", c.name, todo.len());
    let res = fly_all(c, &todo, jobs, &runs_path, already, total)?;
    // Complete: the records in run order (they were written in the order they finished).
    if read_runs(&runs_path)?.len() >= total {
        merge(&[], &runs_path)?;
    }
    Ok(res)
}

/// Merge the records of `sources` into `dest` (one per key, in run-index order), written to a
/// temporary file first and renamed over it.
pub fn merge(sources: &[PathBuf], dest: &Path) -> Result<usize, String> {
    let mut by_key: BTreeMap<String, Value> = BTreeMap::new();
    for s in sources.iter().chain(std::iter::once(&dest.to_path_buf())) {
        for v in read_runs(s)? {
            by_key.entry(v["key"].as_str().unwrap_or("").to_string()).or_insert(v);
        }
    }
    let mut recs: Vec<Value> = by_key.into_values().collect();
    recs.sort_by_key(|v| v["index"].as_u64().unwrap_or(u64::MAX));
    let tmp = dest.with_extension("jsonl.tmp");
    let mut text = String::new();
    for r in &recs {
        text.push_str(&serde_json::to_string(r).expect("json"));
        text.push('\n');
    }
    std::fs::write(&tmp, text).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, dest).map_err(|e| format!("cannot write {}: {e}", dest.display()))?;
    Ok(recs.len())
}

/// Parse `I/N` (0 <= I < N).
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard: expected I/N with 0 <= I < N, got `{s}`");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Read a runs file line by line counting records (for progress while shards run).
pub fn count_lines(path: &Path) -> usize {
    std::fs::File::open(path).map(|f| std::io::BufReader::new(f).lines().count()).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = r#"
name = "t"
scenarios = ["hover-attitude", "vtol-mission"]
[axes]
seed = { from = 1, to = 3 }
wind_speed_m_s = [0, 5]
wind_from_deg = { from = 0, to = 270, step = 90 }
fault = ["none", "kick"]
[axes.params]
Q_A_RAT_RLL_P = [10.0, 12.0]
[faults.kick]
pulses = [{ start_s = 5, duration_s = 2, torque_body_nm = [5, 0, 0] }]
gps_outages = [{ start_s = 30, duration_s = 10 }]
"#;

    fn err(text: &str) -> String {
        Campaign::parse(text).unwrap_err()
    }

    #[test]
    fn parses_axes_in_the_fixed_order() {
        let c = Campaign::parse(SMALL).unwrap();
        let names: Vec<&str> = c.axes.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(
            names,
            ["wind_speed_m_s", "wind_from_deg", "fault", "param.Q_A_RAT_RLL_P", "seed"]
        );
        assert_eq!(c.axes[1].values, [0.0, 90.0, 180.0, 270.0].map(AxisValue::Num).to_vec());
        assert_eq!(c.axes[4].values, (1..=3).map(AxisValue::Int).collect::<Vec<_>>());
        assert_eq!(c.faults["kick"].pulses[0].torque_body_nm, [5.0, 0.0, 0.0]);
        assert_eq!(c.faults["kick"].gps_outages, [GpsOutage { start_s: 30.0, duration_s: 10.0 }]);
    }

    #[test]
    fn errors_name_the_problem() {
        // (campaign file, what its error must say)
        let cases: &[(&str, &[&str])] = &[
            ("scenarios = [\"hover-atitude\"]", &["unknown scenario `hover-atitude`", "hover-attitude"]),
            ("scenarios = [\"hover-attitude\"]\n[axes.params]\nQ_A_RAT_RLL_Q = [1]", &["unknown parameter `Q_A_RAT_RLL_Q`"]),
            ("scenarios = [\"hover-attitude\"]\n[axes]\nwind_speed_m_s = []", &["axis `wind_speed_m_s` is empty"]),
            ("scenarios = [\"hover-attitude\"]\n[axes]\nseed = { from = 5, to = 1 }", &["axis `seed` is empty"]),
            ("scenarios = [\"hover-attitude\"]\n[axes]\nwind_speed = [1]", &["unknown axis `wind_speed`", "wind_speed_m_s"]),
            ("scenarios = [\"hover-attitude\"]\n[axes]\nfault = [\"gust\"]", &["unknown fault `gust`"]),
            ("scenarios = [\"hover-attitude\"]\n[axes.params]\nQ_A_RAT_RLL_P = [500]", &["outside its range"]),
            ("scenarios = [\"hover-attitude\"]\n[axes]\nbattery_charge = [1.5]", &["outside [0, 1]"]),
            ("scenarios = []", &["`scenarios` is empty"]),
            ("scenarios = [\"hover-attitude\"]\n[axes]\nwind_from_deg = { from = 0, to = 90, step = 0 }", &["step must be > 0"]),
            ("scenarios = [\"hover-attitude\"]\nseeds = [1]", &["unknown key `seeds`"]),
            ("scenarios = [\"hover-attitude\"]\n[axes]\nwind_speed_m_s = [0, 2, 0.0]", &["lists 0 twice"]),
            ("scenarios = [\"hover-attitude\", \"hover-attitude\"]", &["listed twice"]),
            ("scenarios = [\"hover-attitude\"\n", &["not valid TOML"]),
        ];
        for (file, needles) in cases {
            let e = err(file);
            assert!(needles.iter().all(|n| e.contains(n)), "{file}: {e}");
        }
    }

    #[test]
    fn product_covers_every_combination_once() {
        let c = Campaign::parse(SMALL).unwrap();
        assert_eq!(c.run_count(), 2 * 2 * 4 * 2 * 2 * 3);
        let runs = c.runs();
        let keys: HashSet<String> = runs.iter().map(Run::key).collect();
        assert_eq!(keys.len(), runs.len());
        // Seed fastest, scenario slowest.
        assert_eq!(runs[0].key(), "hover-attitude wind_speed_m_s=0 wind_from_deg=0 fault=none param.Q_A_RAT_RLL_P=10 seed=1");
        assert_eq!(runs[1].seed(), 2);
        assert_eq!(runs[3].axes[3].1, AxisValue::Num(12.0));
        assert_eq!(runs[runs.len() / 2].scenario, "vtol-mission");
        let last = runs.last().unwrap();
        assert_eq!(last.key(), "vtol-mission wind_speed_m_s=5 wind_from_deg=270 fault=kick param.Q_A_RAT_RLL_P=12 seed=3");
        // Without axes: one run per scenario at seed 1.
        let one = Campaign::parse("scenarios = [\"hover-attitude\"]").unwrap();
        assert_eq!(one.runs().len(), 1);
        assert_eq!(one.run(0).seed(), 1);
    }

    #[test]
    fn variation_and_replay_follow_the_axes() {
        let c = Campaign::parse(SMALL).unwrap();
        let run = c
            .runs()
            .into_iter()
            .find(|r| {
                r.key().contains(
                    "wind_speed_m_s=5 wind_from_deg=90 fault=kick param.Q_A_RAT_RLL_P=12 seed=2",
                )
            })
            .unwrap();
        let v = c.variation(&run);
        // From the east: the air moves west.
        let w = v.wind_ned_m_s();
        assert!(w[0].abs() < 1e-9 && (w[1] + 5.0).abs() < 1e-9, "{w:?}");
        assert_eq!(v.params, vec![(Params::find("Q_A_RAT_RLL_P").unwrap(), 12.0)]);
        assert_eq!(v.pulses.len(), 1);
        let args = run.replay_args(&c);
        assert_eq!(
            args.join(" "),
            "run hover-attitude --wind-speed 5 --wind-from 90 --pulse 5,2,5,0,0,0,0,0 --gps-outage 30,10 --param Q_A_RAT_RLL_P=12 --seed 2"
        );
        // The replay options give the same variation back.
        let mut back = Variation::default();
        let mut i = 2;
        while i < args.len() {
            if args[i] != "--seed" {
                assert!(parse_variation_arg(&args, &mut i, &mut back).unwrap(), "{}", args[i]);
            } else {
                i += 1;
            }
            i += 1;
        }
        assert_eq!(back, v);
    }

    #[test]
    fn the_default_variation_flies_the_scenario_unchanged_and_axes_act() {
        let opts = Options { seed: Some(2), ..Options::default() };
        let plain = scenarios::run("hover-attitude", &opts).unwrap();
        let varied = fly("hover-attitude", &opts, &Variation::default()).unwrap();
        for (k, v) in &plain.figures {
            assert_eq!(varied.get(k), Some(*v), "{k}");
        }
        let energy = varied.get("energy_used_wh").unwrap();
        assert!(energy > 1.0, "{energy}");
        // 0.5 kg more to hold up: more energy for the same flight.
        let heavy = Variation { mass_delta_kg: 0.5, ..Variation::default() };
        let e_heavy = fly("hover-attitude", &opts, &heavy).unwrap().get("energy_used_wh").unwrap();
        assert!(e_heavy > energy * 1.05, "{e_heavy} vs {energy}");
        // A parameter override is flown even where the scenario sets the parameter itself
        // (hover-attitude sets Q_A_ANG_YAW_P to 0): a soft roll loop tilts further.
        let soft_roll = Variation {
            params: vec![(Params::find("Q_A_RAT_RLL_P").unwrap(), 3.0)],
            ..Variation::default()
        };
        let soft = fly("hover-attitude", &opts, &soft_roll).unwrap();
        assert!(soft.get("peak_roll_deg").unwrap() > plain.get("peak_roll_deg").unwrap() * 1.2);
        // A panicking or unknown scenario: a failed run with the reason, or none.
        assert!(fly("no-such-scenario", &opts, &Variation::default()).is_none());
    }

    #[test]
    fn shards_partition_the_runs() {
        let c = Campaign::parse(SMALL).unwrap();
        let all: Vec<String> = c.runs().iter().map(Run::key).collect();
        for n in [1, 2, 3, 7, all.len(), all.len() + 5] {
            let mut seen: Vec<(usize, String)> = Vec::new();
            for i in 0..n {
                let s = c.shard(i, n);
                // Balanced to one run.
                assert!(s.len() == all.len() / n || s.len() == all.len() / n + 1);
                seen.extend(s.iter().map(|r| (r.index, r.key())));
            }
            seen.sort();
            assert_eq!(seen.len(), all.len(), "{n} shards");
            for (k, (i, key)) in seen.iter().enumerate() {
                assert_eq!((*i, key), (k, &all[k]));
            }
        }
        assert_eq!(parse_shard("2/4"), Ok((2, 4)));
        for bad in ["4/4", "1", "a/2", "0/0"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn resume_skips_what_is_there_and_drops_a_cut_line() {
        let dir = std::env::temp_dir().join(format!("campaign-resume-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("runs.jsonl");
        let c = Campaign::parse(SMALL).unwrap();
        let runs = c.runs();
        let line =
            |r: &Run| format!("{{\"key\":\"{}\",\"index\":{},\"pass\":true}}\n", r.key(), r.index);
        let mut text = line(&runs[0]) + &line(&runs[5]);
        text.push_str("{\"key\":\"hover-att");
        std::fs::write(&path, &text).unwrap();
        let done = read_runs(&path).unwrap();
        assert_eq!(done.len(), 2);
        // The cut line is gone from the file: appending goes on at a line start.
        assert!(std::fs::read_to_string(&path).unwrap().ends_with("true}\n"));
        let todo = pending(runs.clone(), &done);
        assert_eq!(todo.len(), runs.len() - 2);
        assert!(todo.iter().all(|r| r.index != 0 && r.index != 5));
        // A bad line in the middle is an error, and the file is left as it is.
        let bad = line(&runs[0]) + "not json\n" + &line(&runs[1]);
        std::fs::write(&path, &bad).unwrap();
        let e = read_runs(&path).unwrap_err();
        assert!(e.contains("line 2 is not a run record"), "{e}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), bad);
        // Merge: one record per key, in index order.
        let a = dir.join("a.jsonl");
        let b = dir.join("b.jsonl");
        std::fs::write(&a, line(&runs[3]) + &line(&runs[1])).unwrap();
        std::fs::write(&b, line(&runs[2]) + &line(&runs[1])).unwrap();
        let merged = dir.join("merged.jsonl");
        assert_eq!(merge(&[a, b], &merged).unwrap(), 3);
        let m = read_runs(&merged).unwrap();
        let idx: Vec<u64> = m.iter().map(|v| v["index"].as_u64().unwrap()).collect();
        assert_eq!(idx, [1, 2, 3]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
