//! Temporary.
use hyperguide_testing::traps::{Variant, run_guided, scene};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let family = &args[1];
    let seed: u64 = args[2].parse().unwrap();
    let every: f64 = args.get(3).map_or(5.0, |v| v.parse().unwrap());
    let scene = if family == "beams" {
        hyperguide_testing::traps::crossing_beams(&[glam::Vec3::X, glam::Vec3::NEG_X], 10.0, 0.05)
    } else {
        scene(family, seed)
    };
    let mut last = -1e9;
    let mut observe = |world: &hyperguide_rapier::scenario::ScenarioWorld,
                       report: &hyperguide_rapier::StepReport| {
        if report.time - last >= every || report.min_separation < 0.05 {
            last = report.time;
            eprintln!(
                "   cand {} eval {} rebuilt {}",
                report.candidate_pairs, report.pairs_evaluated, report.candidates_rebuilt
            );
            eprintln!(
                "t {:6.2} minsep {:.4} active {} infeasible {}",
                report.time, report.min_separation, report.safety_active, report.infeasible
            );
            for (i, b) in report.bodies.iter().enumerate() {
                let body = &world.world.bodies[b.handle];
                eprintln!(
                    "   b{i} err {:.3} att {:5.1} v {:.4} w {:.3} sa {} inf {} defl {} p {:.2?} vel {:.3?}",
                    b.position_error,
                    b.attitude_error_deg,
                    b.speed,
                    b.angular_speed,
                    b.safety_active as u8,
                    b.infeasible as u8,
                    b.deflecting as u8,
                    body.center_of_mass(),
                    body.linvel()
                );
            }
        }
    };
    let outcome = run_guided(&scene, Variant::Full, Some(&mut observe));
    eprintln!("{outcome:?}");
}
