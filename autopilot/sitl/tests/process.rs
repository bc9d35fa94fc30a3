//! The `pacflyer-sitl` executable as a user starts it: exit codes of the command line, a short
//! lockstep run with its plant child, and a mission file that cannot be read. The ground-station
//! flights of the same executable are the pytest suites in gcs-scripts/tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sitl(args: &[&str], state: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pacflyer-sitl"))
        .args(["--state-dir"])
        .arg(state)
        .args(["--no-default-links", "--no-tlog"])
        .args(args)
        .output()
        .expect("pacflyer-sitl starts")
}

fn state_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pacflyer-sitl-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn unknown_option_is_a_usage_error() {
    let d = state_dir("usage");
    let out = sitl(&["--no-such-option"], &d);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn unreadable_mission_file_is_a_usage_error_naming_the_file() {
    let d = state_dir("mission");
    let out = sitl(&["--mission", "/nonexistent/plan.plan"], &d);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/plan.plan"), "{err}");
}

#[test]
fn a_timed_run_flies_the_plant_in_lockstep_and_stops_cleanly() {
    let d = state_dir("duration");
    let out = sitl(&["--duration", "3", "--speedup", "max", "--wipe"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("lockstep"), "{err}");
    // The storage file was written where the state directory says.
    assert!(d.join("pacflyer-sitl.eeprom").exists(), "{err}");
}
