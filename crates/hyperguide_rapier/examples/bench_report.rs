//! Runs the benchmark scenes in one process and prints the tables of `BENCHMARKS.md`, in
//! markdown.
//!
//! ```text
//! cargo run --profile bench -p hyperguide_rapier --features parallel --example bench-report
//! ```
//!
//! `--quick` stops at N = 1,000 and times fewer steps. The full run goes to N = 100,000.
//! `--parallel N` repeats the parallel table's row for N bodies five times, for a median
//! on a noisy machine. `--profile N [--floor | --balls | --resting] [--goals |
//! --moved-goals] [--on-pool]` only steps the mixed lattice of N bodies (160 steps, or
//! `--steps S`; on the floor, balls only, or at rest for 300 steps, if asked; its goals
//! turned before every step and given anew with `--goals`, moved on with `--moved-goals`;
//! on rayon's pool with `--on-pool`), for `valgrind --tool=callgrind` or `perf`.

#[path = "../benches/support/mod.rs"]
mod support;

use std::hint::black_box;

use rapier3d::parry::query::DefaultQueryDispatcher;
use support::LatticeShapes;
use support::{Moving, Part, Variant, lockstep, median, time_per_call};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(at) = args.iter().position(|a| a == "--profile") {
        let n = args
            .get(at + 1)
            .and_then(|n| n.parse().ok())
            .unwrap_or(1000);
        profile(n, &args);
        return;
    }
    let quick = args.iter().any(|a| a == "--quick");
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    println!("Machine: {cores} cores, {cpu}. Times are medians unless marked mean.\n");

    let sizes: &[usize] = if quick {
        &[7, 100, 1000]
    } else {
        &[7, 100, 1000, 10_000, 100_000]
    };
    let steps_at = |n: usize| match (n, quick) {
        (..=100, false) => 300,
        (..=1000, false) => 100,
        (..=10_000, false) => 40,
        (_, false) => 20,
        (_, true) => 20,
    };
    if let Some(at) = args.iter().position(|a| a == "--parallel") {
        let n = args
            .get(at + 1)
            .and_then(|n| n.parse().ok())
            .unwrap_or(10_000);
        parallel_table(cores, [n; 5].iter(), steps_at);
        return;
    }
    lattice_table(sizes, steps_at);
    floor_table(sizes, steps_at);
    resting_table(sizes, steps_at);
    goals_table(sizes, steps_at);
    plain_law_table(sizes, steps_at);
    parallel_table(cores, sizes.iter().filter(|&&n| n >= 1000), steps_at);
    peer_table(quick);
    microbenchmarks();
}

/// Steps the mixed lattice of `n` bodies (on the floor, or balls only, if asked) for
/// callgrind, and prints what the scene did.
fn profile(n: usize, args: &[String]) {
    let shapes = if args.iter().any(|a| a == "--floor") {
        LatticeShapes::MixedOnFloor
    } else if args.iter().any(|a| a == "--balls") {
        LatticeShapes::Balls
    } else if args.iter().any(|a| a == "--resting") {
        LatticeShapes::MixedAtRest
    } else {
        LatticeShapes::Mixed
    };
    let mut world = support::scene(n, shapes);
    if args.iter().any(|a| a == "--on-pool") {
        world
            .guidance
            .set_parallel(true)
            .expect("built with the `parallel` feature");
    }
    // `--goals`: every goal turned and given anew before every step; `--moved-goals`: moved
    // on instead.
    let goals = args.iter().find_map(|a| match a.as_str() {
        "--goals" => Some(true),
        "--moved-goals" => Some(false),
        _ => None,
    });
    // At rest, rapier puts the bodies to sleep after 2 s (120 steps).
    let steps = match args.iter().position(|a| a == "--steps") {
        Some(at) => args.get(at + 1).and_then(|s| s.parse().ok()).unwrap_or(160),
        None if shapes == LatticeShapes::MixedAtRest => 300,
        None => 160,
    };
    for _ in 1..steps {
        step(&mut world, goals);
    }
    let report = step(&mut world, goals).clone();
    let count = |f: fn(&hyperguide_rapier::BodyReport) -> bool| {
        report.bodies.iter().filter(|b| f(b)).count()
    };
    let (moving, escaping, stalled) = (
        count(|b| b.speed > 0.01),
        count(|b| b.escaping),
        count(|b| b.stalled),
    );
    let asleep = support::asleep(&world);
    let contacts = world
        .world
        .narrow_phase
        .contact_pairs()
        .filter(|pair| pair.has_any_active_contact())
        .count();
    println!(
        "{n} bodies: {moving} moving, {asleep} asleep, {escaping} escaping, {stalled} stalled; {} candidate pairs, {} within d0, {} kept apart by their motion bound, closest {:.3} m ({:?}); {contacts} rapier contact pairs; W {} (to the bit: {:#x})",
        report.candidate_pairs,
        report.pairs_evaluated,
        report.pairs_kept_apart,
        report.min_separation,
        report.min_separation_pair.map(|pair| (
            pair.collider1.into_raw_parts(),
            pair.collider2.into_raw_parts()
        )),
        report.w,
        report.w.to_bits()
    );
}

