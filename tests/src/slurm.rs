//! `campaign FILE --out DIR --slurm`: the campaign as a Slurm job array of shards. Each array
//! task runs this same binary on its shard (`campaign DIR/campaign.toml --out
//! DIR/shards/I --shard I/N`); this process waits (squeue polling), finds the shards whose
//! runs are not all in their runs.jsonl, submits those once more (they resume), then merges
//! every shard's records into DIR/runs.jsonl and writes the report.
//!
//! A shard counts as done by its output, not by its exit status: a task that was killed after
//! writing every run is complete, one that exited 0 with runs missing is not.

use crate::campaign::{count_lines, merge, read_runs, Campaign};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// How the job array is submitted.
#[derive(Clone, Debug)]
pub struct SlurmOptions {
    pub shards: usize,
    pub cpus_per_task: usize,
    pub partition: Option<String>,
    pub time_limit: Option<String>,
    /// squeue polling period.
    pub poll: Duration,
}

pub fn shard_dir(out: &Path, i: usize) -> PathBuf {
    out.join("shards").join(i.to_string())
}

/// The batch script of the array: every task runs its shard with the binary at `exe`.
pub fn batch_script(exe: &Path, out: &Path, o: &SlurmOptions, name: &str) -> String {
    let mut s = String::from("#!/bin/sh\n");
    s.push_str(&format!("#SBATCH --job-name=campaign-{}\n", sanitize(name)));
    s.push_str(&format!("#SBATCH --output={}/slurm/shard-%a.log\n", out.display()));
    s.push_str(&format!("#SBATCH --cpus-per-task={}\n", o.cpus_per_task));
    s.push_str("#SBATCH --ntasks=1\n");
    if let Some(p) = &o.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &o.time_limit {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    s.push_str(&format!(
        "exec '{}' campaign '{}/campaign.toml' --out '{}/shards/'\"$SLURM_ARRAY_TASK_ID\" \
         --shard \"$SLURM_ARRAY_TASK_ID\"/{} --jobs \"${{SLURM_CPUS_PER_TASK:-{}}}\" --no-report\n",
        exe.display(),
        out.display(),
        out.display(),
        o.shards,
        o.cpus_per_task
    ));
    s
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' })
        .collect()
}

/// The shards whose runs are not all in their runs.jsonl.
pub fn incomplete_shards(c: &Campaign, out: &Path, shards: usize) -> Result<Vec<usize>, String> {
    let mut bad = Vec::new();
    for i in 0..shards {
        let have = read_runs(&shard_dir(out, i).join("runs.jsonl"))?;
        let keys: HashSet<&str> = have.iter().filter_map(|v| v["key"].as_str()).collect();
        if c.shard(i, shards).iter().any(|r| !keys.contains(r.key().as_str())) {
            bad.push(i);
        }
    }
    Ok(bad)
}

fn run(cmd: &mut Command) -> Result<String, String> {
    let o = cmd.output().map_err(|e| format!("cannot run {cmd:?}: {e} (is Slurm installed?)"))?;
    if !o.status.success() {
        return Err(format!(
            "{cmd:?} failed ({}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// Submit the array for `tasks`; the job id.
pub fn submit(script: &Path, tasks: &[usize]) -> Result<String, String> {
    let list: Vec<String> = tasks.iter().map(usize::to_string).collect();
    let out = run(Command::new("sbatch")
        .arg("--parsable")
        .arg(format!("--array={}", list.join(",")))
        .arg(script))?;
    // --parsable prints "jobid" or "jobid;cluster".
    Ok(out.split(';').next().unwrap_or("").to_string())
}

/// Wait until job `id` has left the queue, printing progress (runs in the shard files).
pub fn wait(id: &str, out: &Path, c: &Campaign, o: &SlurmOptions) -> Result<(), String> {
    let total = c.run_count();
    let started = Instant::now();
    let start_count = count_all(out, o.shards);
    let mut last_line = String::new();
    loop {
        let q = Command::new("squeue").args(["-h", "-j", id, "-o", "%i %T"]).output();
        let still = match q {
            Ok(q) if q.status.success() => {
                let text = String::from_utf8_lossy(&q.stdout).to_string();
                let states: Vec<&str> =
                    text.lines().filter_map(|l| l.split_whitespace().nth(1)).collect();
                (!states.is_empty()).then(|| summarize(&states))
            }
            // squeue forgets finished jobs after MinJobAge and then calls the id invalid.
            Ok(q) if String::from_utf8_lossy(&q.stderr).contains("Invalid job id") => None,
            Ok(q) => {
                return Err(format!("squeue failed: {}", String::from_utf8_lossy(&q.stderr).trim()))
            }
            Err(e) => return Err(format!("cannot run squeue: {e}")),
        };
        let n = count_all(out, o.shards);
        let el = started.elapsed().as_secs_f64();
        let rate = (n - start_count.min(n)) as f64 / el.max(1e-9);
        let eta = if rate > 0.0 {
            crate::campaign::hms((total - n.min(total)) as f64 / rate)
        } else {
            "?".into()
        };
        let line = format!(
            "job {id}: {} | [{n}/{total}] runs written | ETA {eta}",
            still.clone().unwrap_or_else(|| "finished".into())
        );
        if line != last_line {
            eprintln!("{line}");
            last_line = line;
        }
        if still.is_none() {
            return Ok(());
        }
        std::thread::sleep(o.poll);
    }
}

fn summarize(states: &[&str]) -> String {
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for s in states {
        match counts.iter_mut().find(|c| c.0 == *s) {
            Some(c) => c.1 += 1,
            None => counts.push((s, 1)),
        }
    }
    counts.iter().map(|(s, n)| format!("{n} {s}")).collect::<Vec<_>>().join(", ")
}

fn count_all(out: &Path, shards: usize) -> usize {
    (0..shards).map(|i| count_lines(&shard_dir(out, i).join("runs.jsonl"))).sum()
}

/// The whole `--slurm` flow. `exe`: the binary the tasks run (this one). Ok(failed runs).
pub fn run_on_slurm(
    c: &Campaign,
    campaign_text: &str,
    out: &Path,
    exe: &Path,
    o: &SlurmOptions,
) -> Result<usize, String> {
    let out = std::path::absolute(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let exe = std::path::absolute(exe).map_err(|e| format!("{}: {e}", exe.display()))?;
    std::fs::create_dir_all(out.join("slurm"))
        .map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let copy = out.join("campaign.toml");
    if let Ok(prev) = std::fs::read_to_string(&copy) {
        if prev != campaign_text {
            return Err(format!(
                "{} holds another campaign (its campaign.toml differs): use a new --out directory",
                out.display()
            ));
        }
    }
    std::fs::write(&copy, campaign_text)
        .map_err(|e| format!("cannot write {}: {e}", copy.display()))?;
    let script = out.join("slurm").join("shards.sh");
    std::fs::write(&script, batch_script(&exe, &out, o, &c.name))
        .map_err(|e| format!("cannot write {}: {e}", script.display()))?;
    let mut todo = incomplete_shards(c, &out, o.shards)?;
    for attempt in 0..2 {
        if todo.is_empty() {
            break;
        }
        let id = submit(&script, &todo)?;
        eprintln!(
            "{}: submitted job {id}, {} shard(s) of {} ({} runs), script {}",
            c.name,
            todo.len(),
            o.shards,
            c.run_count(),
            script.display()
        );
        wait(&id, &out, c, o)?;
        todo = incomplete_shards(c, &out, o.shards)?;
        if !todo.is_empty() && attempt == 0 {
            eprintln!(
                "{}: shard(s) {todo:?} did not finish; submitting them once more (they resume)",
                c.name
            );
        }
    }
    let sources: Vec<PathBuf> =
        (0..o.shards).map(|i| shard_dir(&out, i).join("runs.jsonl")).collect();
    let n = merge(&sources, &out.join("runs.jsonl"))?;
    eprintln!("{}: merged {n} runs into {}", c.name, out.join("runs.jsonl").display());
    if !todo.is_empty() {
        return Err(format!(
            "shard(s) {todo:?} failed twice: their logs are {}/slurm/shard-I.log; the merged runs.jsonl \
             holds {n} of {} runs (run again to resubmit what is missing)",
            out.display(),
            c.run_count()
        ));
    }
    let recs = read_runs(&out.join("runs.jsonl"))?;
    Ok(recs.iter().filter(|r| r["pass"].as_bool() != Some(true)).count())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_is_done_when_all_its_runs_are_written() {
        let c = Campaign::parse(
            "scenarios = [\"hover-attitude\"]\n[axes]\nseed = { from = 1, to = 5 }",
        )
        .unwrap();
        let dir = std::env::temp_dir().join(format!("campaign-slurm-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        // Shard 0 of 2: seeds 1, 3, 5; shard 1: seeds 2, 4.
        for (i, idx) in [(0usize, vec![0usize, 2, 4]), (1, vec![1])] {
            std::fs::create_dir_all(shard_dir(&dir, i)).unwrap();
            let text: String = idx
                .iter()
                .map(|&k| format!("{{\"key\":\"{}\",\"index\":{k}}}\n", c.run(k).key()))
                .collect();
            std::fs::write(shard_dir(&dir, i).join("runs.jsonl"), text).unwrap();
        }
        assert_eq!(incomplete_shards(&c, &dir, 2).unwrap(), vec![1]);
        // A shard with no output at all is incomplete too.
        assert_eq!(incomplete_shards(&c, &dir, 3).unwrap(), vec![0, 1, 2]);
        let o = SlurmOptions {
            shards: 2,
            cpus_per_task: 2,
            partition: Some("p".into()),
            time_limit: None,
            poll: Duration::from_secs(1),
        };
        let s = batch_script(Path::new("/bin/scenario"), &dir, &o, "my campaign");
        assert!(s.contains("#SBATCH --job-name=campaign-my_campaign\n"), "{s}");
        assert!(
            s.contains("--shard \"$SLURM_ARRAY_TASK_ID\"/2 --jobs \"${SLURM_CPUS_PER_TASK:-2}\""),
            "{s}"
        );
        assert!(s.contains("#SBATCH --partition=p\n"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
