//! The one builder of a scenario, for rapier and for bevy: [`Scenario::resolve`] checks
//! everything that can fail and resolves the guidance config, each body's collider and
//! settings, and the step count; [`Scenario::build`] turns that into a rapier world with
//! its guidance (bevy_hyperguide spawns the same resolution as entities).

use glam::{Quat, Vec3};
use hyperguide_field::Goal;
use rapier3d::geometry::SharedShape;
use rapier3d::math::Pose;
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

use super::{BuildError, MassSpec, Scenario, ScenarioError, ShapeSpec};
use crate::guidance::{BodySettings, Guidance, GuidanceConfig, centre_of_mass_goal};
use crate::report::StepReport;

/// A scenario with everything that can fail already checked: what any world built from it
/// needs.
#[derive(Clone)]
pub struct ResolvedScenario {
    /// The guidance-wide settings, with the scenario's default gains and limits.
    pub config: GuidanceConfig,
    /// One per [`Scenario::bodies`], in order.
    pub bodies: Vec<ResolvedBody>,
    /// One per [`Scenario::obstacles`], in order.
    pub obstacles: Vec<ResolvedObstacle>,
    /// The number of physics steps in the scenario's duration.
    pub step_count: usize,
}

/// A guided body, resolved.
#[derive(Clone)]
pub struct ResolvedBody {
    /// Its name.
    pub name: String,
    /// Its shape.
    pub shape: SharedShape,
    /// Its mass or density.
    pub mass: MassSpec,
    /// Its start pose (of the body frame).
    pub start: Pose,
    /// Its start velocity, m/s.
    pub velocity: Vec3,
    /// Its start angular velocity, world frame, rad/s.
    pub angular_velocity: Vec3,
    /// Its goal, as a pose of the body frame.
    pub goal: Goal,
    /// Its gains, limits and gravity compensation (the scenario's defaults where it has
    /// none of its own).
    pub settings: BodySettings,
}

impl ResolvedBody {
    /// Its rapier collider.
    pub fn collider(&self) -> ColliderBuilder {
        let builder = ColliderBuilder::new(self.shape.clone());
        match self.mass {
            MassSpec::Total(mass) => builder.mass(mass),
            MassSpec::Density(density) => builder.density(density),
        }
    }
}

/// A static obstacle, resolved.
#[derive(Clone)]
pub struct ResolvedObstacle {
    /// Its name.
    pub name: String,
    /// Its shape.
    pub shape: SharedShape,
    /// Its pose.
    pub pose: Pose,
}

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
    /// The acceleration the guidance commands, gravity included, m/s².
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

fn shape_of(shape: &ShapeSpec) -> Result<SharedShape, BuildError> {
    shape.shared_shape().ok_or(BuildError::DegenerateHull)
}

impl Scenario {
    /// The number of physics steps in the scenario's duration.
    #[must_use]
    pub fn step_count(&self) -> usize {
        (f64::from(self.duration) / f64::from(self.dt)).round() as usize
    }

