//! Building a scenario into a rapier world with its guidance, and running it headless.

use glam::{Quat, Vec3};
use hyperguide_field::Goal;
use rapier3d::math::Pose;
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

use super::{MassSpec, Scenario, ScenarioError, ShapeSpec};
use crate::guidance::{BodySettings, Guidance, GuidanceConfig, centre_of_mass_goal};
use crate::report::StepReport;

/// One body at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectoryPoint {
    /// Simulated time, s.
    pub time: f64,
    /// The body's index in [`Scenario::bodies`].
    pub body: usize,
    /// Centre of mass, m.
    pub position: Vec3,
    /// Attitude, body to world.
    pub rotation: Quat,
    /// m/s.
    pub velocity: Vec3,
    /// World frame, rad/s.
    pub angular_velocity: Vec3,
    /// The commanded linear acceleration, m/s².
    pub commanded_accel: Vec3,
}

/// The result of [`ScenarioWorld::run`]: every step's report and every body's trajectory.
#[derive(Clone, Debug, Default)]
pub struct Run {
    /// One report per step, in order.
    pub reports: Vec<StepReport>,
    /// One point per body per step, in order of time then body.
    pub trajectory: Vec<TrajectoryPoint>,
}

/// A scenario built into a rapier world, with its guidance.
pub struct ScenarioWorld {
    /// The scenario it was built from.
    pub scenario: Scenario,
    /// The rapier world.
    pub world: PhysicsWorld,
    /// The guidance of its bodies.
    pub guidance: Guidance,
    /// The rapier handle of each of [`Scenario::bodies`], in order.
    pub bodies: Vec<RigidBodyHandle>,
    /// The collider of each of [`Scenario::bodies`], in order.
    pub body_colliders: Vec<ColliderHandle>,
    /// The collider of each of [`Scenario::obstacles`], in order.
    pub obstacle_colliders: Vec<ColliderHandle>,
}

fn collider(shape: &ShapeSpec) -> Option<ColliderBuilder> {
    shape.shared_shape().map(ColliderBuilder::new)
}

impl Scenario {
    /// Builds the rapier world (zero-gravity unless the scenario says otherwise, with the
    /// scenario's `dt`) and registers every body with its goal.
    ///
    /// Goals are poses of the body frame, as in the file; the guidance steers the centre of
    /// mass to where it sits in that frame.
    ///
    /// # Errors
    /// [`ScenarioError::Build`] naming the body or obstacle that could not be built.
    pub fn build(&self) -> Result<ScenarioWorld, ScenarioError> {
        let fail = |field: String, message: String| ScenarioError::Build {
            scenario: self.name.clone(),
            field,
            message,
        };
        let defaults = BodySettings {
            gains: self
                .gains
                .gains()
                .map_err(|e| fail("gains".into(), e.to_string()))?,
            limits: self.limits.limits(),
            gravity_compensation: false,
        };
        let config = GuidanceConfig {
            barrier: self.barrier,
            obstacle_model: self.obstacle_model,
            tolerances: self.tolerances,
            default_settings: defaults,
            ..GuidanceConfig::default()
        };
        let mut guidance =
            Guidance::new(config).map_err(|e| fail("guidance".into(), e.to_string()))?;
        let mut world = PhysicsWorld::new();
        world.gravity = self.gravity;
        world.integration_parameters.dt = self.dt;

        let mut bodies = Vec::with_capacity(self.bodies.len());
        let mut body_colliders = Vec::with_capacity(self.bodies.len());
        for (i, spec) in self.bodies.iter().enumerate() {
            let field = || format!("bodies[{i}] (`{}`)", spec.name);
            let builder = collider(&spec.shape)
                .ok_or_else(|| fail(field(), "degenerate convex hull".into()))?;
            let builder = match spec.mass {
                MassSpec::Total(mass) => builder.mass(mass),
                MassSpec::Density(density) => builder.density(density),
            };
            let body = RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(spec.start.position, spec.start.rotation))
                .linvel(spec.velocity)
                .angvel(spec.angular_velocity);
            let (handle, collider) = world.insert(body, builder);
            let goal = centre_of_mass_goal(
                &world.bodies[handle],
                Goal::at(spec.goal.position, spec.goal.rotation),
            );
            let settings = BodySettings {
                gains: match &spec.gains {
                    Some(g) => g.gains().map_err(|e| fail(field(), e.to_string()))?,
                    None => defaults.gains,
                },
                limits: spec.limits.map_or(defaults.limits, |l| l.limits()),
                gravity_compensation: spec.gravity_compensation,
            };
            guidance
                .register_with(&world.bodies, handle, goal, settings)
                .map_err(|e| fail(field(), e.to_string()))?;
            bodies.push(handle);
            body_colliders.push(collider);
        }

        let mut obstacle_colliders = Vec::with_capacity(self.obstacles.len());
        for (i, spec) in self.obstacles.iter().enumerate() {
            let builder = collider(&spec.shape).ok_or_else(|| {
                fail(
                    format!("obstacles[{i}] (`{}`)", spec.name),
                    "degenerate convex hull".into(),
                )
            })?;
            let body = RigidBodyBuilder::fixed()
                .pose(Pose::from_parts(spec.pose.position, spec.pose.rotation));
            obstacle_colliders.push(world.insert(body, builder).1);
        }

        Ok(ScenarioWorld {
            scenario: self.clone(),
            world,
            guidance,
            bodies,
            body_colliders,
            obstacle_colliders,
        })
    }
}

impl ScenarioWorld {
    /// The number of steps in the scenario's duration.
    #[must_use]
    pub fn step_count(&self) -> usize {
        (f64::from(self.scenario.duration) / f64::from(self.scenario.dt)).round() as usize
    }

    /// One physics step: guidance, then rapier.
    pub fn step(&mut self) -> &StepReport {
        self.guidance.step_world(&mut self.world);
        self.world.step();
        self.guidance.report()
    }

    /// The name of a scenario body or obstacle from its collider.
    #[must_use]
    pub fn collider_name(&self, collider: ColliderHandle) -> Option<&str> {
        let body = self.body_colliders.iter().position(|&c| c == collider);
        let obstacle = self.obstacle_colliders.iter().position(|&c| c == collider);
        body.map(|i| self.scenario.bodies[i].name.as_str())
            .or_else(|| obstacle.map(|i| self.scenario.obstacles[i].name.as_str()))
    }

    /// Runs the scenario's whole duration, calling `observe` after the guidance of each
    /// step and before rapier integrates it (so the report and the world's state are at the
    /// same time).
    pub fn run_with(&mut self, mut observe: impl FnMut(&Self, &StepReport)) {
        for _ in 0..self.step_count() {
            self.guidance.step_world(&mut self.world);
            observe(self, self.guidance.report());
            self.world.step();
        }
    }

    /// Runs the scenario's whole duration and returns every report and the trajectory.
    pub fn run(&mut self) -> Run {
        let mut run = Run::default();
        self.run_with(|this, report| {
            for (i, &handle) in this.bodies.iter().enumerate() {
                let body = &this.world.bodies[handle];
                run.trajectory.push(TrajectoryPoint {
                    time: report.time,
                    body: i,
                    position: body.center_of_mass(),
                    rotation: *body.rotation(),
                    velocity: body.linvel(),
                    angular_velocity: body.angvel(),
                    commanded_accel: report
                        .body(handle)
                        .map_or(Vec3::ZERO, |b| b.commanded_accel),
                });
            }
            run.reports.push(report.clone());
        });
        run
    }
}
