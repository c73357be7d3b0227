//! The snapshot stage, and the only code that touches a rapier `RigidBody`: reading its
//! state, swapping the guidance's wrench in its force accumulators, and deciding whether
//! it can be guided.

use glam::{Mat3, Vec3};
use hyperguide_field::{BodyState, Goal, MassProperties, Wrench};
use rapier3d::dynamics::{RigidBody, RigidBodySet};
use rapier3d::geometry::ColliderSet;
use rapier3d::parry::utils::SdpMatrix3;

use super::Guidance;

use crate::parallel::fill;
use crate::report::{DropReason, DroppedBody, record_stall};

impl Guidance {
    /// The snapshot stage: reads every guided body (in parallel if asked), drops the ones
    /// that can no longer be guided, and finds what each one's actuators can brake with,
    /// for the safety filter.
    pub(super) fn snapshot(&mut self, bodies: &mut RigidBodySet, gravity: Vec3) {
        let (guided, readings) = (&self.bodies, &mut self.scratch.readings);
        readings.resize(guided.len(), Err(DropReason::Removed));
        fill(self.config.parallel, readings, |i| {
            read(bodies.get(guided[i].handle))
        });
        if readings.iter().any(Result::is_err) {
            self.drop_unguidable(bodies);
        }
        let (guided, scratch) = (&self.bodies, &mut self.scratch);
        let readings = &scratch.readings;
        scratch.brakings.resize(guided.len(), 0.0);
        fill(self.config.parallel, &mut scratch.brakings, |i| {
            readings[i].as_ref().map_or(0.0, |snap| {
                let g = (snap.gravity_scale * gravity).length();
                guided[i].settings.braking(snap.mass.mass, g)
            })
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
}

/// A guided body as this step reads it: its snapshot, or why it can no longer be guided.
pub(super) type Reading = Result<Snapshot, DropReason>;

/// Reads a guided body, if it is still in the set and can be guided.
pub(super) fn read(body: Option<&RigidBody>) -> Reading {
    let body = body.ok_or(DropReason::Removed)?;
    match unguidable(body) {
        Some(reason) => Err(reason),
        None => Ok(snapshot(body)),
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
}

fn snapshot(body: &RigidBody) -> Snapshot {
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
