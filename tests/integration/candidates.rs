//! The candidate search: the neighbour list, a BVH query every step (skin 0), the naive
//! all-pairs search and the parallel path give the same commands on a moving lattice, and
//! the lattice never touches.

use hyperguide::rapier::scenario::{LatticeShapes, ScenarioWorld, lattice};
use hyperguide::rapier::{CandidateSearch, Guidance, GuidanceError};

use crate::common;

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

/// Each step, the variants measure the same state as the default guidance, which drives
/// the moving lattice: each on its own copy of the bodies, so that only the default's
/// forces act. The commands must agree up to the order of summation; the parallel path,
/// which sums in the serial order, must agree bit for bit.
#[test]
fn every_search_gives_the_same_forces() {
    let mut scene = lattice(64, LatticeShapes::Mixed, 11).build().unwrap();
    let mut variants = [
        (
            "BVH query every step",
            variant(&scene, CandidateSearch::NeighbourList { skin: 0.0 }, false),
        ),
        (
            "all pairs",
            variant(&scene, CandidateSearch::AllPairs, false),
        ),
        (
            "parallel",
            variant(&scene, CandidateSearch::default(), true),
        ),
    ];
    let (mut rebuilds, mut pairs, mut worst) = (0, 0, 0.0f32);
    for step in 0..240 {
        let reference = scene.guidance.step_world(&mut scene.world).clone();
        rebuilds += usize::from(reference.candidates_rebuilt);
        pairs += reference.pairs_evaluated;
        let world = &scene.world;
        for (name, guidance) in &mut variants {
            let mut bodies = world.bodies.clone();
            let report = guidance.step(
                &world.integration_parameters,
                world.gravity,
                &mut bodies,
                &world.colliders,
                &world.broad_phase,
                &world.narrow_phase,
            );
            assert_eq!(
                report.pairs_evaluated, reference.pairs_evaluated,
                "{name}, step {step}"
            );
            for (b, r) in report.bodies.iter().zip(&reference.bodies) {
                let (a, a0) = (b.commanded_accel, r.commanded_accel);
                let (e, e0) = (b.commanded_angular_accel, r.commanded_angular_accel);
                if *name == "parallel" {
                    assert_eq!((a, e), (a0, e0), "step {step}");
                    continue;
                }
                let scale = 1.0 + a0.length() + e0.length();
                let difference = (a - a0).length() + (e - e0).length();
                worst = worst.max(difference / scale);
                assert!(
                    difference <= 1e-5 * scale,
                    "{name}, step {step}: {a:?} vs {a0:?}"
                );
            }
            if *name == "parallel" {
                assert_eq!(report.w, reference.w);
            }
        }
        scene.world.step();
    }
    assert!(
        rebuilds > 1 && rebuilds < 240,
        "{rebuilds} rebuilds: the list was reused"
    );
    assert!(pairs > 240, "pairs were within d0 ({pairs})");
    println!("{rebuilds} rebuilds, {pairs} pairs within d0, worst relative difference {worst:e}");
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
