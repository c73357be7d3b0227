//! The peer: dodgy_3d's ORCA choosing the velocities of the same rapier balls.
//!
//! Each step every ball is an ORCA agent with its bounding radius plus 5 cm; its
//! neighbours are the balls it could meet within the time horizon (within 2 × the horizon
//! × the coast speed, plus both radii), and its preferred velocity points at its goal at up
//! to the coast speed (slowing within 1 s of it). A force tracks ORCA's velocity within the
//! same `a_max` the guidance has, so both drive the same bodies with the same authority.

use std::borrow::Cow;
use std::time::Instant;

use glam::Vec3;
use hyperguide_rapier::scenario::{ScenarioWorld, ShapeSpec};

use hyperguide_testing::traps::{CONTACT, Outcome, Scene, TUNING, contacts};

/// Every ball as an ORCA agent (its radius plus 5 cm), and the balls' centres.
fn agents(world: &ScenarioWorld, radius: &[f32]) -> (Vec<dodgy_3d::Agent>, Vec<Vec3>) {
    world
        .bodies
        .iter()
        .zip(radius)
        .map(|(&h, &r)| {
            let body = &world.world.bodies[h];
            let (position, velocity) = (body.center_of_mass(), body.linvel());
            let agent = dodgy_3d::Agent {
                position: to_peer(position),
                velocity: to_peer(velocity),
                radius: r + 0.05,
                avoidance_responsibility: 0.5,
            };
            (agent, position)
        })
        .unzip()
}

fn to_peer(v: Vec3) -> dodgy_3d::Vec3 {
    dodgy_3d::Vec3::new(v.x, v.y, v.z)
}

pub fn run_orca(scene: &Scene) -> Outcome {
    let scenario = &scene.scenario;
    let dt = scenario.dt;
    let mut world = scenario.build().expect("a generated scene builds");
    let radius: Vec<f32> = scenario
        .bodies
        .iter()
        .map(|b| match b.shape {
            ShapeSpec::Ball { radius } => radius,
            _ => unreachable!("the peer runs ball-only scenes"),
        })
        .collect();
    let goals: Vec<Vec3> = scenario.bodies.iter().map(|b| b.goal.position).collect();
    let tolerances = scenario.tolerances;
    let options = dodgy_3d::AvoidanceOptions { time_horizon: 2.0 };
    let reach = 2.0 * options.time_horizon * TUNING.coast_speed;
    let steps = (scene.deadline() / dt).ceil() as usize;
    let mut outcome = Outcome {
        min_separation: f32::INFINITY,
        ..Outcome::default()
    };
    let mut track = scene.track();
    let count = world.bodies.len();
    for step in 0..steps {
        let clock = Instant::now();
        let (agents, centres) = agents(&world, &radius);
        let mut arrived = true;
        outcome.final_error = 0.0;
        for (i, &handle) in world.bodies.iter().enumerate() {
            let body = &world.world.bodies[handle];
            let (position, velocity) = (body.center_of_mass(), body.linvel());
            let mut neighbours: Vec<Cow<'_, dodgy_3d::Agent>> = Vec::new();
            for (j, other) in agents.iter().enumerate().filter(|&(j, _)| j != i) {
                let gap = position.distance(centres[j]) - radius[i] - radius[j];
                if j > i {
                    outcome.min_separation = outcome.min_separation.min(gap);
                    if gap < CONTACT {
                        outcome.contact = true;
                        outcome.contact_agents = true;
                    }
                }
                if gap < reach {
                    neighbours.push(Cow::Borrowed(other));
                }
            }
            let to_goal = goals[i] - position;
            outcome.final_error = outcome.final_error.max(to_goal.length());
            let here =
                to_goal.length() <= tolerances.position && velocity.length() <= tolerances.speed;
            arrived &= here;
            let preferred = to_peer(to_goal.clamp_length_max(TUNING.coast_speed));
            let chosen = agents[i].compute_avoiding_velocity(
                &neighbours,
                preferred,
                TUNING.coast_speed,
                dt,
                &options,
            );
            let chosen = Vec3::new(chosen.x, chosen.y, chosen.z);
            let mass = body.mass();
            let force = (mass * (chosen - velocity) / dt).clamp_length_max(mass * TUNING.max_accel);
            track.see(i, position, velocity.length(), force / mass, here);
            let body = &mut world.world.bodies[handle];
            body.reset_forces(false);
            body.add_force(force, true);
        }
        outcome.guidance_seconds += clock.elapsed().as_secs_f64();
        outcome.body_steps += count as u64;
        if arrived {
            outcome.arrived = true;
            outcome.time_ratio =
                Some(step as f64 * f64::from(dt) / f64::from(scene.straight_time()));
            break;
        }
        let clock = Instant::now();
        world.world.step();
        outcome.rapier_seconds += clock.elapsed().as_secs_f64();
        contacts(&world).record(&mut outcome);
    }
    outcome.succeeded = outcome.arrived && !outcome.contact;
    // ORCA announces nothing: every pass within the guidance's margin is unannounced.
    outcome.within_margin = outcome.min_separation < scenario.safety.margin - 2e-3;
    outcome.unannounced = outcome.within_margin;
    scene.count_time(&mut outcome);
    track.finish(&mut outcome, false);
    outcome
}
