//! trapbench: success rates in the scenes that trap potential fields.
//!
//! ```sh
//! cargo run --release -p hyperguide_rapier --example trapbench -- [--seeds N] [--family NAME] [--json FILE]
//! ```
//!
//! Each family's seeds run three ways in one go: the plain law (deflection and escape
//! off), the full guidance (the defaults), and, on the `swap` family's ball-only seeds,
//! the ORCA peer dodgy_3d driving the same rapier balls. A run succeeds when every body
//! arrives (converges within the scenario tolerances) by 3 × the straight-line time at
//! coast speed + 60 s, and no pair ever comes within 1 cm or touches.

mod peer;

use std::io::Write;
use std::time::Instant;

use hyperguide_testing::traps::{FAMILIES, Outcome, Variant, run_guided, scene};
use rayon::prelude::*;
use serde::Serialize;

/// A family's figures under one variant.
#[derive(Clone, Debug, Serialize)]
struct Figures {
    runs: usize,
    success_rate: f64,
    contact_rate: f64,
    min_separation_m: Option<f64>,
    median_time_ratio: Option<f64>,
    stalls: u32,
    false_stalls: u32,
    /// Runs whose closest pair came within `d_s` − 2 mm, and of them those nothing announced.
    within_margin_rate: f64,
    unannounced_rate: f64,
}

fn median_ratio(outcomes: &[Outcome]) -> Option<f64> {
    let mut ratios: Vec<f64> = outcomes.iter().filter_map(|o| o.time_ratio).collect();
    ratios.sort_by(f64::total_cmp);
    (!ratios.is_empty()).then(|| ratios[ratios.len() / 2])
}

fn figures(outcomes: &[Outcome]) -> Figures {
    let runs = outcomes.len();
    let rate = |f: &dyn Fn(&Outcome) -> bool| {
        if runs == 0 {
            0.0
        } else {
            outcomes.iter().filter(|o| f(o)).count() as f64 / runs as f64
        }
    };
    let min = outcomes
        .iter()
        .map(|o| o.min_separation)
        .fold(f32::INFINITY, f32::min);
    Figures {
        runs,
        success_rate: rate(&|o| o.succeeded),
        contact_rate: rate(&|o| o.contact),
        min_separation_m: min.is_finite().then_some(f64::from(min)),
        median_time_ratio: median_ratio(outcomes),
        stalls: outcomes.iter().map(|o| o.stalls).sum(),
        false_stalls: outcomes.iter().map(|o| o.false_stalls).sum(),
        within_margin_rate: rate(&|o| o.within_margin),
        unannounced_rate: rate(&|o| o.unannounced),
    }
}

#[derive(Serialize)]
struct Family {
    name: String,
    seeds: usize,
    plain: Figures,
    full: Figures,
    #[serde(skip_serializing_if = "Option::is_none")]
    orca: Option<Figures>,
    /// The median time ratio of the farthest body alone in empty space under the law:
    /// the floor that the acceleration and the final approach set.
    free_flight_time_ratio: Option<f64>,
    seconds: f64,
}

#[derive(Serialize)]
struct Results {
    families: Vec<Family>,
}

struct Args {
    seeds: usize,
    family: Option<String>,
    json: Option<String>,
    /// Print every run's outcome.
    verbose: bool,
}

fn parse() -> Result<Args, String> {
    let mut args = Args {
        seeds: 200,
        family: None,
        json: None,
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
            "--verbose" => args.verbose = true,
            "--help" | "-h" => {
                return Err(
                    "usage: trapbench [--seeds N] [--family wall|cup|clutter|swap|tight|crossing|truss|moving|unlimited|blocked] [--json FILE] [--verbose]"
                        .into(),
                );
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    Ok(args)
}

fn cell(value: Option<f64>, digits: usize) -> String {
    value.map_or("–".into(), |v| format!("{v:.digits$}"))
}

fn row(name: &str, who: &str, f: &Figures) -> String {
    format!(
        "| {name} | {who} | {} | {:.3} | {:.3} | {:.3} ({:.3}) | {} | {} | {} | {} |",
        f.runs,
        f.success_rate,
        f.contact_rate,
        f.within_margin_rate,
        f.unannounced_rate,
        cell(f.min_separation_m, 3),
        cell(f.median_time_ratio, 2),
        f.stalls,
        f.false_stalls,
    )
}

fn main() {
    let args = match parse() {
        Ok(args) => args,
        Err(message) => {
            eprintln!("{message}");
            std::process::exit(2);
        }
    };
    let names: Vec<&str> = FAMILIES
        .iter()
        .copied()
        .filter(|f| args.family.as_deref().is_none_or(|only| only == *f))
        .collect();
    let started = Instant::now();
    let mut families = Vec::new();
    for name in names {
        let clock = Instant::now();
        let seeds: Vec<u64> = (0..args.seeds as u64).collect();
        let results: Vec<(Outcome, Outcome, Option<Outcome>, Outcome)> = seeds
            .par_iter()
            .map(|&seed| {
                let scene = scene(name, seed);
                let plain = run_guided(&scene, Variant::Plain, None);
                let full = run_guided(&scene, Variant::Full, None);
                let orca = (name == "swap" && scene.balls_only).then(|| peer::run_orca(&scene));
                if args.verbose {
                    eprintln!(
                        "{} ({}): plain {plain:?}\n  full {full:?}\n  orca {orca:?}",
                        scene.scenario.name, scene.scenario.description
                    );
                }
                let free = run_guided(&scene.free_flight(), Variant::Plain, None);
                (plain, full, orca, free)
            })
            .collect();
        let plain: Vec<Outcome> = results.iter().map(|r| r.0).collect();
        let full: Vec<Outcome> = results.iter().map(|r| r.1).collect();
        let orca: Vec<Outcome> = results.iter().filter_map(|r| r.2).collect();
        let free: Vec<Outcome> = results.iter().map(|r| r.3).collect();
        let family = Family {
            name: name.to_owned(),
            seeds: args.seeds,
            plain: figures(&plain),
            full: figures(&full),
            orca: (!orca.is_empty()).then(|| figures(&orca)),
            free_flight_time_ratio: median_ratio(&free),
            seconds: clock.elapsed().as_secs_f64(),
        };
        eprintln!("{name}: {} seeds in {:.0} s", args.seeds, family.seconds);
        families.push(family);
    }

    println!(
        "| family | guidance | runs | success | contact | within d_s (unannounced) | min sep (m) | median time ratio | stalls | false stalls |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for f in &families {
        println!("{}", row(&f.name, "plain law", &f.plain));
        println!("{}", row(&f.name, "full", &f.full));
        if let Some(orca) = &f.orca {
            println!("{}", row(&f.name, "dodgy_3d (ORCA), ball seeds", orca));
        }
    }
    println!(
        "\nFree-flight time ratio (the farthest body alone, the plain law; the floor): {}",
        families
            .iter()
            .map(|f| format!("{} {}", f.name, cell(f.free_flight_time_ratio, 2)))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "\n{} families in {:.0} s",
        families.len(),
        started.elapsed().as_secs_f64()
    );
    if let Some(path) = &args.json {
        let results = Results { families };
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
