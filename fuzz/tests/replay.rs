//! Every fuzz target's body on its seed corpus (`fuzz/corpus/TARGET/`) and on every input that
//! once failed (`fuzz/regressions/TARGET/`), on stable, in the normal `cargo test`: the same
//! functions libFuzzer runs (`fuzz/libfuzzer/fuzz_targets/`).

use std::path::{Path, PathBuf};

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

fn replay(kind: &str) -> usize {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(kind);
    let mut n = 0;
    for (name, body) in pacflyer_fuzz::TARGETS {
        for f in files(&root.join(name)) {
            let data = std::fs::read(&f).unwrap();
            let run = std::panic::catch_unwind(|| body(&data));
            assert!(run.is_ok(), "{} fails", f.display());
            n += 1;
        }
    }
    n
}

/// The committed corpus, every past failure and the seeds as generated now all pass. (The
/// committed seeds may lag the generator, e.g. after a parameter was added: they are still
/// valid inputs; `cargo run -p pacflyer-fuzz --bin fuzz-seeds` writes them anew.)
#[test]
fn the_corpus_the_seeds_and_every_past_failure_pass() {
    for (name, body) in pacflyer_fuzz::TARGETS {
        let seeds = pacflyer_fuzz::seeds::seeds(name);
        assert!(seeds.len() >= 2, "{name}: seeds");
        for (file, bytes) in seeds {
            let run = std::panic::catch_unwind(|| body(&bytes));
            assert!(run.is_ok(), "the generated seed {name}/{file} fails");
        }
    }
    assert!(replay("corpus") >= 12);
    replay("regressions");
}

/// The seeds reach deep: the upload seed stores its mission, the parameter seed sets what a
/// valid PARAM_SET sets and nothing else, across a restart.
#[test]
fn the_seeds_do_what_they_say() {
    let seed = |target: &str, file: &str| {
        let seeds = pacflyer_fuzz::seeds::seeds(target);
        seeds.into_iter().find(|(f, _)| f == file).unwrap().1
    };
    let mission = pacflyer_fuzz::mission_upload::upload(&seed("mission_upload", "upload-download"));
    let commands: Vec<u16> = mission.iter().map(|i| i.command).collect();
    assert_eq!(commands, [16, 84, 16, 85]);
    let p = pacflyer_fuzz::param_set::sets(&seed("param_set", "set-restart-read"));
    let get = |name| p.get_index(pacflyer_autopilot::params::Params::find(name).unwrap()).unwrap();
    assert_eq!((get("BATT_LOW_TIMER"), get("SYSID_THISMAV")), (7.0, 1.0));
}
