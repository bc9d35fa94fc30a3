//! The thesis report (`scenario report --out DIR`): every scenario over seeds 1-10 on all
//! cores (a campaign, DIR/runs.jsonl), one PNG per figure of the thesis's simulations with the
//! quantities and time span of that figure (seed 1, traced), the plant's level-flight trim
//! table with its plot, and DIR/report.md tying them together. The pass column is each
//! scenario's own checks (the `pass` of its runs); nothing here judges a flight.

use crate::campaign::{self, Campaign};
use crate::report::Report;
use crate::scenarios::{self, Options, MIXER_REL_FLOOR};
use crate::scenarios_cruise::THESIS_T0;
use pacflyer_plant::environment::atmosphere;
use pacflyer_plant::model::Model;
use pacflyer_plant::{trim, Airframe};
use pacflyer_testkit::harness::{with_trace, Trace, TraceRow, Variation};
use plotters::prelude::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Options of one report.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// Seeds 1..=seeds for every scenario whose flight has noise (all but mixer-error).
    pub seeds: u64,
    pub jobs: usize,
    /// Only these scenarios (empty: every scenario).
    pub only: Vec<String>,
}

/// Where a figure's time axis starts in the traced flight.
#[derive(Clone, Copy, Debug)]
enum Start {
    /// At plant time 0 (the air start: the thesis's simulations start in the air too).
    Zero,
    /// At the scenario's `THESIS_T0` mark.
    Mark,
    /// This many seconds before the first disturbance torque.
    BeforeDisturbance(f64),
}

/// What a thesis figure plots: the group of panels (each three: x, y, z or roll, pitch, yaw).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Group {
    Attitude,
    Disturbance,
    Rates,
    Position,
    Velocity,
}

/// One of the thesis's simulations and its figure.
struct Thesis {
    scenario: &'static str,
    figure: &'static str,
    /// What the thesis says of the outcome (in the project's words).
    outcome: &'static str,
    /// The figures of merit shown in the table (min-max over the seeds).
    figures: &'static [&'static str],
    span_s: f64,
    start: Start,
    groups: &'static [Group],
    /// What time 0 of the figure is in the flight.
    t0: &'static str,
    /// How and why the project's flight differs from the thesis's, if it does.
    differs: &'static str,
}

