//! The snapshot stage, and the only code that touches a rapier `RigidBody`: reading its
//! state, swapping the guidance's wrench in its force accumulators, and deciding whether
//! it can be guided.

use glam::{Mat3, Vec3};
use hyperguide_field::{BodyState, Goal, MassProperties, Wrench};
use rapier3d::dynamics::{RigidBody, RigidBodySet};
use rapier3d::geometry::ColliderSet;
use rapier3d::parry::utils::SdpMatrix3;

use super::{BodySettings, Guidance};

use crate::parallel::{fill, for_each_zipped};
use crate::report::{DropReason, DroppedBody, record_stall};

impl Guidance {
    /// The snapshot stage: reads every guided body (in parallel if asked; a sleeping one
    /// that nothing changed keeps last step's reading), drops the ones that can no longer
    /// be guided, and finds what each one's actuators can brake with, for the safety
    /// filter.
    pub(super) fn snapshot(&mut self, bodies: &mut RigidBodySet, gravity: Vec3) {
        let (guided, scratch) = (&self.bodies, &mut self.scratch);
        scratch
            .readings
            .resize(guided.len(), Err(DropReason::Removed));
        scratch.read_from.resize(guided.len(), ReadFrom::NONE);
        for_each_zipped(
            self.config.parallel,
            &mut scratch.readings,
            &mut scratch.read_from,
            |i, reading, from| {
                let guided = &guided[i];
                reread(bodies.get(guided.handle), guided.applied, reading, from);
            },
        );
        if self.scratch.readings.iter().any(Result::is_err) {
            self.drop_unguidable(bodies);
        }
        let (guided, scratch) = (&self.bodies, &mut self.scratch);
        let readings = &scratch.readings;
        scratch.brakings.resize(guided.len(), 0.0);
        fill(self.config.parallel, &mut scratch.brakings, |i| {
            readings[i]
                .as_ref()
                .map_or(0.0, |snap| snap.braking(&guided[i].settings, gravity))
        });
    }

    /// Drops the bodies whose reading this step says they can no longer be guided (removed,
    /// non-finite, or no longer dynamic), with their readings, and lists them in the report.
    fn drop_unguidable(&mut self, bodies: &mut RigidBodySet) {
        let dropped = &mut self.report.dropped;
        let (history, time) = (&mut self.stall_history, self.elapsed);
        let mut readings = self.scratch.readings.iter();
        self.bodies.retain(|guided| {
            let Some(&Err(reason)) = readings.next() else {
                return true;
            };
            if let Some(body) = bodies.get_mut(guided.handle) {
                replace_applied(body, guided.applied, Wrench::default(), false);
            }
            record_stall(history, guided.handle, false, time);
            dropped.push(DroppedBody {
                handle: guided.handle,
                reason,
            });
            false
        });
        // A reading and what it was read from stay side by side.
        let mut readings = self.scratch.readings.iter();
        self.scratch
            .read_from
            .retain(|_| readings.next().is_some_and(Result::is_ok));
        self.scratch.readings.retain(Result::is_ok);
        self.reindex();
    }
}

/// The state of one guided body this step, read from rapier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Snapshot {
    pub state: BodyState,
    pub mass: MassProperties,
    pub gyroscopic: bool,
    pub gravity_scale: f32,
    pub loads: Loads,
}

/// What a body does with no command over a step (see [`Snapshot::drift`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Drift {
    /// m/s².
    pub linear: Vec3,
    /// rad/s².
    pub angular: Vec3,
    /// `1 / (1 + c dt)` for the linear damping `c`.
    pub linear_scale: f32,
}

/// What acts on a guided body besides the guidance, gravity and its contacts: the game's
/// own force and torque on it, and rapier's damping of its velocities (SPEC §11, "The
/// body's own motion").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Loads {
    /// The user's force, N: the body's force accumulator less the guidance's part.
    pub force: Vec3,
    /// The user's torque, N·m.
    pub torque: Vec3,
    /// rapier's `linear_damping`, 1/s.
    pub linear_damping: f32,
    /// rapier's `angular_damping`, 1/s.
    pub angular_damping: f32,
}

