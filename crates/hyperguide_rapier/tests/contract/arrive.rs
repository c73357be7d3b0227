//! Always arrive (SPEC §10): the scenes that trap the paper's law (a wall, a cup, a
//! symmetric swap) arrive with no contact under the full guidance, `W` is accounted for
//! between switches, and the stall detector flags what is stuck and only that.

use glam::Vec3;
use hyperguide_field::{Deflection, Tuning};
use hyperguide_rapier::scenario::ScenarioWorld;
use hyperguide_rapier::{BodySettings, Escape, Guidance, GuidanceConfig, StepReport};
use hyperguide_testing::traps::{CONTACT, Kind, Variant, run_guided, scene, symmetric_swap};
use hyperguide_testing::{self as common, ball, free_space, goal};

/// Every seed of `seeds`: the full guidance arrives with no contact and no stall, and
/// where the exact law is trapped (does not arrive: it is held still, a deadlock), the
/// full guidance took a route and left it. At least half the seeds trap the exact law, so
/// the scene really traps.
fn escapes(family: &str, seeds: std::ops::Range<u64>) {
    let mut trapped = 0;
    for seed in seeds.clone() {
        let trap = scene(family, seed);
        let exact = run_guided(&trap, Variant::Exact, None);
        if !exact.arrived {
            trapped += 1;
            assert!(exact.deadlocked, "{family} {seed}: not held: {exact:?}");
        }
        let mut switches = 0;
        let mut observe = |_: &ScenarioWorld, report: &StepReport| {
            switches = switches.max(report.escape_switches);
        };
        let full = run_guided(&trap, Variant::Full, Some(&mut observe));
        assert!(full.arrived, "{family} {seed}: did not arrive: {full:?}");
        assert!(
            !full.contact && full.min_separation > CONTACT,
            "{family} {seed}: {full:?}"
        );
        assert_eq!(full.stalls, 0, "{family} {seed}: stalled on the way");
        if !exact.arrived {
            assert!(
                switches >= 2,
                "{family} {seed}: no route was taken and left"
            );
        }
    }
    assert!(
        2 * trapped >= seeds.end - seeds.start,
        "{family}: only {trapped} seeds of {seeds:?} trap the exact law"
    );
}

#[test]
fn a_wall_in_the_way_is_escaped() {
    escapes("wall", 0..8);
}

#[test]
fn a_cup_in_the_way_is_escaped() {
    escapes("cup", 0..8);
}

/// Eight balls swap places through the centre, exactly symmetric: the deflection's one
/// handedness turns the meeting into a roundabout at once. `W` never rises while no
/// sub-goal is active, since the deflection does no work.
#[test]
fn a_symmetric_swap_of_eight_balls_resolves() {
    let swap = symmetric_swap(8, Kind::Ball);
    let exact = run_guided(&swap, Variant::Exact, None);
    let mut previous = f64::INFINITY;
    let mut worst_rise = 0.0f64;
    let mut observe = |_: &ScenarioWorld, report: &StepReport| {
        worst_rise = worst_rise.max(report.w - previous);
        previous = report.w;
        assert_eq!(report.escaping, 0, "nothing static to escape from");
    };
    let full = run_guided(&swap, Variant::Full, Some(&mut observe));
    eprintln!("exact {exact:?}\nfull {full:?}\nworst W rise {worst_rise:e}");
    assert!(full.arrived && !full.contact, "{full:?}");
    assert!(full.min_separation > 0.05, "{full:?}");
    assert_eq!(full.stalls, 0, "{full:?}");
    let (full_ratio, exact_ratio) = (
        full.time_ratio.unwrap(),
        exact.time_ratio.unwrap_or(f64::INFINITY),
    );
    assert!(
        full_ratio < exact_ratio,
        "no faster than the exact law: {full_ratio} vs {exact_ratio}"
    );
    assert!(
        worst_rise <= 1e-6 * previous.max(1.0),
        "W rose by {worst_rise}"
    );
}

