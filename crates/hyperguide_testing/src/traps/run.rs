//! Running a scene: the world a variant builds, stepped with its movers; the runner that
//! measures it; and the replay that tells a true stall from a false one.

use std::time::Instant;

use hyperguide_field::Deflection;
use hyperguide_rapier::scenario::ScenarioWorld;
use hyperguide_rapier::{Escape, StepReport};
use rapier3d::dynamics::RigidBodyHandle;
use rapier3d::geometry::InteractionGroups;

use super::measure::{Contacts, Stall, Watch, contacts, min_separation_of_all};
use super::{Mover, Outcome, Scene, Variant};

/// What [`run_guided`] calls after every guidance step, before rapier's.
pub type Observer<'a> = dyn FnMut(&ScenarioWorld, &StepReport) + 'a;

/// A scene's world under one variant, with its movers, step by step.
struct Sim<'a> {
    world: ScenarioWorld,
    movers: Vec<(&'a Mover, RigidBodyHandle)>,
    dt: f32,
    step: usize,
}

impl<'a> Sim<'a> {
    fn new(scene: &'a Scene, variant: Variant) -> Self {
        let scenario = variant.scenario(scene);
        let dt = scenario.dt;
        let mut world = scenario.build().expect("a generated scene builds");
        if scene.alone {
            for &collider in &world.body_colliders {
                world.world.colliders[collider].set_collision_groups(InteractionGroups::none());
            }
        }
        let movers = scene
            .movers
            .iter()
            .map(|mover| (mover, mover.insert(&mut world.world)))
            .collect();
        Self {
            world,
            movers,
            dt,
            step: 0,
        }
    }

    /// Moves the movers to this step's time and runs the guidance.
    fn guide(&mut self) {
        let time = (self.step + 1) as f32 * self.dt;
        for &(mover, handle) in &self.movers {
            mover.drive(&mut self.world.world, handle, time, self.dt);
        }
        self.world.guidance.step_world(&mut self.world.world);
    }

    /// Runs rapier's step.
    fn physics(&mut self) {
        self.world.world.step();
        self.step += 1;
    }
}

/// Runs a scene under the guidance, with or without the deflection and the escape, until
/// every body has arrived or the deadline; `observe` sees every step's report.
pub fn run_guided(
    scene: &Scene,
    variant: Variant,
    mut observe: Option<&mut Observer<'_>>,
) -> Outcome {
    let mut sim = Sim::new(scene, variant);
    let steps = (scene.deadline() / sim.dt).ceil() as usize;
    let count = sim.world.bodies.len();
    let mut outcome = Outcome {
        min_separation: f32::INFINITY,
        ..Outcome::default()
    };
    let mut watch = Watch::new(count, &scene.scenario);
    let mut track = scene.track();
    let mut resting = 0usize;
    let mut at_rest_for_good = false;
    for step in 0..steps {
        let clock = Instant::now();
        sim.guide();
        outcome.guidance_seconds += clock.elapsed().as_secs_f64();
        outcome.body_steps += count as u64;
        let world = &sim.world;
        if let Some(observe) = observe.as_mut() {
            observe(world, world.guidance.report());
        }
        let report = world.guidance.report();
        outcome.final_error = report.max_position_error();
        // The report covers the pairs within d0; until one has come that close, measure
        // every pair, so that the minimum is over all of them.
        let closest = if report.min_separation.is_finite()
            || outcome.min_separation <= scene.scenario.barrier.influence()
        {
            report.min_separation
        } else {
            min_separation_of_all(world)
        };
        outcome.min_separation = outcome.min_separation.min(closest);
        Contacts::reported(report, world).record(&mut outcome);
        watch.see(report, step, world, &mut outcome);
        for (i, (body, &handle)) in report.bodies.iter().zip(&world.bodies).enumerate() {
            let position = world.world.bodies[handle].center_of_mass();
            track.see(
                i,
                position,
                body.speed,
                body.commanded_accel,
                body.converged,
            );
        }
        if report.converged && !scene.unreachable && report.time >= f64::from(scene.arrive_after) {
            outcome.arrived = true;
            outcome.time_ratio = Some(report.time / f64::from(scene.straight_time()));
            break;
        }
        // The paper's law in a static scene at rest stays at rest: its run is decided (not
        // so with movers, and a body that cannot arrive has its stall yet to report).
        let at_rest = report
            .bodies
            .iter()
            .all(|b| b.speed < 1e-5 && b.angular_speed < 1e-5);
        resting = if at_rest { resting + 1 } else { 0 };
        if variant != Variant::Full && resting > 60 && scene.movers.is_empty() && !scene.unreachable
        {
            at_rest_for_good = true;
            break;
        }
        let clock = Instant::now();
        sim.physics();
        outcome.rapier_seconds += clock.elapsed().as_secs_f64();
        contacts(&sim.world).record(&mut outcome);
    }
    conclude(&mut outcome, scene, sim.world.guidance.report());
    track.finish(&mut outcome, at_rest_for_good);
    watch.count_stalls(&mut outcome);
    for (slot, stall) in watch.replayed().iter().enumerate() {
        outcome.replayed += 1;
        if !arrives_unaided(scene, variant, stall) {
            outcome.true_stalls += 1;
            outcome.true_stall_delays[slot] = stall.delay;
        }
    }
    outcome
}

/// Whether the stalled body, replayed from the step its stall was reported with the
/// escape, the sidestep and the deflection turned off (for every body: they are the
/// guidance's settings), arrives within two stall windows. A body that does was not
/// stuck: its stall was false. rapier and the guidance are deterministic, so the replay
/// reaches the same state by running the same steps again.
fn arrives_unaided(scene: &Scene, variant: Variant, stall: &Stall) -> bool {
    let mut sim = Sim::new(scene, variant);
    while sim.step < stall.step {
        sim.guide();
        sim.physics();
    }
    let guidance = &mut sim.world.guidance;
    guidance
        .set_escape(Escape::OFF)
        .expect("the escape's off is valid");
    guidance
        .set_deflection(Deflection::OFF)
        .expect("the deflection's off is valid");
    let window = scene.scenario.tolerances.stall_time;
    let steps = (2.0 * window / sim.dt).ceil() as usize;
    for _ in 0..steps {
        sim.guide();
        if sim.world.guidance.report().bodies[stall.body].converged {
            return true;
        }
        sim.physics();
    }
    false
}

/// The run's verdict from its last report: whether the bodies that did not arrive said
/// why, the most escape switches, and success.
fn conclude(outcome: &mut Outcome, scene: &Scene, last: &StepReport) {
    outcome.reported = last.bodies.iter().all(|b| {
        b.converged
            || b.goal_blocked.is_some()
            || (!scene.goals_blocked && b.stall_reason.is_some())
    });
    outcome.max_switches = last
        .bodies
        .iter()
        .map(|b| b.escape_switches)
        .max()
        .unwrap_or(0);
    // The default's bound, whatever the scene sets: a start and an end per attempt.
    let bounded = outcome.max_switches <= 2 * Escape::default().max_attempts + 2;
    outcome.succeeded = !outcome.contact
        && if scene.unreachable {
            outcome.reported && bounded
        } else {
            outcome.arrived
        };
    scene.count_time(outcome);
}