impl Snapshot {
    /// What rapier's step of `dt` does to the body's velocities with no command (m/s²,
    /// rad/s²): its gravity, the user's force and torque and the `gyroscopic` term it
    /// adds (`-ω × Iω`, or zero), all damped as rapier damps the step's velocity, by
    /// `1 / (1 + c dt)`; and that factor of the linear damping, which the command's
    /// acceleration gets too.
    pub fn drift(&self, gravity: Vec3, gyroscopic: Vec3, dt: f32) -> Drift {
        let (loads, state, mass) = (&self.loads, &self.state, &self.mass);
        let scale = |c: f32| 1.0 / (1.0 + c * dt);
        let linear_scale = scale(loads.linear_damping);
        let pushed = self.gravity_scale * gravity + loads.force / mass.mass;
        let turned = mass.world_inverse_inertia * (loads.torque - gyroscopic);
        Drift {
            linear: (pushed - loads.linear_damping * state.velocity) * linear_scale,
            angular: (turned - loads.angular_damping * state.angular_velocity)
                * scale(loads.angular_damping),
            linear_scale,
        }
    }

    /// What the body's actuators can brake with, m/s² (see [`BodySettings::braking`]),
    /// less what the user's force takes of them in any direction.
    pub fn braking(&self, settings: &BodySettings, gravity: Vec3) -> f32 {
        let mass = self.mass.mass;
        let held = (self.gravity_scale * gravity).length();
        (settings.braking(mass, held) - self.loads.force.length() / mass).max(0.0)
    }
}

/// A guided body as this step reads it: its snapshot, or why it can no longer be guided.
pub(super) type Reading = Result<Snapshot, DropReason>;

/// Everything [`read`] reads of a body, as bits, kept for a sleeping one (a moving body's
/// bits change every step). SPEC §8 *Sleeping bodies not read again*.
#[derive(Clone, Copy, Debug)]
pub(super) struct ReadFrom {
    bits: [u32; READ_BITS],
    /// `bits` are a sleeping body's, and its reading's.
    kept: bool,
    /// This step's reading is last step's: the body sleeps and its bits are as they were.
    pub again: bool,
}

/// The words of [`ReadFrom::of`].
const READ_BITS: usize = 42;

impl ReadFrom {
    pub const NONE: Self = Self {
        bits: [0; READ_BITS],
        kept: false,
        again: false,
    };

    /// The bits of a body: its pose, velocities, mass properties, locked axes, type,
    /// gyroscopic flag, gravity scale, force and torque accumulators and damping.
    fn of(body: &RigidBody) -> [u32; READ_BITS] {
        let props = body.mass_properties();
        let (local, inverse) = (&props.local_mprops, &props.effective_world_inv_inertia);
        let (rotation, frame) = (*body.rotation(), local.principal_inertia_local_frame);
        let floats = [
            body.translation().to_array(),
            props.world_com.to_array(),
            body.linvel().to_array(),
            body.angvel().to_array(),
            local.inv_principal_inertia.to_array(),
            [inverse.m11, inverse.m12, inverse.m13],
            [inverse.m22, inverse.m23, inverse.m33],
            [rotation.x, rotation.y, rotation.z],
            [rotation.w, frame.x, frame.y],
            [frame.z, frame.w, local.inv_mass],
            body.user_force().to_array(),
            body.user_torque().to_array(),
        ];
        let mut bits = [0; READ_BITS];
        for (out, float) in bits.iter_mut().zip(floats.as_flattened()) {
            *out = float.to_bits();
        }
        bits[36] = body.gravity_scale().to_bits();
        bits[37] = u32::from(props.flags.bits());
        bits[38] = body.body_type() as u32;
        bits[39] = u32::from(body.gyroscopic_forces_enabled());
        bits[40] = body.linear_damping().to_bits();
        bits[41] = body.angular_damping().to_bits();
        bits
    }
}

