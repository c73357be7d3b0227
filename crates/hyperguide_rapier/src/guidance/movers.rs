//! The unguided bodies near guided ones, as the safety filter sees them: a dynamic body's
//! velocity and what gravity and the user's force do to it, a kinematic body's velocity
//! for the coming step and how fast it changes (SPEC §11, "Moving obstacles").

use glam::Vec3;
use rapier3d::data::Coarena;
use rapier3d::dynamics::{RigidBody, RigidBodyHandle, RigidBodySet, RigidBodyType};
use rapier3d::geometry::{Collider, ColliderSet};
use rapier3d::math::Pose;

use crate::neighbours::CandidatePair;

/// A kinematic body near a guided one, as a step read it.
#[derive(Clone, Copy, Debug, Default)]
struct Mover {
    velocity: Vec3,
    angular_velocity: Vec3,
    accel: Vec3,
    /// The step that read it.
    step: u64,
}

/// The kinematic bodies near guided ones, remembered from one step to the next so that
/// their acceleration can be estimated.
#[derive(Default)]
pub(super) struct Movers {
    seen: Coarena<Mover>,
    step: u64,
}

impl Movers {
    /// Reads every kinematic body that a listed pair without a second guided body has as
    /// its other body: its velocity for the coming step (from its next pose, if it is moved
    /// by position) and the change since the last step that read it, if that was the step
    /// before.
    pub fn refresh<'p>(
        &mut self,
        unguided_pairs: impl Iterator<Item = &'p CandidatePair>,
        colliders: &ColliderSet,
        bodies: &RigidBodySet,
        dt: f32,
    ) {
        self.step += 1;
        for pair in unguided_pairs {
            let Some(handle) = colliders.get(pair.collider2).and_then(Collider::parent) else {
                continue;
            };
            let Some(body) = bodies.get(handle).filter(|b| b.is_kinematic()) else {
                continue;
            };
            let last = self.seen.get(handle.0).copied();
            if last.is_some_and(|m| m.step == self.step) {
                continue;
            }
            let (velocity, angular_velocity) = coming_velocity(body, dt);
            let accel = match last {
                Some(m) if m.step + 1 == self.step && velocity.is_finite() => {
                    (velocity - m.velocity) / dt
                }
                _ => Vec3::ZERO,
            };
            self.seen.insert(
                handle.0,
                Mover {
                    velocity,
                    angular_velocity,
                    accel,
                    step: self.step,
                },
            );
        }
    }

    /// How an unguided body moves, as the filter sees it: (velocity, angular velocity,
    /// acceleration). A dynamic one accelerates with gravity (unless it sleeps) and the
    /// user's force, a kinematic one as [`Movers::refresh`] read it, a fixed one not at
    /// all. `None` when that is not finite.
    pub fn motion(
        &self,
        handle: RigidBodyHandle,
        body: &RigidBody,
        gravity: Vec3,
    ) -> Option<(Vec3, Vec3, Vec3)> {
        let (velocity, angular_velocity, accel) = if body.is_kinematic() {
            match self.seen.get(handle.0).filter(|m| m.step == self.step) {
                Some(m) => (m.velocity, m.angular_velocity, m.accel),
                None => (body.linvel(), body.angvel(), Vec3::ZERO),
            }
        } else if body.is_dynamic() && !body.is_sleeping() && body.mass() > 0.0 {
            let pushed = body.gravity_scale() * gravity + body.user_force() / body.mass();
            (body.linvel(), body.angvel(), pushed)
        } else {
            (body.linvel(), body.angvel(), Vec3::ZERO)
        };
        (velocity.is_finite() && angular_velocity.is_finite() && accel.is_finite()).then_some((
            velocity,
            angular_velocity,
            accel,
        ))
    }
}

/// A kinematic body's velocity over the coming step: the one rapier will interpolate from
/// its next pose if it is moved by position, its own if it is moved by velocity.
fn coming_velocity(body: &RigidBody, dt: f32) -> (Vec3, Vec3) {
    if body.body_type() != RigidBodyType::KinematicPositionBased {
        return (body.linvel(), body.angvel());
    }
    let (now, next) = (body.position(), body.next_position());
    let shift = Pose::from_translation(now * body.local_center_of_mass());
    let step = shift.inverse() * *next * now.inverse() * shift;
    (step.translation / dt, step.rotation.to_scaled_axis() / dt)
}