const THESES: [Thesis; 7] = [
    Thesis {
        scenario: "hover-attitude",
        figure: "3.10",
        outcome: "hover attitude control stabilises the airframe after 5 N m roll and 3 N m pitch disturbances of 2 s",
        figures: &["peak_roll_deg", "peak_pitch_deg", "recovery_roll_s", "recovery_pitch_s"],
        span_s: 20.0,
        start: Start::Zero,
        groups: &[Group::Attitude, Group::Disturbance, Group::Rates],
        t0: "the air start (hovering at 200 m; the disturbances at 5 and 15 s)",
        differs: "QHOVER also holds the height (the thesis's attitude-only loop had no height hold)",
    },
    Thesis {
        scenario: "hover-position",
        figure: "3.11",
        outcome: "position control at (200, 0, -200) m rejects the same disturbances and returns to the reference",
        figures: &["peak_pos_err_m", "recovery_s", "peak_pos_dev_truth_m"],
        span_s: 30.0,
        start: Start::Zero,
        groups: &[Group::Attitude, Group::Disturbance, Group::Position],
        t0: "the air start (hovering at 200 m; the disturbances at 5 and 15 s)",
        differs: "",
    },
    Thesis {
        scenario: "cruise-open-loop",
        figure: "4.6",
        outcome: "without a controller the airframe flies on, aerodynamically stable, over about 50 s",
        figures: &["pitch_period_s", "damping_ratio", "amplitude_ratio_per_period"],
        span_s: 60.0,
        start: Start::Mark,
        groups: &[Group::Attitude, Group::Position],
        t0: "the switch to MANUAL with the sticks at the trim (every controller off)",
        differs: "a 2 N m pitch pulse 1 s in excites the pitch modes so that their damping can be measured",
    },
    Thesis {
        scenario: "cruise-attitude",
        figure: "4.7",
        outcome: "roll and pitch regulated within about 2 to 3 s, without overshoot",
        figures: &["peak_roll_deg", "regulate_roll_s", "overshoot_roll_pct", "peak_pitch_deg", "regulate_pitch_s", "overshoot_pitch_pct"],
        span_s: 15.0,
        start: Start::BeforeDisturbance(1.0),
        groups: &[Group::Attitude, Group::Disturbance],
        t0: "1 s before the roll disturbance",
        differs: "4 N m roll and 2 N m pitch for 1 s, 10 s apart. The thesis's figure plots moments on axes to 200 N m (x) and 100 N m (y), beyond what this airframe's surfaces can answer at 20 m/s: full aileron gives about 28 N m of roll, full elevator about 4.5 N m of pitch (tail 0.045 m2 on a 1 m arm, lift slope 4.2 /rad at aspect ratio 4, 10 deg of elevator at 0.6 effectiveness, 230 Pa); pulses inside that authority test what the thesis's plot shows, the regulation. The 15 s span then holds only the first 3 s after the pitch pulse",
    },
    Thesis {
        scenario: "cruise-bearing",
        figure: "4.8",
        outcome: "from 180 m and 60 deg to 200 m and 0 deg: the bearing reached in about 10 s without overshoot",
        figures: &["heading_5deg_s", "heading_overshoot_deg", "alt_2m_s", "min_airspeed_m_s"],
        span_s: 30.0,
        start: Start::Mark,
        groups: &[Group::Attitude, Group::Position],
        t0: "the reposition from 180 m / 60 deg to 200 m / 0 deg",
        differs: "",
    },
    Thesis {
        scenario: "transition-forward",
        figure: "5.4",
        outcome: "hover to cruise: about 20 deg of tilt to 15 m/s, then full tilt and the hover controller off; accelerates without becoming unstable",
        figures: &["duration_s", "alt_change_m", "alt_loss_m", "elevator_saturated_max_s", "min_airspeed_margin_m_s"],
        span_s: 30.0,
        start: Start::Mark,
        groups: &[Group::Attitude, Group::Velocity],
        t0: "DO_VTOL_TRANSITION to FW",
        differs: "ArduPlane's transition (Q_TRANS_*, the hand-off at the airspeed the core derives from the stall speed) instead of the thesis's fixed 20 deg",
    },
    Thesis {
        scenario: "transition-back",
        figure: "5.5",
        outcome: "cruise at 20 m/s to hover with the hover controller on: it slows down while keeping the airframe stable",
        figures: &["time_to_1m_s_s", "alt_change_m", "peak_pitch_deg", "start_speed_m_s"],
        span_s: 30.0,
        start: Start::Mark,
        groups: &[Group::Attitude, Group::Velocity],
        t0: "DO_VTOL_TRANSITION to MC",
        differs: "ArduPlane's back transition (Q_TRANS_DECEL) through the shipped code",
    },
];

/// Figures every flight reports (the estimator's error, energy, time): left out of the
/// every-scenario table, which shows the scenario's own.
const COMMON_FIGURES: [&str; 8] = [
    "alt_err_rms_m",
    "att_err_max_deg",
    "att_err_rms_deg",
    "pos_err_rms_m",
    "energy_used_wh",
    "simulated_s",
    "touchdown_speed_m_s",
    "touchdown_sink_m_s",
];

/// What the report says when a flight ends before its figure's span does.
pub const SHORT_FLIGHT: &str = "The flight ends";

/// The trace's sample interval (s): fine enough for the thesis's 2 s pulses and rates.
const TRACE_EVERY_S: f64 = 0.02;
/// Figure size (pixels): small enough to commit, large enough to read.
const FIG_W: u32 = 900;
const FIG_H: u32 = 600;

fn register_font() {
    // DejaVu Sans compiled in (the `dejavu` crate), so drawing needs no system fonts.
    let _ =
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
}

/// The campaign of every scenario that flies (all but mixer-error) over seeds 1..=seeds.
fn campaign_text(names: &[&str], seeds: u64) -> String {
    let list: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    format!(
        "name = \"thesis-report\"\nscenarios = [{}]\n[axes]\nseed = {{ from = 1, to = {seeds} }}\n",
        list.join(", ")
    )
}

