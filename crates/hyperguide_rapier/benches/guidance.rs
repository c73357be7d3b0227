//! criterion benchmarks: the guidance step against a rapier step on the lattice, the
//! dodgy_3d peer on the sphere agents, and the microbenchmarks (field evaluation per body,
//! separation query per pair).
//!
//! ```text
//! cargo bench -p hyperguide_rapier --bench guidance
//! ```
//!
//! `bench-report` prints the same measurements as ratios in one table.

mod support;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rapier3d::parry::query::DefaultQueryDispatcher;
use support::LatticeShapes;
use support::{Moving, Part};

/// One guidance step, and one rapier step, of a moving lattice, and of the lattice on a
/// floor under gravity.
fn steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));
    let scenes = [
        ("", LatticeShapes::Mixed, 100),
        ("", LatticeShapes::Mixed, 1000),
        ("floor/", LatticeShapes::MixedOnFloor, 1000),
    ];
    for (scene, shapes, n) in scenes {
        let mut lattice = Moving::new(n, shapes);
        for part in [Part::Guidance, Part::Rapier] {
            let name = format!("{scene}{}", part.name());
            group.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter_custom(|iters| (0..iters).map(|_| lattice.step(part)).sum());
            });
        }
    }
    group.finish();
}

/// One dodgy_3d avoidance step for all sphere agents, with the guidance's neighbour sets,
/// and one guidance step of the same scene.
fn peer(c: &mut Criterion) {
    let mut group = c.benchmark_group("peer");
    group.sample_size(20);
    let n = 1000;
    let mut agents = Moving::new(n, LatticeShapes::Balls);
    let world = &mut agents.world;
    world.guidance.step_world(&mut world.world);
    let peer = support::Peer::from_world(world);
    let dt = world.scenario.dt;
    group.bench_function(BenchmarkId::new("dodgy_3d", n), |b| {
        b.iter(|| black_box(peer.step(dt)));
    });
    group.bench_function(BenchmarkId::new("guidance", n), |b| {
        b.iter_custom(|iters| (0..iters).map(|_| agents.step(Part::Guidance)).sum());
    });
    group.finish();
}

fn micro(c: &mut Criterion) {
    let gains = support::field_gains();
    let inputs = support::field_inputs();
    c.bench_function("field/body", |b| {
        b.iter(|| support::evaluate_field(&gains, black_box(&inputs)));
    });
    let dispatcher = DefaultQueryDispatcher;
    for pair in support::shape_pairs() {
        c.bench_function(&format!("separation/{}", pair.name), |b| {
            b.iter(|| support::separation(&dispatcher, &pair));
        });
        c.bench_function(&format!("parry_contact/{}", pair.name), |b| {
            b.iter(|| support::parry_contact(&dispatcher, &pair));
        });
    }
}

criterion_group!(benches, steps, peer, micro);
criterion_main!(benches);
