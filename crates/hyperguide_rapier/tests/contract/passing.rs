//! Movers passing by (issue 21, SPEC §11 "Passing movers"): every seed of trapbench's
//! `moving` and `unlimited` families, patrols and debris, keeps the margin under the full
//! guidance.
//!
//! Before the pass was predicted, debris falling past a body holding its goal had the
//! filter brake along the pair's normal, down the debris's path: seeds 2, 6, 122 and 138
//! of `moving` came within the margin, three of them into contact. Before bodies without a
//! force limit were filtered, 31 seeds of `unlimited` came within it.

use hyperguide_testing::traps::{Variant, run_guided, scene};

fn keeps_the_margin(family: &str) {
    let (mut arrived, seeds) = (0usize, 200u64);
    for seed in 0..seeds {
        let outcome = run_guided(&scene(family, seed), Variant::Full, None);
        assert!(
            !outcome.contact && !outcome.within_margin,
            "{family} {seed}: {outcome:?}"
        );
        arrived += usize::from(outcome.arrived);
    }
    eprintln!("{family}: {arrived} of {seeds} arrived");
    assert!(
        arrived * 100 >= seeds as usize * 97,
        "{family}: {arrived} of {seeds}"
    );
}

#[test]
fn movers_pass_a_body_with_a_force_limit_without_coming_within_the_margin() {
    keeps_the_margin("moving");
}

#[test]
fn movers_pass_a_body_without_a_force_limit_without_coming_within_the_margin() {
    keeps_the_margin("unlimited");
}
