//! The candidate search: the neighbour list, a BVH query every step (skin 0), the naive
//! all-pairs search and the parallel path give the same commands on a moving lattice, and
//! the lattice never touches.

use glam::Vec3;
use hyperguide_rapier::scenario::ScenarioWorld;
use hyperguide_rapier::{CandidateSearch, Guidance, GuidanceError, StepReport};
use hyperguide_testing::lattice::{LatticeShapes, lattice};
use rapier3d::prelude::{PhysicsWorld, RigidBodySet};

use hyperguide_testing as common;

/// A second guidance of `scene`'s bodies, with another search.
fn variant(scene: &ScenarioWorld, search: CandidateSearch, parallel: bool) -> Guidance {
    let mut guidance = Guidance::new(*scene.guidance.config()).unwrap();
    guidance.set_candidate_search(search).unwrap();
    guidance.set_parallel(parallel).unwrap();
    for &handle in &scene.bodies {
        let goal = *scene.guidance.goal(handle).unwrap();
        guidance
            .register(&scene.world.bodies, handle, goal)
            .unwrap();
    }
    guidance
}

/// `guidance`'s report on the state of `world`, measured on a copy of the bodies so that
/// its forces do not act.
fn on_a_copy(world: &PhysicsWorld, guidance: &mut Guidance) -> StepReport {
    on(world, world.bodies.clone(), guidance).0
}

/// `guidance`'s report on `bodies` in `world`, and the bodies with its forces.
fn on(
    world: &PhysicsWorld,
    mut bodies: RigidBodySet,
    guidance: &mut Guidance,
) -> (StepReport, RigidBodySet) {
    let report = guidance
        .step(
            &world.integration_parameters,
            world.gravity,
            &mut bodies,
            &world.colliders,
            &world.broad_phase,
            &world.narrow_phase,
        )
        .clone();
    (report, bodies)
}

/// Each body's force and torque accumulators, and whether it is asleep.
fn accumulators(bodies: &RigidBodySet) -> Vec<(Vec3, Vec3, bool)> {
    bodies
        .iter()
        .map(|(_, body)| (body.user_force(), body.user_torque(), body.is_sleeping()))
        .collect()
}

/// Each step, a BVH query every step (skin 0) and the naive all-pairs search measure the
/// state of the moving lattice that the default neighbour list drives, each on a copy. The commands must
/// agree up to the order of summation. The default list keeps pairs apart by their motion
/// bound from step to step, where all pairs queries every pair afresh: this checks the
/// coherent path against fresh queries on every step.
#[test]
fn every_search_gives_the_same_forces() {
    let mut scene = lattice(64, LatticeShapes::Mixed, 11).build().unwrap();
    let skin_zero = CandidateSearch::NeighbourList { skin: 0.0 };
    let mut variants = [
        ("BVH query every step", variant(&scene, skin_zero, false)),
        (
            "all pairs",
            variant(&scene, CandidateSearch::AllPairs, false),
        ),
    ];
    let (mut rebuilds, mut pairs, mut kept_apart, mut worst) = (0, 0, 0, 0.0f32);
    for step in 0..240 {
        let reference = scene.guidance.step_world(&mut scene.world).clone();
        rebuilds += usize::from(reference.candidates_rebuilt);
        pairs += reference.pairs_evaluated;
        kept_apart += reference.pairs_kept_apart;
        for (name, guidance) in &mut variants {
            let report = on_a_copy(&scene.world, guidance);
            let context = format!("{name}, step {step}");
            assert_eq!(
                report.pairs_evaluated, reference.pairs_evaluated,
                "{context}"
            );
            for (b, r) in report.bodies.iter().zip(&reference.bodies) {
                let (a, a0) = (b.commanded_accel, r.commanded_accel);
                let (e, e0) = (b.commanded_angular_accel, r.commanded_angular_accel);
                let scale = 1.0 + a0.length() + e0.length();
                let difference = (a - a0).length() + (e - e0).length();
                worst = worst.max(difference / scale);
                assert!(difference <= 1e-5 * scale, "{context}: {a:?} vs {a0:?}");
            }
        }
        scene.world.step();
    }
    assert!(
        rebuilds > 1 && rebuilds < 240,
        "{rebuilds} rebuilds: the list was reused"
    );
    assert!(pairs > 240, "pairs were within d0 ({pairs})");
    assert!(
        kept_apart > 240,
        "pairs were kept apart unmeasured ({kept_apart})"
    );
    println!(
        "{rebuilds} rebuilds, {pairs} pairs within d0, {kept_apart} kept apart unmeasured, worst relative difference {worst:e}"
    );
}

/// The parallel path sums in the serial order, so it gives the serial bits. 4,096 bodies:
/// enough bodies and pairs that every phase runs on rayon's pool (smaller sets run
/// serially even when `parallel` is set).
#[test]
#[cfg_attr(
    not(feature = "parallel"),
    ignore = "needs the `parallel` feature (on in `cargo test --workspace`, or `--features parallel`)"
)]
fn parallel_path_gives_the_serial_bits() {
    let mut scene = lattice(4096, LatticeShapes::Mixed, 2).build().unwrap();
    let mut parallel = variant(&scene, CandidateSearch::default(), true);
    for step in 0..20 {
        // Both start from the same accumulators: the reference adds its forces to them.
        let before = scene.world.bodies.clone();
        let reference = scene.guidance.step_world(&mut scene.world).clone();
        let (report, bodies) = on(&scene.world, before, &mut parallel);
        assert!(
            reference.candidate_pairs >= 4096,
            "{} pairs",
            reference.candidate_pairs
        );
        assert_eq!(report.bodies, reference.bodies, "step {step}");
        assert_eq!(report.w, reference.w, "step {step}");
        assert_eq!(
            report.min_separation, reference.min_separation,
            "step {step}"
        );
        assert_eq!(
            accumulators(&bodies),
            accumulators(&scene.world.bodies),
            "step {step}"
        );
        assert_eq!(
            parallel.stall_history(),
            scene.guidance.stall_history(),
            "step {step}"
        );
        scene.world.step();
    }
}

/// The lattice scene shears its layers past each other within `d0` of their neighbours:
/// no contact at any step, and the closest pair stays apart.
#[test]
fn lattice_never_touches() {
    let mut scene = lattice(64, LatticeShapes::Mixed, 5).build().unwrap();
    let (mut min_distance, mut contacts) = (f32::INFINITY, 0);
    for _ in 0..scene.step_count() {
        let report = scene.guidance.step_world(&mut scene.world);
        assert!(report.w.is_finite());
        min_distance = min_distance.min(common::min_distance_near_pairs(&scene.world, 0.5));
        contacts = contacts.max(common::active_contacts(&scene.world));
        scene.world.step();
    }
    assert_eq!(contacts, 0);
    assert!(min_distance > 0.05, "closest {min_distance} m");
    println!("closest {min_distance} m");
}

#[test]
fn a_bad_skin_is_named() {
    let mut scene = lattice(8, LatticeShapes::Balls, 1).build().unwrap();
    for skin in [-0.1, f32::NAN, f32::INFINITY] {
        let error = scene
            .guidance
            .set_candidate_search(CandidateSearch::NeighbourList { skin })
            .unwrap_err();
        let GuidanceError::Parameter {
            context, source, ..
        } = &error
        else {
            panic!("{error:?}");
        };
        assert_eq!(*context, "candidate_search");
        assert!(source.to_string().contains("skin"), "{error}");
    }
}
