//! trapbench: success rates in the scenes that trap potential fields.
//!
//! ```sh
//! cargo run --release -p hyperguide_rapier --example trapbench -- [--seeds N] [--family NAME] [--json FILE]
//! cargo run --release -p hyperguide_rapier --example trapbench -- --tables docs/trapbench.json
//! ```
//!
//! Each family's seeds run four ways in one go: the paper's law, the exact law (exact
//! distances, attitude damped per axis), the full guidance (the defaults), and, on the
//! ball-only swaps and crowds without obstacles (the peer models none), the ORCA peer
//! dodgy_3d driving the same rapier balls; and
//! once more with every body alone in empty space, for the floor. A run succeeds when every
//! body arrives (converges within the scenario tolerances) by 3 × the straight-line time at
//! coast speed + 60 s, and no pair ever comes within 1 cm or touches. `--tables` prints the
//! tables of a JSON file written before, as the README and BENCHMARKS.md carry them.

mod peer;

use std::io::Write;
use std::time::Instant;

use hyperguide_testing::trapbench::{Family, Figures, Results, Spread};
use hyperguide_testing::traps::{FAMILIES, Outcome, Variant, run_guided, scene, seed_count};
use rayon::prelude::*;

struct Args {
    seeds: usize,
    family: Option<String>,
    json: Option<String>,
    tables: Option<String>,
    /// Print every run's outcome.
    verbose: bool,
}

fn parse() -> Result<Args, String> {
    let mut args = Args {
        seeds: 200,
        family: None,
        json: None,
        tables: None,
        verbose: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("`{flag}` needs a value"));
        match flag.as_str() {
            "--seeds" => {
                let v = value()?;
                args.seeds = v
                    .parse()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or(format!("`--seeds` must be a positive integer, got `{v}`"))?;
            }
            "--family" => {
                let v = value()?;
                if !FAMILIES.contains(&v.as_str()) {
                    return Err(format!(
                        "`--family` must be one of {}, got `{v}`",
                        FAMILIES.join(", ")
                    ));
                }
                args.family = Some(v);
            }
            "--json" => args.json = Some(value()?),
            "--tables" => args.tables = Some(value()?),
            "--verbose" => args.verbose = true,
            "--help" | "-h" => {
                return Err(format!(
                    "usage: trapbench [--seeds N] [--family {}] [--json FILE] [--verbose]\n       trapbench --tables FILE",
                    FAMILIES.join("|")
                ));
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    Ok(args)
}

/// The runs of one seed, in this order.
const RUNS: [&str; 5] = ["paper", "exact", "full", "orca", "solo"];

/// One family, every seed and every run on the pool.
fn run_family(name: &str, seeds: usize, verbose: bool) -> Family {
    let clock = Instant::now();
    let crowd = ["swap", "door", "reform", "circle", "sphere"]
        .iter()
        .any(|c| name.starts_with(c));
    // Each run, with its scene's body count.
    let runs: Vec<(usize, Option<Outcome>)> = (0..seeds * RUNS.len())
        .into_par_iter()
        .map(|k| {
            let (seed, run) = ((k / RUNS.len()) as u64, RUNS[k % RUNS.len()]);
            let scene = scene(name, seed);
            let outcome = match run {
                "paper" => Some(run_guided(&scene, Variant::Paper, None)),
                "exact" => Some(run_guided(&scene, Variant::Exact, None)),
                "full" => Some(run_guided(&scene, Variant::Full, None)),
                "orca" => (crowd && scene.balls_only && scene.scenario.obstacles.is_empty())
                    .then(|| peer::run_orca(&scene)),
                _ => Some(run_guided(&scene.solo(), Variant::Exact, None)),
            };
            if verbose && let Some(outcome) = &outcome {
                eprintln!(
                    "{} ({}) {run}: {outcome:?}",
                    scene.scenario.name, scene.scenario.description
                );
            }
            (scene.scenario.bodies.len(), outcome)
        })
        .collect();
    let of = |run: usize| -> Vec<Option<Outcome>> {
        runs.iter()
            .skip(run)
            .step_by(RUNS.len())
            .map(|r| r.1)
            .collect()
    };
    let [paper, exact, full, orca, solo] = [0, 1, 2, 3, 4].map(of);
    let solo: Vec<Outcome> = solo.into_iter().flatten().collect();
    let floors: Vec<f64> = solo.iter().map(|o| o.effort).collect();
    let figures = |runs: &[Option<Outcome>]| {
        let (outcomes, floors): (Vec<Outcome>, Vec<f64>) = runs
            .iter()
            .zip(&floors)
            .filter_map(|(o, &f)| o.map(|o| (o, f)))
            .unzip();
        Figures::of(&outcomes, &floors)
    };
    let both: Vec<f64> = exact
        .iter()
        .zip(&full)
        .filter_map(|(e, f)| Some(f.as_ref()?.time_ratio? / e.as_ref()?.time_ratio?))
        .collect();
    let orca_figures = figures(&orca);
    Family {
        name: name.to_owned(),
        seeds,
        bodies: [
            runs.iter().map(|r| r.0).min().unwrap_or(0),
            runs.iter().map(|r| r.0).max().unwrap_or(0),
        ],
        paper: figures(&paper),
        exact: figures(&exact),
        full: figures(&full),
        orca: (orca_figures.runs > 0).then_some(orca_figures),
        floor_time_ratio: Spread::of(solo.iter().filter_map(|o| o.time_ratio)).p50,
        full_over_exact: Spread::of(both.iter().copied()),
        both_arrived: both.len(),
        seconds: clock.elapsed().as_secs_f64(),
    }
}

fn read(path: &str) -> Result<Results, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read `{path}`: {e}"))?;
    serde_json::from_str(&text).map_err(|e| format!("`{path}` is not a trapbench run: {e}"))
}

fn main() {
    let args = match parse() {
        Ok(args) => args,
        Err(message) => {
            eprintln!("{message}");
            std::process::exit(2);
        }
    };
    if let Some(path) = &args.tables {
        match read(path) {
            Ok(results) => print!("{}", results.markdown()),
            Err(message) => {
                eprintln!("{message}");
                std::process::exit(1);
            }
        }
        return;
    }
    let started = Instant::now();
    let mut families = Vec::new();
    for name in FAMILIES
        .iter()
        .filter(|f| args.family.as_deref().is_none_or(|only| only == **f))
    {
        let seeds = seed_count(name, args.seeds);
        let family = run_family(name, seeds, args.verbose);
        eprintln!("{name}: {seeds} seeds in {:.0} s", family.seconds);
        families.push(family);
    }
    let results = Results { families };
    print!("{}", results.markdown());
    println!(
        "\n{} families in {:.0} s",
        results.families.len(),
        started.elapsed().as_secs_f64()
    );
    if let Some(path) = &args.json {
        let written = std::fs::File::create(path).and_then(|mut file| {
            let text = serde_json::to_string_pretty(&results).map_err(std::io::Error::other)?;
            file.write_all(text.as_bytes())
        });
        if let Err(error) = written {
            eprintln!("cannot write `{path}`: {error}");
            std::process::exit(1);
        }
    }
}
