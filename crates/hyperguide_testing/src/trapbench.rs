//! trapbench's figures: what a family's runs add up to, and the tables the README and
//! BENCHMARKS.md print, rendered from `docs/trapbench.json` by this one code.

use serde::{Deserialize, Serialize};

use crate::traps::Outcome;

/// The 50th and 90th percentiles and the maximum of a figure over runs (nearest rank);
/// none where no run has the figure.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// The median.
    pub p50: Option<f64>,
    /// The 90th percentile.
    pub p90: Option<f64>,
    /// The largest.
    pub max: Option<f64>,
}

impl Spread {
    /// The spread of `values` (NaNs left out).
    #[must_use]
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut sorted: Vec<f64> = values.into_iter().filter(|v| !v.is_nan()).collect();
        sorted.sort_by(f64::total_cmp);
        let rank = |p: f64| {
            let n = sorted.len();
            (n > 0).then(|| sorted[((p * n as f64).ceil() as usize).clamp(1, n) - 1])
        };
        Self {
            p50: rank(0.5),
            p90: rank(0.9),
            max: sorted.last().copied(),
        }
    }
}

/// The least floor effort an effort ratio is taken over, m/s: a scene whose bodies only
/// hold their goals has no floor to compare with (a body that reaches 0.1 m/s and stops
/// spends 0.2).
pub const MIN_FLOOR: f64 = 0.1;

/// A family's figures under one guidance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Figures {
    /// Runs (seeds).
    pub runs: usize,
    /// Runs that succeeded (every body arrived by the deadline, no contact).
    pub success_rate: f64,
    /// Runs with a contact (within 1 cm, or touching), of any kind …
    pub contact_rate: f64,
    /// … between two guided bodies …
    pub contact_agents_rate: f64,
    /// … between a guided body and an obstacle or a mover.
    pub contact_obstacles_rate: f64,
    /// Runs whose closest pair came within `d_s` − 2 mm, and of them those nothing
    /// announced.
    pub within_margin_rate: f64,
    /// (See `within_margin_rate`.)
    pub unannounced_rate: f64,
    /// Runs that did not arrive: with a body that stood still (below the stall speed)
    /// for `DEADLOCK_TIME`, and the others (still moving at the deadline).
    pub deadlock_rate: f64,
    /// (See `deadlock_rate`.)
    pub timeout_rate: f64,
    /// The closest pass of any run, m.
    pub min_separation_m: Option<f64>,
    /// Arrival over the straight-line time, over every run, a run that failed counted at
    /// the deadline.
    pub time_ratio: Spread,
    /// Paths flown over straight lines.
    pub path_ratio: Spread,
    /// Stops on the way, per run.
    pub stops_per_run: f64,
    /// `∫|a| dt` over the same bodies' alone in empty space (where that is at least
    /// [`MIN_FLOOR`]).
    pub effort_ratio: Spread,
    /// Stall events, and those followed by arrival without an escape (SPEC §10).
    pub stalls: u32,
    /// (See `stalls`.)
    pub false_stalls: u32,
    /// Stalls replayed from the step they were reported with the escape, the sidestep
    /// and the deflection off (the first three of each run), and the share of them whose
    /// body then did not arrive within two stall windows: the detector's precision.
    pub replayed_stalls: u32,
    /// (See `replayed_stalls`.)
    pub stall_precision: Option<f64>,
    /// The median time from a body slowing below the stall speed to its true stall's
    /// report, in stall windows.
    pub stall_delay_windows: Option<f64>,
    /// Wall time per body per step, µs: the guidance's, and rapier's step of the same
    /// world in the same runs.
    pub guidance_us_per_body_step: f64,
    /// (See `guidance_us_per_body_step`.)
    pub rapier_us_per_body_step: f64,
}

impl Figures {
    /// The figures of `outcomes`; `floors` are the efforts of the same scenes' bodies
    /// alone, seed for seed.
    #[must_use]
    pub fn of(outcomes: &[Outcome], floors: &[f64]) -> Self {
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
        let body_steps = outcomes.iter().map(|o| o.body_steps).sum::<u64>().max(1) as f64;
        let micros = |seconds: f64| 1e6 * seconds / body_steps;
        Self {
            runs,
            success_rate: rate(&|o| o.succeeded),
            contact_rate: rate(&|o| o.contact),
            contact_agents_rate: rate(&|o| o.contact_agents),
            contact_obstacles_rate: rate(&|o| o.contact_obstacles),
            within_margin_rate: rate(&|o| o.within_margin),
            unannounced_rate: rate(&|o| o.unannounced),
            deadlock_rate: rate(&|o| o.deadlocked),
            timeout_rate: rate(&|o| !o.arrived && !o.deadlocked),
            min_separation_m: min.is_finite().then_some(f64::from(min)),
            time_ratio: Spread::of(outcomes.iter().filter_map(|o| o.counted_time_ratio)),
            path_ratio: Spread::of(outcomes.iter().filter_map(|o| o.path_ratio)),
            stops_per_run: if runs == 0 {
                0.0
            } else {
                f64::from(outcomes.iter().map(|o| o.stops).sum::<u32>()) / runs as f64
            },
            effort_ratio: Spread::of(
                outcomes
                    .iter()
                    .zip(floors)
                    .filter(|&(_, &floor)| floor > MIN_FLOOR)
                    .map(|(o, floor)| o.effort / floor),
            ),
            stalls: outcomes.iter().map(|o| o.stalls).sum(),
            false_stalls: outcomes.iter().map(|o| o.false_stalls).sum(),
            replayed_stalls: outcomes.iter().map(|o| o.replayed).sum(),
            stall_precision: {
                let replayed: u32 = outcomes.iter().map(|o| o.replayed).sum();
                let true_stalls: u32 = outcomes.iter().map(|o| o.true_stalls).sum();
                (replayed > 0).then(|| f64::from(true_stalls) / f64::from(replayed))
            },
            stall_delay_windows: Spread::of(
                outcomes
                    .iter()
                    .flat_map(|o| o.true_stall_delays.iter().flatten().map(|&d| f64::from(d))),
            )
            .p50,
            guidance_us_per_body_step: micros(outcomes.iter().map(|o| o.guidance_seconds).sum()),
            rapier_us_per_body_step: micros(outcomes.iter().map(|o| o.rapier_seconds).sum()),
        }
    }
}