/// Two truss beams that meet on the wrong sides of each other hold each other 1.2 m from
/// their goals for good under the exact law. In every seed of 0..100 where that happens,
/// all seven assemble under the full guidance with no contact and every sidestep ended.
/// Where the full guidance meets the jam too (at least three seeds; in the others its
/// deflection has kept the beams out of it), it flags it, every stall replayed is true
/// (without the escape, the jam holds), and one beam sidesteps while the other waits.
#[test]
fn a_jam_of_guided_beams_is_sidestepped() {
    let jams: Vec<u64> = (0..100).filter(|&seed| jams("truss", seed)).collect();
    let mut met = Vec::new();
    for &seed in &jams {
        let jam = scene("truss", seed);
        let (mut sidesteps, mut waited) = (0, false);
        let mut observe = |_: &ScenarioWorld, report: &StepReport| {
            sidesteps = sidesteps.max(report.escape_switches);
            waited |= report.bodies.iter().any(|b| b.waiting);
            if report.converged {
                assert_eq!(report.escaping, 0, "truss {seed}: a sidestep left open");
            }
        };
        let full = run_guided(&jam, Variant::Full, Some(&mut observe));
        assert!(full.arrived, "truss {seed}: {full:?}");
        assert!(
            !full.contact && full.min_separation > 0.2,
            "truss {seed}: {full:?}"
        );
        assert_eq!(full.true_stalls, full.replayed, "truss {seed}: {full:?}");
        if full.stalls == 0 {
            continue;
        }
        met.push(seed);
        assert!(
            sidesteps >= 2,
            "truss {seed}: no sidestep started and ended"
        );
        assert!(
            waited,
            "truss {seed}: no body waited for the one making way"
        );
    }
    eprintln!("the exact law jams in truss seeds {jams:?}; the full guidance meets {met:?}");
    assert!(
        met.len() >= 3,
        "the full guidance met only {met:?} of {jams:?}"
    );
}

/// The exact law in front of a wall comes to rest in the field's local minimum: it is
/// flagged within two stall windows (and the onset) of slowing below the stall speed,
/// stays flagged, and the history holds one open stall.
#[test]
fn a_stuck_body_is_flagged_within_two_windows() {
    let trap = scene("wall", 0);
    let tolerances = trap.scenario.tolerances;
    let (mut slow_since, mut flagged_at, mut last) = (None, None, None::<bool>);
    let mut flickers = 0;
    let mut observe = |_: &ScenarioWorld, report: &StepReport| {
        let body = &report.bodies[0];
        if body.speed > tolerances.stall_speed {
            slow_since = None;
        } else if slow_since.is_none() {
            slow_since = Some(report.time);
        }
        if body.stalled && flagged_at.is_none() {
            flagged_at = Some(report.time);
            let since = slow_since.expect("a stalled body is slow");
            assert!(report.time - since <= f64::from(2.4 * tolerances.stall_time) + 0.1);
        }
        if last == Some(true) && !body.stalled {
            flickers += 1;
        }
        last = Some(body.stalled);
    };
    let exact = run_guided(&trap, Variant::Exact, Some(&mut observe));
    assert!(!exact.arrived);
    assert!(flagged_at.is_some(), "never flagged");
    assert_eq!(flickers, 0, "the stall flickered");
    assert_eq!(exact.stalls, 1);
}

/// A ball closing on its goal at 2 mm/s, far below the stall speed, is making progress:
/// it is never flagged, and arrives.
#[test]
fn a_slow_but_steady_body_is_never_flagged() {
    let gains = Tuning {
        max_accel: 5e-4,
        coast_speed: 2e-3,
        smoothing_length: 0.04,
        ..Tuning::default()
    }
    .gains_without_overshoot()
    .unwrap();
    let config = GuidanceConfig {
        default_settings: BodySettings {
            gains,
            ..BodySettings::default()
        },
        ..common::small_scene_config()
    };
    let mut world = free_space();
    let body = ball(&mut world, Vec3::ZERO);
    let mut guidance = Guidance::new(config).unwrap();
    guidance
        .register(&world.bodies, body, goal(0.2, 0.0, 0.0))
        .unwrap();
    let mut fastest = 0.0f32;
    for _ in 0..400 * 60 {
        let report = guidance.step_world(&mut world);
        assert!(
            !report.stalled,
            "flagged at {} s: {:?}",
            report.time, report.bodies[0]
        );
        fastest = fastest.max(report.bodies[0].speed);
        if report.converged {
            break;
        }
        world.step();
    }
    assert!(guidance.report().converged, "did not arrive");
    assert!(
        fastest < 0.25 * config.tolerances.stall_speed,
        "not slow: {fastest} m/s"
    );
    assert!(guidance.stall_history().is_empty());
}

/// With the escape off, the same wall holds the body: the escape is what gets it through.
#[test]
fn the_escape_is_what_gets_through() {
    let mut trap = scene("wall", 0);
    trap.scenario.escape = Escape::OFF;
    let mut world = trap.scenario.build().unwrap();
    for _ in 0..(trap.deadline() / trap.scenario.dt) as usize {
        world.step();
    }
    assert!(!world.guidance.report().converged);
    assert!(world.guidance.report().stalled);
    assert_eq!(world.guidance.stall_history().len(), 1);
    assert_eq!(world.guidance.stall_history()[0].until, None);
}

