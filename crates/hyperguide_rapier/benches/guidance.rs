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
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hyperguide_rapier::scenario::LatticeShapes;
use rapier3d::parry::query::DefaultQueryDispatcher;

/// One guidance step, and one rapier step, of a moving lattice. Each timed call is
/// followed by the other, untimed, so that the state moves on as in a simulation.
fn steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));
    for n in [100, 1000] {
        let mut world = support::scene(n, LatticeShapes::Mixed);
        for _ in 0..60 {
            world.step();
        }
        group.bench_function(BenchmarkId::new("guidance", n), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let start = Instant::now();
                    black_box(world.guidance.step_world(&mut world.world));
                    total += start.elapsed();
                    world.world.step();
                }
                total
            });
        });
        group.bench_function(BenchmarkId::new("rapier", n), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    world.guidance.step_world(&mut world.world);
                    let start = Instant::now();
                    world.world.step();
                    total += start.elapsed();
                }
                total
            });
        });
    }
    group.finish();
}

/// One dodgy_3d avoidance step for all sphere agents, with the guidance's neighbour sets.
fn peer(c: &mut Criterion) {
    let mut group = c.benchmark_group("peer");
    group.sample_size(20);
    let n = 1000;
    let mut world = support::scene(n, LatticeShapes::Balls);
    for _ in 0..60 {
        world.step();
    }
    world.guidance.step_world(&mut world.world);
    let peer = support::Peer::from_world(&world);
    let dt = world.scenario.dt;
    group.bench_function(BenchmarkId::new("dodgy_3d", n), |b| {
        b.iter(|| black_box(peer.step(dt)));
    });
    group.bench_function(BenchmarkId::new("guidance", n), |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let start = Instant::now();
                black_box(world.guidance.step_world(&mut world.world));
                total += start.elapsed();
                world.world.step();
            }
            total
        });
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
