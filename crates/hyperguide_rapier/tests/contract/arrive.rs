//! Always arrive (SPEC §10): the scenes that trap the paper's law (a wall, a cup, a
//! symmetric swap) arrive with no contact under the full guidance, `W` is accounted for
//! between switches, and the stall detector flags what is stuck and only that.

use glam::Vec3;
use hyperguide_field::Tuning;
use hyperguide_rapier::scenario::ScenarioWorld;
use hyperguide_rapier::{BodySettings, Escape, Guidance, GuidanceConfig, StepReport};
use hyperguide_testing::traps::{CONTACT, Kind, Variant, run_guided, scene, symmetric_swap};
use hyperguide_testing::{self as common, ball, free_space, goal};

/// The full guidance arrives in each seed with no contact; the plain law, in the first
/// seed (head-on and exactly symmetric), does not, so the scene really traps.
fn escapes(family: &str, seeds: &[u64]) {
    let trap = scene(family, seeds[0]);
    let plain = run_guided(&trap, Variant::Plain, None);
    assert!(
        !plain.arrived,
        "{family} {}: the plain law arrived",
        seeds[0]
    );
    assert!(
        plain.stalls > 0,
        "{family}: the plain law's trap was not reported"
    );
    for &seed in seeds {
        let trap = scene(family, seed);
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
        assert!(
            switches >= 2,
            "{family} {seed}: no route was taken and left"
        );
    }
}

#[test]
fn a_wall_in_the_way_is_escaped() {
    escapes("wall", &[0, 1, 2, 3, 5]);
}

#[test]
fn a_cup_in_the_way_is_escaped() {
    escapes("cup", &[0, 1, 2, 4]);
}

/// Eight balls swap places through the centre, exactly symmetric: the deflection's one
/// handedness turns the meeting into a roundabout at once. `W` never rises while no
/// sub-goal is active, since the deflection does no work.
#[test]
fn a_symmetric_swap_of_eight_balls_resolves() {
    let swap = symmetric_swap(8, Kind::Ball);
    let plain = run_guided(&swap, Variant::Plain, None);
    let mut previous = f64::INFINITY;
    let mut worst_rise = 0.0f64;
    let mut observe = |_: &ScenarioWorld, report: &StepReport| {
        worst_rise = worst_rise.max(report.w - previous);
        previous = report.w;
        assert_eq!(report.escaping, 0, "nothing static to escape from");
    };
    let full = run_guided(&swap, Variant::Full, Some(&mut observe));
    eprintln!("plain {plain:?}\nfull {full:?}\nworst W rise {worst_rise:e}");
    assert!(full.arrived && !full.contact, "{full:?}");
    assert!(full.min_separation > 0.05, "{full:?}");
    assert_eq!(full.stalls, 0, "{full:?}");
    let (full_ratio, plain_ratio) = (
        full.time_ratio.unwrap(),
        plain.time_ratio.unwrap_or(f64::INFINITY),
    );
    assert!(
        full_ratio < plain_ratio,
        "no faster than the plain law: {full_ratio} vs {plain_ratio}"
    );
    assert!(
        worst_rise <= 1e-6 * previous.max(1.0),
        "W rose by {worst_rise}"
    );
}

/// Two truss beams that meet on the wrong sides of each other hold each other 1.2 m from
/// their goals for good under the plain law. The full guidance flags the jam, one beam
/// sidesteps out of the truss's plane while the other waits, and all seven assemble with
/// no contact, no stall that was not really stuck, and every sidestep ended.
#[test]
fn a_jam_of_guided_beams_is_sidestepped() {
    for seed in [15, 78, 98] {
        let jam = scene("truss", seed);
        let plain = run_guided(&jam, Variant::Plain, None);
        assert!(!plain.arrived, "truss {seed}: the plain law arrived");
        assert!(plain.final_error > 1.0, "truss {seed}: {plain:?}");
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
        assert!(full.stalls > 0, "truss {seed}: the jam was not flagged");
        assert_eq!(full.false_stalls, 0, "truss {seed}: {full:?}");
        assert!(
            sidesteps >= 2,
            "truss {seed}: no sidestep started and ended"
        );
        assert!(
            waited,
            "truss {seed}: no body waited for the one making way"
        );
    }
}

/// The plain law in front of a wall comes to rest in the field's local minimum: it is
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
    let plain = run_guided(&trap, Variant::Plain, Some(&mut observe));
    assert!(!plain.arrived);
    assert!(flagged_at.is_some(), "never flagged");
    assert_eq!(flickers, 0, "the stall flickered");
    assert_eq!(plain.stalls, 1);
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

/// With the sidestep off, the jam of `a_jam_of_guided_beams_is_sidestepped` holds: the
/// sidestep is what gets it through.
#[test]
fn the_sidestep_is_what_gets_a_jam_through() {
    let mut jam = scene("truss", 15);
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