/// Reads a guided body into `reading`, given what the guidance `applied` to it last step.
/// A sleeping body whose bits are those its last reading came from keeps that reading:
/// [`read`] is a function of them alone (what the guidance applies is in its force
/// accumulators, so it changes them).
fn reread(body: Option<&RigidBody>, applied: Wrench, reading: &mut Reading, from: &mut ReadFrom) {
    let Some(sleeping) = body.filter(|b| b.is_sleeping()) else {
        (from.kept, from.again) = (false, false);
        *reading = read(body, applied);
        return;
    };
    let bits = ReadFrom::of(sleeping);
    from.again = from.kept && bits == from.bits;
    if !from.again {
        *reading = read(body, applied);
        (from.bits, from.kept) = (bits, reading.is_ok());
    }
}

/// Reads a guided body, if it is still in the set and can be guided, given what the
/// guidance `applied` to it last step.
pub(super) fn read(body: Option<&RigidBody>, applied: Wrench) -> Reading {
    let body = body.ok_or(DropReason::Removed)?;
    match unguidable(body) {
        Some(reason) => Err(reason),
        None => Ok(snapshot(body, applied)),
    }
}

/// Why a body can no longer be guided, if it cannot.
pub(super) fn unguidable(body: &RigidBody) -> Option<DropReason> {
    if !is_finite(body) {
        Some(DropReason::NonFinite)
    } else if !(body.is_dynamic() && has_usable_mass(body)) {
        Some(DropReason::NotGuidable)
    } else {
        None
    }
}

pub(super) fn has_usable_mass(body: &RigidBody) -> bool {
    body.mass().is_finite() && body.mass() > 0.0
}

fn is_finite(body: &RigidBody) -> bool {
    body.translation().is_finite()
        && body.rotation().is_finite()
        && body.linvel().is_finite()
        && body.angvel().is_finite()
        && body.user_force().is_finite()
        && body.user_torque().is_finite()
}

fn snapshot(body: &RigidBody, applied: Wrench) -> Snapshot {
    let props = body.mass_properties();
    let local = &props.local_mprops;
    Snapshot {
        state: BodyState {
            position: body.center_of_mass(),
            velocity: body.linvel(),
            rotation: *body.rotation(),
            angular_velocity: body.angvel(),
        },
        mass: MassProperties {
            mass: body.mass(),
            world_inertia: sdp_to_mat3(props.effective_angular_inertia()),
            world_inverse_inertia: sdp_to_mat3(props.effective_world_inv_inertia),
            principal_inertia: local.principal_inertia(),
            principal_frame: *body.rotation() * local.principal_inertia_local_frame,
        },
        gyroscopic: body.gyroscopic_forces_enabled(),
        gravity_scale: body.gravity_scale(),
        loads: Loads {
            force: body.user_force() - applied.force,
            torque: body.user_torque() - applied.torque,
            linear_damping: body.linear_damping(),
            angular_damping: body.angular_damping(),
        },
    }
}

fn sdp_to_mat3(m: SdpMatrix3<f32>) -> Mat3 {
    Mat3::from_cols(
        Vec3::new(m.m11, m.m12, m.m13),
        Vec3::new(m.m12, m.m22, m.m23),
        Vec3::new(m.m13, m.m23, m.m33),
    )
}

/// Swaps the guidance's previous contribution to the body's force and torque accumulators
/// for the new one, leaving the user's own forces in place.
pub(super) fn replace_applied(body: &mut RigidBody, previous: Wrench, next: Wrench, wake: bool) {
    let user_force = body.user_force() - previous.force;
    let user_torque = body.user_torque() - previous.torque;
    body.reset_forces(false);
    body.reset_torques(false);
    body.add_force(user_force + next.force, wake);
    body.add_torque(user_torque + next.torque, wake);
    if wake && body.is_sleeping() {
        body.wake_up(true);
    }
}

