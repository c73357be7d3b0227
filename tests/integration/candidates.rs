//! The candidate search: the neighbour list, a BVH query every step (skin 0), the naive
//! all-pairs search and the parallel path give the same forces on a moving lattice, and
//! the lattice never touches.

use glam::Vec3;
use hyperguide::rapier::scenario::{LatticeShapes, ScenarioWorld, lattice};
use hyperguide::rapier::{CandidateSearch, GuidanceError};

use crate::common;

fn scene(search: CandidateSearch, parallel: bool) -> ScenarioWorld {
    let mut scene = lattice(64, LatticeShapes::Mixed, 11).build().unwrap();
    scene.guidance.set_candidate_search(search).unwrap();
    scene.guidance.set_parallel(parallel).unwrap();
    scene
}

fn forces(scene: &ScenarioWorld) -> Vec<(Vec3, Vec3)> {
    scene
        .bodies
        .iter()
        .map(|&h| {
            let body = &scene.world.bodies[h];
            (body.user_force(), body.user_torque())
        })
        .collect()
}

/// Runs the variants in lockstep from the same scene. Each is stepped by its own forces,
/// so any difference would also grow over the run.
#[test]
fn every_search_gives_the_same_forces() {
    let list = CandidateSearch::default();
    let mut scenes = [
        scene(list, false),
        scene(CandidateSearch::NeighbourList { skin: 0.0 }, false),
        scene(CandidateSearch::AllPairs, false),
        scene(list, true),
    ];
    let (mut rebuilds, mut pairs, mut worst) = (0, 0, 0.0f32);
    for _ in 0..240 {
        let reports: Vec<_> = scenes
            .iter_mut()
            .map(|s| s.guidance.step_world(&mut s.world).clone())
            .collect();
        rebuilds += usize::from(reports[0].candidates_rebuilt);
        pairs += reports[0].pairs_evaluated;
        let reference = forces(&scenes[0]);
        for (k, other) in scenes.iter().enumerate().skip(1) {
            assert_eq!(
                reports[k].pairs_evaluated, reports[0].pairs_evaluated,
                "variant {k}"
            );
            for ((f0, t0), (f, t)) in reference.iter().zip(forces(other)) {
                let scale = 1.0 + f0.length() + t0.length();
                let difference = (f - *f0).length() + (t - *t0).length();
                worst = worst.max(difference / scale);
                assert!(difference <= 1e-5 * scale, "variant {k}: {f:?} vs {f0:?}");
            }
        }
        // The parallel path adds up in the serial order: the same bits.
        assert_eq!(forces(&scenes[3]), reference);
        assert_eq!(reports[3].w, reports[0].w);
        for s in &mut scenes {
            s.world.step();
        }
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