/// A filter that leaves the wall out leaves nothing static to block the way: the route
/// under way ends at the next step, not at the next check of the line of sight (0.5 s
/// later at most), and no body escapes after it.
#[test]
fn a_route_ends_when_the_filter_leaves_the_walls_out() {
    let mut world = scene("wall", 0).scenario.build().unwrap();
    let routed = |world: &ScenarioWorld| world.guidance.report().escaping > 0;
    while !routed(&world) {
        assert!(world.guidance.report().time < 60.0, "no route was taken");
        world.step();
    }
    // Half a check interval into the route, so that no check is due at the next step.
    for _ in 0..15 {
        world.step();
    }
    assert!(routed(&world), "the route ended by itself");
    let walls = world.obstacle_colliders.clone();
    world
        .guidance
        .set_filter(Some(Box::new(move |handle, _| !walls.contains(&handle))));
    let switches = world.guidance.report().escape_switches;
    world.step();
    let report = world.guidance.report();
    assert!(!routed(&world), "still escaping: {:?}", report.bodies[0]);
    assert_eq!(report.bodies[0].sub_goal, None);
    assert_eq!(report.escape_switches, switches + 1);
}

/// Whether the exact law leaves the bodies of `family`'s `seed` held more than 1 m from
/// their goals at the deadline: a jam.
fn jams(family: &str, seed: u64) -> bool {
    let exact = run_guided(&scene(family, seed), Variant::Exact, None);
    !exact.arrived && exact.final_error > 1.0
}

/// With the sidestep off, the first jam of `a_jam_of_guided_beams_is_sidestepped` holds:
/// the sidestep is what gets it through.
#[test]
fn the_sidestep_is_what_gets_a_jam_through() {
    let first = (0..100)
        .find(|&seed| jams("truss", seed))
        .expect("a jam in 0..100");
    let mut jam = scene("truss", first);
    jam.scenario.escape.sidestep = false;
    let held = run_guided(&jam, Variant::Full, None);
    assert!(!held.arrived && held.final_error > 1.0, "{held:?}");
    assert!(held.stalls > 0, "the jam was not flagged");
}

/// A stalled body that leaves guidance closes its stall in the history: it is no longer
/// stalled, and nothing is left open for a body that is not guided.
#[test]
fn removing_a_stalled_body_closes_its_stall() {
    let mut trap = scene("wall", 0);
    trap.scenario.escape = Escape::OFF;
    let mut world = trap.scenario.build().unwrap();
    while !world.guidance.report().stalled {
        assert!(world.guidance.report().time < 120.0, "never stalled");
        world.step();
    }
    let body = world.bodies[0];
    world
        .guidance
        .remove(&mut world.world.bodies, body)
        .unwrap();
    let history = world.guidance.stall_history();
    assert_eq!(history.len(), 1);
    assert!(
        history[0]
            .until
            .is_some_and(|until| until >= history[0].since)
    );
}

/// 3 m beams flying end-on through a field of pillars 0.8–1.2 m apart: their bounding
/// sphere (1.5 m) does not pass a gap, the beam does. The goal's line of sight sweeps the
/// beam's own collider, so the escape plans no route, and the beams arrive as the exact
/// law does (within 2 %), with no contact. The deflection is off, so that the escape is
/// what is tested: with the sphere as the sight, the first seed already took a route.
#[test]
fn a_beam_passes_a_gap_end_on_without_a_detour() {
    for seed in 0..6 {
        let mut field = scene("pillars", seed);
        field.scenario.deflection = Deflection::OFF;
        let mut routed = false;
        let mut observe = |_: &ScenarioWorld, report: &StepReport| {
            routed |= report.escaping > 0;
        };
        let full = run_guided(&field, Variant::Full, Some(&mut observe));
        let exact = run_guided(&field, Variant::Exact, None);
        let name = &field.scenario.description;
        assert!(full.succeeded, "pillars {seed} ({name}): {full:?}");
        assert!(!routed, "pillars {seed} ({name}): took a route");
        let (full_time, exact_time) = (full.time_ratio.unwrap(), exact.time_ratio.unwrap());
        assert!(
            full_time <= 1.02 * exact_time,
            "pillars {seed} ({name}): {full_time} against the exact law's {exact_time}"
        );
    }
}
