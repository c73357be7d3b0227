//! The trapbench tables in README.md and BENCHMARKS.md are `docs/trapbench.json` as
//! `Results::markdown` renders it, the code trapbench prints them with: no figure there is
//! typed by hand. Regenerate with `trapbench --tables docs/trapbench.json`.

use std::path::Path;

use hyperguide_testing::trapbench::{Results, Spread};

const BEGIN: &str = "<!-- trapbench tables: `trapbench --tables docs/trapbench.json` -->\n";
const END: &str = "<!-- end of trapbench tables -->";

fn read(relative: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    std::fs::read_to_string(root.join(relative)).unwrap_or_else(|e| panic!("{relative}: {e}"))
}

#[test]
fn the_docs_tables_are_the_json_rendered() {
    let results: Results = serde_json::from_str(&read("docs/trapbench.json")).unwrap();
    let tables = results.markdown();
    for doc in ["README.md", "BENCHMARKS.md"] {
        let text = read(doc);
        let start = text
            .find(BEGIN)
            .unwrap_or_else(|| panic!("{doc} has no `{}`", BEGIN.trim()))
            + BEGIN.len();
        let length = text[start..]
            .find(END)
            .unwrap_or_else(|| panic!("{doc} has no `{END}`"));
        assert!(
            text[start..start + length] == tables,
            "{doc}'s trapbench tables are not docs/trapbench.json's: run \
             `trapbench --tables docs/trapbench.json` and paste them in"
        );
    }
}

/// Nearest-rank percentiles: of 1..=10, the median is 5, the 90th percentile 9 and the
/// maximum 10; NaN is left out, and nothing gives none.
#[test]
fn spreads_are_nearest_rank() {
    let spread = Spread::of((1..=10).rev().map(f64::from).chain([f64::NAN]));
    assert_eq!(
        (spread.p50, spread.p90, spread.max),
        (Some(5.0), Some(9.0), Some(10.0))
    );
    assert_eq!(Spread::of([]), Spread::default());
    assert_eq!(Spread::of([3.0]).p90, Some(3.0));
}