/// Whether [`replace_applied`] would leave the body as it is: nothing asks to wake it, and
/// its force and torque accumulators would come out as they are (as numbers).
pub(super) fn leaves_unchanged(
    body: &RigidBody,
    previous: Wrench,
    next: Wrench,
    wake: bool,
) -> bool {
    let (force, torque) = (body.user_force(), body.user_torque());
    !wake
        && force - previous.force + next.force == force
        && torque - previous.torque + next.torque == torque
}

/// The goal of a body's centre of mass, from a goal for its frame (the pose a user places
/// a body by). The guidance steers centres of mass; the two differ for off-centre shapes.
#[must_use]
pub fn centre_of_mass_goal(body: &RigidBody, frame_goal: Goal) -> Goal {
    // The centre of mass is a point fixed in the goal frame: it moves with the frame's
    // turn too.
    frame_goal.offset_by(body.mass_properties().local_mprops.local_com)
}

/// The radius of the smallest sphere about `centre` that holds every collider of `body`,
/// m: what the escape keeps away from static colliders.
pub(super) fn bounding_radius(body: &RigidBody, colliders: &ColliderSet, centre: Vec3) -> f32 {
    body.colliders()
        .iter()
        .filter_map(|&handle| colliders.get(handle))
        .map(|collider| {
            let sphere = collider
                .shape()
                .compute_bounding_sphere(collider.position());
            sphere.center.distance(centre) + sphere.radius
        })
        .fold(0.0, f32::max)
}

#[cfg(test)]
mod tests {
    use glam::Quat;
    use rapier3d::dynamics::{RigidBodyBuilder, RigidBodyType};
    use rapier3d::geometry::ColliderSet;
    use rapier3d::parry::mass_properties::MassProperties as RapierMass;

    use super::*;