    /// Checks everything that can fail (gains, limits, barrier, convex hulls) and resolves
    /// the scenario into what a world needs, before anything is built: a scenario that
    /// fails leaves no half-built scene behind.
    ///
    /// # Errors
    /// [`ScenarioError::Build`] naming the part that cannot be built.
    pub fn resolve(&self) -> Result<ResolvedScenario, ScenarioError> {
        let fail = |field: String| {
            let scenario = self.name.clone();
            move |source: BuildError| ScenarioError::Build {
                scenario: scenario.clone(),
                field: field.clone(),
                source,
            }
        };
        let defaults = BodySettings {
            gains: self
                .gains
                .gains()
                .map_err(BuildError::from)
                .map_err(fail("gains".into()))?,
            limits: self.limits.limits(),
            gravity_compensation: false,
            ..BodySettings::default()
        };
        let config = GuidanceConfig {
            barrier: self.barrier,
            obstacle_model: self.obstacle_model,
            tolerances: self.tolerances,
            deflection: self.deflection,
            escape: self.escape,
            safety: self.safety,
            default_settings: defaults,
            ..GuidanceConfig::default()
        };
        config
            .validate()
            .map_err(BuildError::from)
            .map_err(fail("guidance".into()))?;

        let bodies = self
            .bodies
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                let fail = fail(format!("bodies[{i}] (`{}`)", spec.name));
                let gains = match &spec.gains {
                    Some(gains) => gains.gains().map_err(BuildError::from),
                    None => Ok(defaults.gains),
                };
                Ok(ResolvedBody {
                    name: spec.name.clone(),
                    shape: shape_of(&spec.shape).map_err(&fail)?,
                    mass: spec.mass,
                    start: Pose::from_parts(spec.start.position, spec.start.rotation),
                    velocity: spec.velocity,
                    angular_velocity: spec.angular_velocity,
                    goal: Goal::at(spec.goal.position, spec.goal.rotation),
                    settings: BodySettings {
                        gains: gains.map_err(&fail)?,
                        limits: spec.limits.map_or(defaults.limits, |l| l.limits()),
                        gravity_compensation: spec.gravity_compensation,
                        ..BodySettings::default()
                    },
                })
            })
            .collect::<Result<_, ScenarioError>>()?;
        let obstacles = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                Ok(ResolvedObstacle {
                    name: spec.name.clone(),
                    shape: shape_of(&spec.shape)
                        .map_err(fail(format!("obstacles[{i}] (`{}`)", spec.name)))?,
                    pose: Pose::from_parts(spec.pose.position, spec.pose.rotation),
                })
            })
            .collect::<Result<_, ScenarioError>>()?;
        Ok(ResolvedScenario {
            config,
            bodies,
            obstacles,
            step_count: self.step_count(),
        })
    }

    /// Builds the rapier world (zero-gravity unless the scenario says otherwise, with the
    /// scenario's `dt`) and registers every body with its goal.
    ///
    /// Goals are poses of the body frame, as in the file; the guidance steers the centre of
    /// mass to where it sits in that frame.
    ///
    /// # Errors
    /// [`ScenarioError::Build`] naming the part that could not be built.
    pub fn build(&self) -> Result<ScenarioWorld, ScenarioError> {
        let resolved = self.resolve()?;
        let mut guidance = Guidance::new(resolved.config).map_err(|e| ScenarioError::Build {
            scenario: self.name.clone(),
            field: "guidance".into(),
            source: e.into(),
        })?;
        let mut world = PhysicsWorld::new();
        world.gravity = self.gravity;
        world.integration_parameters.dt = self.dt;

        let mut bodies = Vec::with_capacity(resolved.bodies.len());
        let mut body_colliders = Vec::with_capacity(resolved.bodies.len());
        for (i, body) in resolved.bodies.iter().enumerate() {
            let builder = RigidBodyBuilder::dynamic()
                .pose(body.start)
                .linvel(body.velocity)
                .angvel(body.angular_velocity);
            let (handle, collider) = world.insert(builder, body.collider());
            let goal = centre_of_mass_goal(&world.bodies[handle], body.goal);
            guidance
                .register_with(&world.bodies, handle, goal, body.settings)
                .map_err(|e| ScenarioError::Build {
                    scenario: self.name.clone(),
                    field: format!("bodies[{i}] (`{}`)", body.name),
                    source: e.into(),
                })?;
            bodies.push(handle);
            body_colliders.push(collider);
        }
        let obstacle_colliders = resolved
            .obstacles
            .iter()
            .map(|obstacle| {
                let builder = RigidBodyBuilder::fixed().pose(obstacle.pose);
                world
                    .insert(builder, ColliderBuilder::new(obstacle.shape.clone()))
                    .1
            })
            .collect();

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
        self.scenario.step_count()
    }

    /// One physics step: guidance, then rapier.
    pub fn step(&mut self) -> &StepReport {
        self.guidance.step_world(&mut self.world);
        self.world.step();
        self.guidance.report()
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
    ///
    /// The report lists the guided bodies in registration order, which is the scenario's
    /// order until one is dropped; each point takes its body's report by handle.
    pub fn run(&mut self) -> Run {
        let mut run = Run::default();
        self.run_with(|this, report| {
            // The reports are in scenario order, with dropped bodies left out: walk both.
            let mut reports = report.bodies.iter().peekable();
            for (i, &handle) in this.bodies.iter().enumerate() {
                let body = &this.world.bodies[handle];
                let commanded_accel = match reports.peek() {
                    Some(b) if b.handle == handle => reports.next().map(|b| b.commanded_accel),
                    _ => None,
                };
                run.trajectory.push(TrajectoryPoint {
                    time: report.time,
                    body: i,
                    position: body.center_of_mass(),
                    rotation: *body.rotation(),
                    velocity: body.linvel(),
                    angular_velocity: body.angvel(),
                    commanded_accel: commanded_accel.unwrap_or(Vec3::ZERO),
                });
            }
            run.reports.push(report.clone());
        });
        run
    }
}
