//! Temporary.
use hyperguide_testing::traps::{Variant, run_guided, scene};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let family = &args[1];
    let seed: u64 = args[2].parse().unwrap();
    let every: f64 = args.get(3).map_or(5.0, |v| v.parse().unwrap());
    let scene = scene(family, seed);
    let mut last = -1e9;
    let mut observe = |world: &hyperguide_rapier::scenario::ScenarioWorld,
                       report: &hyperguide_rapier::StepReport| {
        if report.time - last >= every {
            last = report.time;
            for (i, b) in report.bodies.iter().enumerate() {
                if b.position_error > 0.011 || b.attitude_error_deg > 0.5 {
                    let p = world.world.bodies[b.handle].center_of_mass();
                    eprintln!(
                        "t {:6.1} b{i} {} err {:.3} att {:5.1} v {:.4} st {} esc {} sw {} defl {} sat {} p {:.2?}",
                        report.time,
                        world.scenario.bodies[i].name,
                        b.position_error,
                        b.attitude_error_deg,
                        b.speed,
                        b.stalled as u8,
                        b.escaping as u8,
                        b.escape_switches,
                        b.deflecting as u8,
                        b.saturated as u8,
                        p
                    );
                }
            }
        }
    };
    let outcome = run_guided(&scene, Variant::Full, Some(&mut observe));
    eprintln!("{outcome:?}");
}