/// Fly everything and write DIR/report.md and its figures; the report's text. `Err` on I/O
/// or campaign errors; failed scenarios are in the report, not an error.
pub fn write(dir: &Path, o: &ReportOptions) -> Result<String, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    register_font();
    let started = std::time::Instant::now();
    let all = scenarios::all_names();
    let chosen: Vec<&str> = all
        .iter()
        .copied()
        .filter(|n| o.only.is_empty() || o.only.iter().any(|m| m == n))
        .collect();
    for n in &o.only {
        if !all.contains(&n.as_str()) {
            return Err(format!("unknown scenario {n}"));
        }
    }
    let flying: Vec<&str> = chosen.iter().copied().filter(|n| *n != "mixer-error").collect();
    // A fresh runs.jsonl: the report is of this checkout, not of an earlier one's runs.
    let runs_path = dir.join("runs.jsonl");
    let _ = std::fs::remove_file(&runs_path);
    let mut runs: Vec<Value> = Vec::new();
    if !flying.is_empty() {
        let c = Campaign::parse(&campaign_text(&flying, o.seeds))?;
        campaign::run_local(&c, dir, o.jobs, None)?;
        runs = campaign::read_runs(&runs_path)?;
    }
    let campaign_s = started.elapsed().as_secs_f64();
    let mut by_scenario: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for r in runs {
        by_scenario.entry(r["scenario"].as_str().unwrap_or("").to_string()).or_default().push(r);
    }
    let mixer = chosen.contains(&"mixer-error").then(scenarios::mixer_error);

    let mut md = String::new();
    let commit = campaign::commit();
    let _ = writeln!(md, "# PacFlyer: the thesis's simulations and every scenario\n");
    let _ = writeln!(
        md,
        "Made by `cargo run --release --bin scenario -- report --out DIR` at commit `{commit}`: \
         every scenario flown in process (the core against the plant, docs/scenarios.md) over \
         seeds 1-{} on {} worker threads ({:.0} s), mixer-error (no noise) once. The pass \
         column counts the runs whose own checks passed; the figures are the range over the \
         seeds. The thesis is Verling & Zilly 2013 (docs/airframe.md). Each figure below \
         plots the quantities of the thesis's figure over its time span, from seed 1 (truth \
         solid, the core's estimate dashed where the thesis plots attitude).\n",
        o.seeds, o.jobs, campaign_s
    );
    let _ = writeln!(md, "## The thesis's simulations\n");
    let _ = writeln!(
        md,
        "| scenario | thesis figure | thesis outcome | this project's figures | pass |\n|---|---|---|---|---|"
    );
    if let Some(m) = &mixer {
        let _ = writeln!(
            md,
            "| `mixer-error` | [3.7](fig-3.7.png), [3.8](fig-3.8.png) | the decoupling's relative error about 20 % at worst, sharp rises near 0 N m where the absolute error is small | {} | {} |",
            figures_of_report(m, &["worst_rel", "worst_abs_torque_nm", "thesis_worst_rel_tz", "worst_rel_tz"]),
            if m.pass { "1/1" } else { "**0/1**" }
        );
    }
    let mut figs = String::new();
    for t in THESES.iter().filter(|t| chosen.contains(&t.scenario)) {
        let recs = by_scenario.get(t.scenario).map(Vec::as_slice).unwrap_or(&[]);
        let file = format!("fig-{}.png", t.figure);
        let _ = writeln!(
            md,
            "| `{}` | [{}]({file}) | {} | {} | {} |",
            t.scenario,
            t.figure,
            t.outcome,
            figures_of_runs(recs, t.figures),
            pass_cell(recs)
        );
        let plotted = plot_thesis(dir, t, &file)?;
        let _ = writeln!(figs, "### Figure {}: `{}`\n", t.figure, t.scenario);
        if !t.differs.is_empty() {
            let _ = writeln!(figs, "Differs from the thesis: {}.\n", t.differs);
        }
        let _ = writeln!(figs, "{plotted}\n\n![figure {}]({file})\n", t.figure);
    }
    if let Some(m) = &mixer {
        plot_mixer(dir)?;
        let _ = writeln!(
            figs,
            "### Figures 3.7 and 3.8: `mixer-error`\n\nThe error in the yaw torque tz that the \
             plant's exact rotor model makes of the wanted (Fz, tx, ty, tz), over the grid of \
             the hover envelope ({} points), against the wanted tz: the thesis's small-angle \
             A^-1 and the mixer the core flies. Relative errors where |tz| >= {} N m.\n\n\
             ![figure 3.7](fig-3.7.png)\n\n![figure 3.8](fig-3.8.png)\n",
            m.get("grid_points").unwrap_or(f64::NAN),
            MIXER_REL_FLOOR[3]
        );
    }
    let _ = writeln!(md, "\n{figs}");
    trim_section(dir, &mut md)?;

    let _ = writeln!(md, "## Every scenario\n");
    let _ = writeln!(
        md,
        "Beyond the thesis: whole missions, modes and failures (targets in docs/scenarios.md). \
         The figures are the first four the scenario reports, range over the seeds.\n"
    );
    let _ = writeln!(md, "| scenario | thesis figure | figures | pass |\n|---|---|---|---|");
    for (name, recs) in &by_scenario {
        let fig =
            THESES.iter().find(|t| t.scenario == name).map_or("beyond the thesis", |t| t.figure);
        let keys: Vec<String> = recs
            .first()
            .and_then(|r| r["metrics"].as_object())
            .map(|m| {
                m.keys()
                    .filter(|k| !COMMON_FIGURES.contains(&k.as_str()))
                    .take(4)
                    .cloned()
                    .collect()
            })
            .unwrap_or_default();
        let keys: Vec<&str> = keys.iter().map(String::as_str).collect();
        let _ = writeln!(
            md,
            "| `{name}` | {fig} | {} | {} |",
            figures_of_runs(recs, &keys),
            pass_cell(recs)
        );
    }
    let failed: Vec<String> = by_scenario
        .values()
        .flatten()
        .filter(|r| r["pass"].as_bool() != Some(true))
        .map(|r| {
            format!(
                "- `{}` seed {}: {} (`{}`)",
                r["scenario"].as_str().unwrap_or(""),
                r["seed"],
                r["failures"].as_array().map_or(String::new(), |f| {
                    f.iter().filter_map(Value::as_str).collect::<Vec<_>>().join("; ")
                }),
                r["replay"].as_str().unwrap_or("")
            )
        })
        .collect();
    if !failed.is_empty() {
        let _ = writeln!(md, "\n### Failed runs\n\n{}", failed.join("\n"));
    }
    let _ = writeln!(
        md,
        "\nEvery run (figures, failures, replay command): `runs.jsonl` beside this file where \
         the report was made (not kept in the committed copy)."
    );
    let path = dir.join("report.md");
    std::fs::write(&path, &md).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(md)
}