/// One step of the scene, its goals first turned and given anew (`Some(true)`) or moved on
/// (`Some(false)`) if asked.
fn step(
    world: &mut hyperguide_rapier::scenario::ScenarioWorld,
    goals: Option<bool>,
) -> &hyperguide_rapier::StepReport {
    if let Some(given) = goals {
        support::turn_goals(world, given);
    }
    world.step()
}

/// The guidance step against a rapier step, and against all pairs, at every size.
fn lattice_table(sizes: &[usize], steps_at: impl Fn(usize) -> usize) {
    println!(
        "## Guidance step against a rapier step (lattice of mixed shapes; N = 7 is the truss)\n"
    );
    println!(
        "| N | candidate pairs / body | pairs within d0 / body | list rebuilds | rapier step (ms) | guidance (ms) | guidance / rapier | mean guidance / mean rapier | all pairs (ms) | all pairs / list |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut serial_at = Vec::new();
    for &n in sizes {
        // All pairs is O(N²): 10,000 bodies would take seconds per step.
        let all_pairs = n <= 1000;
        let variants: &[Variant] = if all_pairs {
            &[Variant::Serial, Variant::AllPairs]
        } else {
            &[Variant::Serial]
        };
        let steps = steps_at(n);
        let t = lockstep(n, LatticeShapes::Mixed, variants, 60, steps);
        let rapier = median(&t.rapier);
        let serial = median(&t.guidance[0]);
        let serial_mean = mean(&t.guidance[0]);
        serial_at.push((n, serial, serial_mean));
        let (naive, naive_ratio) = if all_pairs {
            let naive = median(&t.guidance[1]);
            (ms(naive), format!("{:.0}", naive / serial))
        } else {
            ("not run".into(), "–".into())
        };
        println!(
            "| {n} | {:.2} | {:.2} | {} of {steps} | {} | {} | {:.2} | {:.2} | {naive} | {naive_ratio} |",
            t.candidates_per_body,
            t.within_per_body,
            t.rebuilds,
            ms(rapier),
            ms(serial),
            serial / rapier,
            serial_mean / mean(&t.rapier),
        );
    }
    for pair in serial_at.windows(2).filter(|pair| pair[0].0 >= 1000) {
        let ((small_n, small, small_mean), (large_n, large, large_mean)) = (pair[0], pair[1]);
        println!(
            "\nScaling, guidance at N = {large_n} / N = {small_n}: {:.2} (medians), {:.2} (means).",
            large / small,
            large_mean / small_mean
        );
    }
}

/// The floor scene, where rapier solves a contact per body.
fn floor_table(sizes: &[usize], steps_at: impl Fn(usize) -> usize) {
    println!(
        "\n## A second scene: one layer on a floor under gravity (a contact per body for rapier)\n"
    );
    println!(
        "| N | candidate pairs / body | pairs within d0 / body | rapier step (ms) | guidance (ms) | guidance / rapier |"
    );
    println!("|---|---|---|---|---|---|");
    for &n in sizes.iter().filter(|&&n| (1000..=10_000).contains(&n)) {
        let t = lockstep(
            n,
            LatticeShapes::MixedOnFloor,
            &[Variant::Serial],
            60,
            steps_at(n),
        );
        let (rapier, guidance) = (median(&t.rapier), median(&t.guidance[0]));
        println!(
            "| {n} | {:.2} | {:.2} | {} | {} | {:.2} |",
            t.candidates_per_body,
            t.within_per_body,
            ms(rapier),
            ms(guidance),
            guidance / rapier
        );
    }
}

/// Idle bodies at rest at their goals: rapier has them asleep, and skips them.
fn resting_table(sizes: &[usize], steps_at: impl Fn(usize) -> usize) {
    println!("\n## A third scene: bodies at rest at their goals, apart (rapier has them asleep)\n");
    println!("| N | asleep | rapier step (ms) | guidance (ms) | guidance / rapier |");
    println!("|---|---|---|---|---|");
    for &n in sizes.iter().filter(|&&n| (1000..=10_000).contains(&n)) {
        // rapier puts a body to sleep after 2 s at rest.
        let t = lockstep(
            n,
            LatticeShapes::MixedAtRest,
            &[Variant::Serial],
            180,
            steps_at(n),
        );
        let (rapier, guidance) = (median(&t.rapier), median(&t.guidance[0]));
        println!(
            "| {n} | {:.3} | {} | {} | {:.2} |",
            t.asleep,
            ms(rapier),
            ms(guidance),
            guidance / rapier
        );
    }
}

/// Goals that turn at every step, given anew (checked at every step) against moved on
/// (checked once per `check_interval`): what a game that writes each goal each frame pays.
fn goals_table(sizes: &[usize], steps_at: impl Fn(usize) -> usize) {
    println!(
        "\n## A fourth scene: the lattice, its goals turning and given at every step (SPEC §10)\n"
    );
    println!(
        "| N | rapier step (ms) | goals moved on (ms) | goals given (ms) | given / moved on | given / rapier |"
    );
    println!("|---|---|---|---|---|---|");
    for &n in sizes.iter().filter(|&&n| (1000..=10_000).contains(&n)) {
        let t = lockstep(
            n,
            LatticeShapes::Mixed,
            &[Variant::GoalsSet, Variant::GoalsMoved],
            60,
            steps_at(n),
        );
        let rapier = median(&t.rapier);
        let (given, moved) = (median(&t.guidance[0]), median(&t.guidance[1]));
        println!(
            "| {n} | {} | {} | {} | {:.2} | {:.2} |",
            ms(rapier),
            ms(moved),
            ms(given),
            given / moved,
            given / rapier
        );
    }
}

/// The full guidance against the paper's law alone, in lockstep.
fn plain_law_table(sizes: &[usize], steps_at: impl Fn(usize) -> usize) {
    println!(
        "\n## The deflection and the escape: the full guidance against the paper's law alone, in lockstep\n"
    );
    println!(
        "| N | pairs within reach / body | plain law (ms) | full (ms) | full / plain | full / rapier |"
    );
    println!("|---|---|---|---|---|---|");
    for &n in sizes.iter().filter(|&&n| n >= 1000) {
        let steps = steps_at(n);
        let t = lockstep(
            n,
            LatticeShapes::Mixed,
            &[Variant::Serial, Variant::PlainLaw],
            60,
            steps,
        );
        let (full, plain) = (median(&t.guidance[0]), median(&t.guidance[1]));
        println!(
            "| {n} | {:.2} | {} | {} | {:.2} | {:.2} |",
            t.within_per_body,
            ms(plain),
            ms(full),
            full / plain,
            full / median(&t.rapier)
        );
    }
}

/// dodgy_3d (ORCA) on the same neighbour sets.
fn peer_table(quick: bool) {
    println!("\n## Peer: dodgy_3d (ORCA), sphere agents, the same neighbour sets\n");
    println!(
        "| N | neighbours / agent | ours (ns / body) | dodgy_3d (ns / agent) | ours / dodgy_3d |"
    );
    println!("|---|---|---|---|---|");
    let peer_sizes: &[usize] = if quick { &[1000] } else { &[1000, 10_000] };
    for &n in peer_sizes {
        let mut agents = Moving::new(n, LatticeShapes::Balls);
        let ours: Vec<f64> = (0..if quick { 20 } else { 60 })
            .map(|_| agents.step(Part::Guidance).as_secs_f64() * 1e9)
            .collect();
        // The neighbour sets: the pairs the guidance listed at its last step.
        let world = &mut agents.world;
        world.guidance.step_world(&mut world.world);
        let peer = support::Peer::from_world(world);
        let dt = world.scenario.dt;
        let per_agent = time_per_call(if quick { 5 } else { 15 }, 1, || {
            black_box(peer.step(dt));
        }) / n as f64;
        let per_body = median(&ours) / n as f64;
        println!(
            "| {n} | {:.2} | {per_body:.0} | {per_agent:.0} | {:.2} |",
            peer.neighbours_per_agent(),
            per_body / per_agent
        );
    }
}

/// The field evaluation and each separation path against parry's `contact`.
fn microbenchmarks() {
    println!("\n## Microbenchmarks\n");
    println!("| what | ns | parry `contact` (ns) |");
    println!("|---|---|---|");
    let gains = support::field_gains();
    let inputs = support::field_inputs();
    let field = time_per_call(31, 20_000, || {
        black_box(support::evaluate_field(&gains, black_box(&inputs)));
    });
    println!("| field evaluation, per body | {field:.1} | – |");
    let dispatcher = DefaultQueryDispatcher;
    for pair in support::shape_pairs() {
        let ns = time_per_call(31, 20_000, || {
            black_box(support::separation(&dispatcher, &pair));
        });
        let parry = time_per_call(31, 20_000, || {
            black_box(support::parry_contact(&dispatcher, &pair));
        });
        println!("| separation, {} | {ns:.1} | {parry:.1} |", pair.name);
    }
}

/// Serial against parallel, in separate runs: rayon's idle workers spin for a while after
/// each parallel section, which would slow whatever ran next in a lockstep run.
fn parallel_table<'a>(
    cores: usize,
    sizes: impl Iterator<Item = &'a usize>,
    steps_at: impl Fn(usize) -> usize,
) {
    println!("\n## Parallel feature (rayon, {cores} threads), separate runs of the same scene\n");
    println!("| N | serial (ms) | parallel (ms) | speed-up |");
    println!("|---|---|---|---|");
    for &n in sizes {
        let steps = steps_at(n);
        let serial = lockstep(n, LatticeShapes::Mixed, &[Variant::Serial], 60, steps);
        let parallel = lockstep(n, LatticeShapes::Mixed, &[Variant::Parallel], 60, steps);
        let (s, p) = (median(&serial.guidance[0]), median(&parallel.guidance[0]));
        println!("| {n} | {} | {} | {:.2}× |", ms(s), ms(p), s / p);
    }
}

fn mean(samples: &[f64]) -> f64 {
    samples.iter().sum::<f64>() / samples.len() as f64
}

fn ms(ns: f64) -> String {
    format!("{:.3}", ns * 1e-6)
}
