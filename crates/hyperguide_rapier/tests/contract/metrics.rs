//! trapbench's metrics against what they must read where the answer is known: a body
//! alone flies its straight line with no stop and spends twice its coast speed; the
//! exact law held by a wall is a deadlock, not a timeout; contacts are told apart by
//! kind; and the paper's row differs from the exact row where the two models differ.

use hyperguide_testing::traps::{Variant, run_guided, scene};

/// Alone in empty space, a body accelerates to its coast speed, coasts and brakes: its
/// path is its straight line, it never stops on the way, and `∫|a| dt` is twice the coast
/// speed (the approach within the smoothing length adds a little).
#[test]
fn a_body_alone_flies_straight_without_a_stop_and_spends_twice_its_coast_speed() {
    for seed in 0..4 {
        let trap = scene("wall", seed);
        let solo = run_guided(&trap.solo(), Variant::Exact, None);
        assert!(solo.arrived && !solo.contact, "wall {seed}: {solo:?}");
        let path = solo.path_ratio.expect("the body has a way to go");
        assert!((path - 1.0).abs() < 1e-3, "wall {seed}: path ratio {path}");
        assert_eq!(solo.stops, 0, "wall {seed}: {solo:?}");
        let twice = 2.0 * f64::from(trap.coast_speed);
        assert!(
            (solo.effort - twice).abs() < 0.05 * twice,
            "wall {seed}: effort {} against {twice}",
            solo.effort
        );
        assert!(!solo.deadlocked);
    }
}

/// The exact law before a wall comes to rest in front of it for good: a deadlock (and
/// its time counted at the deadline), and a true stall, where the full guidance goes
/// round and arrives.
#[test]
fn a_body_held_by_a_wall_is_a_deadlock_and_counts_at_the_deadline() {
    let trap = scene("wall", 0);
    let exact = run_guided(&trap, Variant::Exact, None);
    assert!(!exact.arrived && exact.deadlocked, "{exact:?}");
    let deadline = f64::from(trap.deadline() / trap.straight_time());
    assert_eq!(exact.counted_time_ratio, Some(deadline));
    // Its stall, replayed with no escape, stays stuck: a true stall, reported within the
    // detector's bound (2.4 windows) of slowing down.
    assert_eq!((exact.replayed, exact.true_stalls), (1, 1), "{exact:?}");
    let delay = exact.true_stall_delays[0].expect("the body had slowed down");
    assert!(delay > 0.0 && delay <= 2.4, "delay {delay} windows");
    let full = run_guided(&trap, Variant::Full, None);
    assert!(full.arrived && !full.deadlocked, "{full:?}");
    assert_eq!(full.counted_time_ratio, full.time_ratio);
    // The detour is longer than the straight line, and it is flown without stopping.
    assert!(full.path_ratio.unwrap() > 1.0, "{full:?}");
}

/// Head-on beams under the exact law touch each other, never an obstacle (there is
/// none); the paper's superquadric stand-in lets a ball into a wall's corner region.
#[test]
fn contacts_are_told_apart_by_kind() {
    let beams = scene("tight", 0);
    let exact = run_guided(&beams, Variant::Exact, None);
    assert!(
        exact.contact_agents && !exact.contact_obstacles,
        "{exact:?}"
    );
    let touched: Vec<u64> = (0..8)
        .filter(|&seed| {
            let paper = run_guided(&scene("wall", seed), Variant::Paper, None);
            assert!(
                !paper.contact_agents,
                "wall {seed}: one body cannot touch another"
            );
            paper.contact_obstacles
        })
        .collect();
    assert!(
        !touched.is_empty(),
        "the paper's model never let a body into the wall in seeds 0..8"
    );
}