fn pass_cell(recs: &[Value]) -> String {
    let ok = recs.iter().filter(|r| r["pass"].as_bool() == Some(true)).count();
    if recs.is_empty() {
        "not flown".into()
    } else if ok == recs.len() {
        format!("{ok}/{}", recs.len())
    } else {
        format!("**{ok}/{}**", recs.len())
    }
}

fn fmt_num(x: f64) -> String {
    if x.abs() >= 100.0 {
        format!("{x:.0}")
    } else if x.abs() >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.2}")
    }
}

/// `name a-b` for each of `keys` over the runs (one value when they agree).
fn figures_of_runs(recs: &[Value], keys: &[&str]) -> String {
    let mut parts = Vec::new();
    for k in keys {
        let v: Vec<f64> = recs.iter().filter_map(|r| r["metrics"][*k].as_f64()).collect();
        if v.is_empty() {
            continue;
        }
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if fmt_num(lo) == fmt_num(hi) {
            parts.push(format!("{k} {}", fmt_num(lo)));
        } else {
            parts.push(format!("{k} {}-{}", fmt_num(lo), fmt_num(hi)));
        }
    }
    parts.join(", ")
}

fn figures_of_report(r: &Report, keys: &[&str]) -> String {
    keys.iter()
        .filter_map(|k| r.get(k).map(|v| format!("{k} {}", fmt_num(v))))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Seed 1 of `t.scenario`, traced; its window cut and drawn to DIR/file. The sentence saying
/// which time the figure's 0 is.
fn plot_thesis(dir: &Path, t: &Thesis, file: &str) -> Result<String, String> {
    let opts = Options { seed: Some(1), ..Options::default() };
    let (report, trace) =
        with_trace(TRACE_EVERY_S, || campaign::fly(t.scenario, &opts, &Variation::default()));
    let pass = report.map(|r| r.pass).unwrap_or(false);
    let (harness, t0, how) = window_start(&trace, t);
    let rows = trace.window(harness, t0, t0 + t.span_s + 1e-6);
    let title = format!(
        "Fig. {} like-for-like: {} (seed 1, {}; blue truth, red dashed estimate)",
        t.figure,
        t.scenario,
        if pass { "passed" } else { "FAILED" }
    );
    draw_groups(&dir.join(file), &title, &rows, t0, t.span_s, t.groups)?;
    let at = match how {
        Some(how) => format!("{how}: plant time {t0:.2} s"),
        None => format!("plant time {t0:.2} s"),
    };
    let mut text = format!(
        "Time 0 is {} ({at}); {:.0} s as in the thesis's figure. Blue: truth; red dashed: the \
         core's estimate.",
        t.t0, t.span_s
    );
    let last = rows.last().map_or(t0, |r| r.t_s);
    if last < t0 + t.span_s - 2.0 * TRACE_EVERY_S {
        let _ = write!(text, " {SHORT_FLIGHT} {:.1} s into the figure.", last - t0);
    }
    Ok(text)
}

/// Where the figure's time 0 is: the harness, the plant time and how it was found (`None`
/// when it is plant time 0 itself).
fn window_start(trace: &Trace, t: &Thesis) -> (u32, f64, Option<&'static str>) {
    match t.start {
        Start::Zero => (0, 0.0, None),
        Start::Mark => match trace.mark(THESIS_T0) {
            Some((h, s)) => (h, s, Some("the scenario's mark")),
            None => {
                let end = trace.rows.last().map_or(0.0, |r| r.t_s);
                (
                    0,
                    (end - t.span_s).max(0.0),
                    Some("the span before the flight's end (no mark found)"),
                )
            }
        },
        Start::BeforeDisturbance(before_s) => {
            let first = trace.rows.iter().find(|r| r.disturbance_nm.iter().any(|d| *d != 0.0));
            match first {
                Some(r) => (r.harness, (r.t_s - before_s).max(0.0), Some("from the disturbance")),
                None => (0, 0.0, Some("no disturbance found: from the air start")),
            }
        }
    }
}

struct Series {
    label: &'static str,
    color: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

struct Panel {
    title: String,
    y_label: &'static str,
    series: Vec<Series>,
}

impl Panel {
    /// A panel with one solid blue line.
    fn single(
        title: String,
        y_label: &'static str,
        label: &'static str,
        points: Vec<(f64, f64)>,
    ) -> Panel {
        let series = vec![Series { label, color: BLUE, dashed: false, points }];
        Panel { title, y_label, series }
    }
}

fn group_panels(g: Group, rows: &[TraceRow], t0: f64) -> Vec<Panel> {
    let first = rows.first().copied().unwrap_or_default();
    let line = |f: &dyn Fn(&TraceRow) -> f64| -> Vec<(f64, f64)> {
        rows.iter().map(|r| (r.t_s - t0, f(r))).collect()
    };
    let axes = ["roll", "pitch", "yaw"];
    let xyz = ["x", "y", "z"];
    (0..3)
        .map(|i| match g {
            Group::Attitude => Panel {
                title: format!("Attitude {}", axes[i]),
                y_label: "deg",
                series: vec![
                    Series {
                        label: "truth",
                        color: BLUE,
                        dashed: false,
                        points: line(&|r| r.euler_deg[i]),
                    },
                    Series {
                        label: "estimate",
                        color: RED,
                        dashed: true,
                        points: line(&|r| r.est_euler_deg[i]),
                    },
                ],
            },
            Group::Disturbance => Panel::single(
                format!("Disturbance torque {} (body)", xyz[i]),
                "N m",
                "torque",
                line(&|r| r.disturbance_nm[i]),
            ),
            Group::Rates => Panel::single(
                format!("Angular rate body {}", xyz[i]),
                "deg/s",
                "truth",
                line(&|r| r.rates_deg_s[i]),
            ),
            Group::Position => {
                // North and east from the window's start, height above the origin.
                let title = [
                    "Position north from the start",
                    "Position east from the start",
                    "Height above the origin",
                ][i];
                let f = move |r: &TraceRow| {
                    if i < 2 {
                        r.pos_ned_m[i] - first.pos_ned_m[i]
                    } else {
                        -r.pos_ned_m[2]
                    }
                };
                Panel::single(title.into(), "m", "truth", line(&f))
            }
            Group::Velocity => Panel::single(
                format!("Velocity {} (NED)", ["north", "east", "down"][i]),
                "m/s",
                "truth",
                line(&|r| r.vel_ned_m_s[i]),
            ),
        })
        .collect()
}

fn y_range(p: &Panel) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &p.series {
        for &(_, y) in &s.points {
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(0.5);
    (lo - pad, hi + pad)
}

/// An axis label without a trailing ".0" or a "-0".
fn tick(v: &f64) -> String {
    let a = v.abs();
    let s = if a >= 10.0 || (a - a.round()).abs() < 1e-9 {
        format!("{:.0}", v)
    } else if a >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    };
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        "0".into()
    } else {
        s
    }
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("plot: {e:?}")
}

fn draw_groups(
    path: &Path,
    title: &str,
    rows: &[TraceRow],
    t0: f64,
    span_s: f64,
    groups: &[Group],
) -> Result<(), String> {
    let panels: Vec<Panel> = groups.iter().flat_map(|g| group_panels(*g, rows, t0)).collect();
    let root = BitMapBackend::new(path, (FIG_W, FIG_H)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 18)).map_err(err)?;
    // One row per group, the three axes side by side (as the thesis's sub-figures).
    let areas = root.split_evenly((groups.len(), 3));
    for (area, p) in areas.iter().zip(&panels) {
        draw_panel(area, p, (0.0, span_s), "time [s]")?;
    }
    root.present().map_err(err)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
    x: (f64, f64),
    x_label: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = y_range(p);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 13))
        .margin(4)
        .x_label_area_size(26)
        .y_label_area_size(40)
        .build_cartesian_2d(x.0..x.1, lo..hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(6)
        .y_labels(5)
        .x_desc(x_label)
        .y_desc(p.y_label)
        .label_style(("sans-serif", 10))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(err)?;
    for s in &p.series {
        let style = ShapeStyle::from(&s.color).stroke_width(1);
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(s.points.iter().copied(), 4, 3, style))
                .map_err(err)?
                .label(s.label);
        } else {
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(err)?
                .label(s.label);
        }
    }
    Ok(())
}

