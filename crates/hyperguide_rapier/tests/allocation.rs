//! No allocation per step in steady state: a counting allocator (allocation-counter, which
//! counts on the calling thread) watches the guidance step of a moving lattice, rebuilds
//! of the neighbour list included, of a lattice at rest, its bodies quiet, and of one whose
//! goals are given at every step. Copying the report into one kept from the last step (as
//! a bevy app keeps its telemetry) reuses the copy's lists.
//!
//! rapier itself allocates whenever a body is touched mutably: `RigidBodySet::get_mut`
//! records the body in a list that `PhysicsPipeline::step` takes (`mem::take`) each step,
//! so the list regrows from nothing every step, for any code that applies forces. The test
//! counts that part separately, by touching the guided bodies first, so that what remains
//! is the guidance's own.

use hyperguide_rapier::scenario::ScenarioWorld;
use hyperguide_testing::lattice::{LatticeShapes, lattice, resting_lattice};

#[test]
fn steady_state_steps_do_not_allocate() {
    let mut scene = lattice(125, LatticeShapes::Mixed, 3).build().unwrap();
    // Warm up: the scratch buffers grow to the scene's size, and the bodies get moving.
    for _ in 0..120 {
        scene.step();
    }
    let (mut ours, mut rapiers, mut rebuilds, mut pairs) = (0, 0, 0, 0);
    let mut kept = scene.guidance.report().clone();
    for _ in 0..120 {
        let touched = allocation_counter::measure(|| {
            for &handle in &scene.bodies {
                let _ = scene.world.bodies.get_mut(handle);
            }
        });
        rapiers += touched.count_total;
        let counted = allocation_counter::measure(|| {
            let report = scene.guidance.step_world(&mut scene.world);
            rebuilds += usize::from(report.candidates_rebuilt);
            pairs += report.pairs_evaluated;
            kept.clone_from(report);
        });
        ours += counted.count_total;
        scene.world.step();
    }
    // The test means something only if the list was rebuilt and pairs pushed, and if the
    // counter sees rapier's allocations.
    assert!(rebuilds > 0, "no neighbour-list rebuild in the window");
    assert!(pairs > 0, "no pair within d0 in the window");
    assert!(rapiers > 0, "the counter saw none of rapier's allocations");
    assert_eq!(ours, 0, "{ours} allocations in 120 guidance steps");
    assert_eq!(&kept, scene.guidance.report());
    println!(
        "120 steps, {rebuilds} list rebuilds: rapier's bookkeeping {rapiers}, guidance {ours}"
    );
}

/// Quiet bodies keep their inputs once made: a lattice asleep at its goals steps without
/// allocating, and without touching a body (so rapier's list of modified bodies stays
/// empty).
#[test]
fn quiet_steps_do_not_allocate() {
    let mut scene = resting_lattice(125).build().unwrap();
    // rapier puts the bodies to sleep after about 2 s; the next step finds them quiet.
    for _ in 0..180 {
        scene.step();
    }
    let (mut ours, mut quiet) = (0, 0);
    for _ in 0..120 {
        let counted = allocation_counter::measure(|| {
            quiet += scene.guidance.step_world(&mut scene.world).quiet_bodies;
        });
        ours += counted.count_total;
        scene.world.step();
    }
    assert_eq!(quiet, 120 * 125, "every body quiet at every step");
    assert_eq!(ours, 0, "{ours} allocations in 120 quiet guidance steps");
}

/// A game that writes every goal every frame gives goals at every step, so every step
/// checks them (SPEC §10): those steps do not allocate either, once the check's buffers
/// have grown. The lattice's goals turn a little about the vertical at every step. The
/// bodies are touched first, as above, so that rapier's own list of modified bodies is
/// not counted.
#[test]
fn steps_with_goals_given_do_not_allocate() {
    let mut scene = lattice(125, LatticeShapes::Mixed, 3).build().unwrap();
    let turn = glam::Quat::from_rotation_y(1e-3);
    let give_goals = |scene: &mut ScenarioWorld| {
        for &handle in &scene.bodies {
            let mut goal = *scene.guidance.goal(handle).unwrap();
            goal.position = turn * goal.position;
            scene.guidance.set_goal(handle, goal).unwrap();
        }
    };
    for _ in 0..120 {
        give_goals(&mut scene);
        scene.step();
    }
    let mut ours = 0;
    for _ in 0..60 {
        allocation_counter::measure(|| {
            for &handle in &scene.bodies {
                let _ = scene.world.bodies.get_mut(handle);
            }
        });
        let counted = allocation_counter::measure(|| {
            give_goals(&mut scene);
            scene.guidance.step_world(&mut scene.world);
        });
        ours += counted.count_total;
        scene.world.step();
    }
    assert_eq!(ours, 0, "{ours} allocations in 60 steps with goals given");
}