/// One family's run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Family {
    /// The family (`hyperguide_testing::traps::FAMILIES`).
    pub name: String,
    /// Seeds run, `0..seeds`.
    pub seeds: usize,
    /// The fewest and the most guided bodies in a scene.
    pub bodies: [usize; 2],
    /// The paper's law, the exact law and the full guidance (`traps::Variant`).
    pub paper: Figures,
    /// (See `paper`.)
    pub exact: Figures,
    /// (See `paper`.)
    pub full: Figures,
    /// dodgy_3d's ORCA on the seeds whose bodies are all balls.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub orca: Option<Figures>,
    /// The median time ratio of the same bodies alone in empty space under the law: the
    /// floor that the acceleration and the final approach set.
    pub floor_time_ratio: Option<f64>,
    /// The full guidance's time over the exact law's, on the seeds where both arrive.
    pub full_over_exact: Spread,
    /// Seeds where both arrived.
    pub both_arrived: usize,
    /// Wall time of the family, s.
    pub seconds: f64,
}

/// A whole run, as `docs/trapbench.json` holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// In the order of `traps::FAMILIES`.
    pub families: Vec<Family>,
}

fn rate(value: f64) -> String {
    if value == 0.0 {
        "0".into()
    } else {
        format!("{value:.3}")
    }
}

fn number(value: Option<f64>, digits: usize) -> String {
    value.map_or("–".into(), |v| format!("{v:.digits$}").replace('-', "−"))
}

fn spread(s: &Spread, with_max: bool) -> String {
    let mut cells = vec![number(s.p50, 2), number(s.p90, 2)];
    if with_max {
        cells.push(number(s.max, 2));
    }
    cells.join(" / ")
}

impl Results {
    /// Every guidance row of every family, with its label.
    fn rows(&self) -> impl Iterator<Item = (&Family, String, &Figures)> {
        self.families.iter().flat_map(|f| {
            let mut rows = vec![
                (f, "paper".to_owned(), &f.paper),
                (f, "exact".to_owned(), &f.exact),
                (f, "full".to_owned(), &f.full),
            ];
            if let Some(orca) = &f.orca {
                rows.push((
                    f,
                    format!("dodgy_3d (ORCA), {} ball seeds", orca.runs),
                    orca,
                ));
            }
            rows
        })
    }

    /// The tables in markdown: arrival and safety; time, path and effort; the floors.
    #[must_use]
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        out.push_str("| family | N | guidance | success | contact (agent–agent / –obstacle) | within d_s (unannounced) | min sep (m) | deadlock | timeout | stalls | replayed: precision, delay (windows) |\n");
        out.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
        for (family, who, f) in self.rows() {
            out.push_str(&format!(
                "| {} | {} | {who} | {} | {} ({} / {}) | {} ({}) | {} | {} | {} | {} | {}: {}, {} |\n",
                family.name,
                bodies(family),
                rate(f.success_rate),
                rate(f.contact_rate),
                rate(f.contact_agents_rate),
                rate(f.contact_obstacles_rate),
                rate(f.within_margin_rate),
                rate(f.unannounced_rate),
                number(f.min_separation_m, 3),
                rate(f.deadlock_rate),
                rate(f.timeout_rate),
                f.stalls,
                f.replayed_stalls,
                number(f.stall_precision, 2),
                number(f.stall_delay_windows, 2),
            ));
        }
        out.push_str("\n| family | guidance | time ratio p50 / p90 / max | path ratio p50 / p90 | stops per run | effort ratio p50 / p90 | µs per body-step: guidance / rapier |\n");
        out.push_str("|---|---|---|---|---|---|---|\n");
        for (family, who, f) in self.rows() {
            out.push_str(&format!(
                "| {} | {who} | {} | {} | {:.2} | {} | {:.1} / {:.1} |\n",
                family.name,
                spread(&f.time_ratio, true),
                spread(&f.path_ratio, false),
                f.stops_per_run,
                spread(&f.effort_ratio, false),
                f.guidance_us_per_body_step,
                f.rapier_us_per_body_step,
            ));
        }
        out.push_str("\n| family | seeds | floor time ratio (alone in empty space) | full / exact time, p50 / p90 (seeds where both arrive) |\n");
        out.push_str("|---|---|---|---|\n");
        for family in &self.families {
            out.push_str(&format!(
                "| {} | {} | {} | {} ({}) |\n",
                family.name,
                family.seeds,
                number(family.floor_time_ratio, 2),
                spread(&family.full_over_exact, false),
                family.both_arrived,
            ));
        }
        out
    }
}

fn bodies(family: &Family) -> String {
    let [low, high] = family.bodies;
    if low == high {
        low.to_string()
    } else {
        format!("{low}–{high}")
    }
}