/// Figures 3.7 (relative) and 3.8 (absolute) of the yaw torque error over the mixer grid.
fn plot_mixer(dir: &Path) -> Result<(), String> {
    let pts = scenarios::mixer_grid();
    for (file, rel) in [("fig-3.7.png", true), ("fig-3.8.png", false)] {
        let path = dir.join(file);
        let root = BitMapBackend::new(&path, (800, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let value = |got: f64, want: f64| {
            let e = (got - want).abs();
            if rel {
                (want.abs() >= MIXER_REL_FLOOR[3]).then(|| 100.0 * e / want.abs())
            } else {
                Some(e)
            }
        };
        let thesis: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|p| value(p.thesis[3], p.want[3]).map(|v| (p.want[3], v)))
            .collect();
        let core: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|p| value(p.core[3], p.want[3]).map(|v| (p.want[3], v)))
            .collect();
        let hi = thesis.iter().chain(&core).map(|p| p.1).fold(0.0, f64::max) * 1.1 + 1e-3;
        let (title, y) = if rel {
            ("Fig. 3.7 like-for-like: relative error of the yaw torque tz", "relative error [%]")
        } else {
            ("Fig. 3.8 like-for-like: absolute error of the yaw torque tz", "absolute error [N m]")
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-3.3f64..3.3, 0.0..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("wanted tz [N m]")
            .y_desc(y)
            .label_style(("sans-serif", 12))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(thesis.iter().map(|&(x, v)| Cross::new((x - 0.05, v), 4, RED)))
            .map_err(err)?
            .label("thesis's small-angle A^-1")
            .legend(|(x, y)| Cross::new((x, y), 4, RED));
        chart
            .draw_series(core.iter().map(|&(x, v)| Circle::new((x + 0.05, v), 3, BLUE)))
            .map_err(err)?
            .label("the core's mixer")
            .legend(|(x, y)| Circle::new((x, y), 3, BLUE));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(())
}

/// The plant's level-flight trim table (13-25 m/s) in the report, and its plot.
fn trim_section(dir: &Path, md: &mut String) -> Result<(), String> {
    let af = Airframe::pacflyer();
    let model = Model::new(&af);
    // The scenarios' cruise height: 200 m above the 488 m field.
    let alt_msl_m = 488.0 + 200.0;
    let rho = atmosphere(&af.environment, alt_msl_m).density_kg_m3;
    let pack_v = af.battery.nominal_v();
    let table = trim::level_table(&model, rho, pack_v, &trim::TABLE_SPEEDS_M_S);
    let _ = writeln!(
        md,
        "## The plant's level-flight trim\n\nStill air at {alt_msl_m:.0} m MSL (rho {rho:.3} \
         kg/m^3), front rotors forward, rear motor off, the throttle for the pack at its \
         nominal {pack_v:.1} V (plant/src/trim.rs; `cargo run -p pacflyer-plant --example trim` \
         prints the same table at 588 m). The trim solver does not limit the elevator; a row \
         beyond its travel (thesis table 3.2) is a speed the airframe cannot hold level.\n"
    );
    let _ = writeln!(
        md,
        "| true airspeed m/s | elevator deg (+ TE up) | throttle | pitch deg | front thrust N | front power W |\n|---|---|---|---|---|---|"
    );
    let e = &af.servos.elevator;
    let travel = |deg: f64| {
        if deg > e.deg_at_max {
            format!(" (beyond the {} deg up travel)", e.deg_at_max)
        } else if deg < e.deg_at_min {
            format!(" (beyond the {} deg down travel)", e.deg_at_min)
        } else {
            String::new()
        }
    };
    let mut pts: [Vec<(f64, f64)>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for (v, row) in &table {
        match row {
            Ok(t) => {
                let _ = writeln!(
                    md,
                    "| {v:.0} | {:.2}{} | {:.3} | {:.2} | {:.2} | {:.0} |",
                    t.elevator_rad.to_degrees(),
                    travel(t.elevator_rad.to_degrees()),
                    t.throttle,
                    t.pitch_rad.to_degrees(),
                    t.front_thrust_n,
                    t.front_electrical_power_w
                );
                pts[0].push((*v, t.elevator_rad.to_degrees()));
                pts[1].push((*v, t.throttle));
                pts[2].push((*v, t.pitch_rad.to_degrees()));
            }
            Err(e) => {
                let _ = writeln!(md, "| {v:.0} | does not trim: {e} | | | | |");
            }
        }
    }
    let path = dir.join("trim.png");
    let root = BitMapBackend::new(&path, (FIG_W, 320)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root =
        root.titled("Level-flight trim against true airspeed", ("sans-serif", 18)).map_err(err)?;
    let areas = root.split_evenly((1, 3));
    let names = [("Elevator (+ TE up)", "deg"), ("Throttle", "0..1"), ("Pitch", "deg")];
    for (i, area) in areas.iter().enumerate() {
        let p = Panel::single(names[i].0.into(), names[i].1, "trim", pts[i].clone());
        draw_panel(area, &p, (13.0, 25.0), "true airspeed [m/s]")?;
    }
    root.present().map_err(err)?;
    let _ = writeln!(md, "\n![trim](trim.png)\n");
    Ok(())
}