    /// A field's name, and a change to it that does not wake the body.
    type Change = (&'static str, fn(&mut RigidBody));

    /// Gives a body without colliders these mass properties: its centre of mass, mass,
    /// principal moments and their frame.
    fn give(body: &mut RigidBody, centre: Vec3, mass: f32, moments: Vec3, frame: Quat) {
        let props = RapierMass::with_principal_inertia_frame(centre, mass, moments, frame);
        body.set_additional_mass_properties(props, false);
        body.recompute_mass_properties_from_colliders(&ColliderSet::new());
    }

    const MOMENTS: Vec3 = Vec3::new(0.1, 0.2, 0.3);

    /// A sleeping body keeps last step's reading only while every bit [`read`] reads of it
    /// is as it was: each change below, to one field and without waking the body, changes
    /// its reading, and `reread` must give the fresh one.
    #[test]
    fn a_sleeping_body_keeps_its_reading_only_while_nothing_read_changed() {
        let changes: [Change; 16] = [
            ("translation", |b| b.set_translation(Vec3::X, false)),
            ("rotation", |b| {
                b.set_rotation(Quat::from_rotation_x(0.1), false)
            }),
            ("linvel", |b| b.set_linvel(Vec3::X, false)),
            ("angvel", |b| b.set_angvel(Vec3::Y, false)),
            ("gravity scale", |b| b.set_gravity_scale(0.5, false)),
            ("gyroscopic", |b| b.enable_gyroscopic_forces(false)),
            ("locked axes", |b| b.lock_rotations(true, false)),
            ("type", |b| {
                b.set_body_type(RigidBodyType::KinematicPositionBased, false)
            }),
            ("mass", |b| {
                give(b, Vec3::ZERO, 3.0, MOMENTS, Quat::IDENTITY)
            }),
            ("moments", |b| {
                give(b, Vec3::ZERO, 2.0, 2.0 * MOMENTS, Quat::IDENTITY)
            }),
            ("principal frame", |b| {
                give(b, Vec3::ZERO, 2.0, MOMENTS, Quat::from_rotation_z(0.3))
            }),
            ("centre of mass", |b| {
                give(b, Vec3::X, 2.0, MOMENTS, Quat::IDENTITY)
            }),
            ("user force", |b| b.add_force(Vec3::X, false)),
            ("user torque", |b| b.add_torque(Vec3::Y, false)),
            ("linear damping", |b| b.set_linear_damping(0.5)),
            ("angular damping", |b| b.set_angular_damping(0.5)),
        ];
        let mut body = RigidBodyBuilder::dynamic()
            .translation(Vec3::new(1.0, 2.0, 3.0))
            .sleeping(true)
            .build();
        give(&mut body, Vec3::ZERO, 2.0, MOMENTS, Quat::IDENTITY);
        let (mut reading, mut from) = (Err(DropReason::Removed), ReadFrom::NONE);
        reread(Some(&body), Wrench::default(), &mut reading, &mut from);
        let first = reading;
        assert!(first.is_ok() && from.kept && !from.again);
        reread(Some(&body), Wrench::default(), &mut reading, &mut from);
        assert!(from.again, "nothing changed");
        for (field, change) in changes {
            let mut changed = body.clone();
            change(&mut changed);
            assert!(changed.is_sleeping(), "{field}: woken");
            let fresh = read(Some(&changed), Wrench::default());
            assert_ne!(fresh, first, "{field}: the change must change the reading");
            let (mut kept, mut kept_from) = (first, from);
            reread(Some(&changed), Wrench::default(), &mut kept, &mut kept_from);
            assert_eq!(kept, fresh, "{field}: last step's reading kept");
        }
    }

    /// [`Snapshot::drift`] is what rapier's integrator does to a body with nothing but
    /// gravity, a user's force and torque, and damping on it: the change of its velocities
    /// over one step, to f32 rounding.
    #[test]
    fn the_drift_is_rapiers_own_step() {
        use rapier3d::prelude::{ColliderBuilder, PhysicsWorld};
        let mut world = PhysicsWorld::new();
        world.gravity = Vec3::new(0.0, -9.81, 0.0);
        let dt = world.integration_parameters.dt;
        let (handle, _) = world.insert(
            RigidBodyBuilder::dynamic()
                .linvel(Vec3::new(1.0, 2.0, -0.5))
                .angvel(Vec3::new(0.0, 0.0, 3.0))
                .linear_damping(1.5)
                .angular_damping(0.8)
                .gravity_scale(0.5),
            ColliderBuilder::ball(0.3).density(2.0),
        );
        let body = &mut world.bodies[handle];
        // About the ball's own axis: no gyroscopic term.
        body.add_force(Vec3::new(0.3, 0.1, 0.2), false);
        body.add_torque(Vec3::new(0.0, 0.0, 0.01), false);
        let snap = read(Some(&world.bodies[handle]), Wrench::default()).unwrap();
        let drift = snap.drift(world.gravity, Vec3::ZERO, dt);
        world.step();
        let body = &world.bodies[handle];
        let stepped = (body.linvel() - snap.state.velocity) / dt;
        let turned = (body.angvel() - snap.state.angular_velocity) / dt;
        for (rapier, ours) in [(stepped, drift.linear), (turned, drift.angular)] {
            assert!(rapier.distance(ours) < 1e-3, "{rapier} against {ours}");
        }
        // Without the damping the prediction is off by far more than that.
        let undamped = Snapshot {
            loads: Loads {
                linear_damping: 0.0,
                ..snap.loads
            },
            ..snap
        };
        let wrong = undamped.drift(world.gravity, Vec3::ZERO, dt).linear;
        assert!(stepped.distance(wrong) > 1.0, "{stepped} against {wrong}");
    }
}
