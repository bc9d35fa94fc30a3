//! `scenario report --out DIR` on a reduced set (one seed, hover-attitude and mixer-error):
//! the report's table takes its pass column from the scenarios' own checks, and the figures
//! are there at their size, over the thesis's full span.

use pacflyer_tests::scenarios::{self, Options};
use pacflyer_tests::thesis_report::{self, ReportOptions, SHORT_FLIGHT};

/// Width and height from a PNG's IHDR chunk.
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn report_on_a_reduced_set() {
    let dir = std::env::temp_dir().join(format!("pacflyer-thesis-report-{}", std::process::id()));
    let o = ReportOptions {
        seeds: 1,
        jobs: 1,
        only: vec!["hover-attitude".into(), "mixer-error".into()],
    };
    let md = thesis_report::write(&dir, &o).expect("report");
    let own = scenarios::run("hover-attitude", &Options { seed: Some(1), ..Options::default() })
        .expect("scenario");
    let cell = if own.pass { "| 1/1 |" } else { "| **0/1** |" };
    let row = md
        .lines()
        .find(|l| l.starts_with("| `hover-attitude` | [3.10](fig-3.10.png)"))
        .expect("hover-attitude's row in the thesis table");
    assert!(row.ends_with(cell), "pass column {row} is not the scenario's own {cell}");
    let mixer = scenarios::mixer_error();
    let row = md.lines().find(|l| l.starts_with("| `mixer-error` |")).expect("mixer row");
    assert!(row.ends_with(if mixer.pass { "| 1/1 |" } else { "| **0/1** |" }), "{row}");
    assert!(!md.contains(SHORT_FLIGHT), "a figure is shorter than the thesis's span");
    assert_eq!(png_size(&dir.join("fig-3.10.png")), (900, 600));
    assert_eq!(png_size(&dir.join("fig-3.7.png")), (800, 500));
    assert_eq!(png_size(&dir.join("fig-3.8.png")), (800, 500));
    assert_eq!(png_size(&dir.join("trim.png")), (900, 320));
    // The trim table: every speed from 13 to 25 m/s trims in level flight.
    for v in 13..=25 {
        let line = md.lines().find(|l| l.starts_with(&format!("| {v} | "))).expect("trim row");
        assert!(!line.contains("does not trim"), "{line}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
