//! The unguided bodies near guided ones, as the safety filter sees them: a dynamic body's
//! velocity and what gravity and the user's force do to it (or, held by its contacts, what
//! they let it do), a kinematic body's velocity for the coming step and how fast it changes
//! (SPEC §11, "Moving obstacles").

use glam::Vec3;
use rapier3d::data::Coarena;
use rapier3d::dynamics::{RigidBody, RigidBodyHandle, RigidBodySet, RigidBodyType};
use rapier3d::geometry::{Collider, ColliderSet, NarrowPhase};
use rapier3d::math::Pose;

use crate::neighbours::CandidatePair;

/// An unguided body near a guided one, as a step read it.
#[derive(Clone, Copy, Debug, Default)]
struct Mover {
    velocity: Vec3,
    angular_velocity: Vec3,
    accel: Vec3,
    /// The step that read it.
    step: u64,
}

/// The kinematic and awake dynamic bodies near guided ones, remembered from one step to
/// the next so that their acceleration can be estimated.
#[derive(Default)]
pub(super) struct Movers {
    seen: Coarena<Mover>,
    step: u64,
}

impl Movers {
    /// Reads every kinematic or awake dynamic body that a listed pair without a second
    /// guided body has as its other body, and estimates its acceleration:
    ///
    /// - a kinematic body's velocity for the coming step (from its next pose, if it is
    ///   moved by position), and its change since the last step that read it, if that was
    ///   the step before;
    /// - a dynamic body's gravity and the user's force on it (its free fall) while none of
    ///   its colliders touches anything; held by contacts, the change of its velocity
    ///   over the last step (a crate resting on a shelf does not fall), no larger than its
    ///   free fall: a contact's impulse in one step is no guide to the next.
    pub fn refresh<'p>(
        &mut self,
        unguided_pairs: impl Iterator<Item = &'p CandidatePair>,
        (colliders, narrow_phase): (&ColliderSet, &NarrowPhase),
        bodies: &RigidBodySet,
        (gravity, dt): (Vec3, f32),
    ) {
        self.step += 1;
        for pair in unguided_pairs {
            let Some(handle) = colliders.get(pair.collider2).and_then(Collider::parent) else {
                continue;
            };
            let Some(body) = bodies.get(handle).filter(|b| tracked(b)) else {
                continue;
            };
            let last = self.seen.get(handle.0).copied();
            if last.is_some_and(|m| m.step == self.step) {
                continue;
            }
            let (velocity, angular_velocity) = coming_velocity(body, dt);
            let change = match last {
                Some(m) if m.step + 1 == self.step && velocity.is_finite() => {
                    Some((velocity - m.velocity) / dt)
                }
                _ => None,
            };
            let accel = if body.is_kinematic() {
                change.unwrap_or(Vec3::ZERO)
            } else {
                let free = free_fall(body, gravity);
                match change.filter(|_| touches(body, narrow_phase)) {
                    Some(change) => change.clamp_length_max(free.length()),
                    None => free,
                }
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
    /// acceleration). A kinematic or awake dynamic one as [`Movers::refresh`] read it (a
    /// dynamic one it did not read falls freely), a fixed or sleeping one not at all.
    /// `None` when that is not finite.
    pub fn motion(
        &self,
        handle: RigidBodyHandle,
        body: &RigidBody,
        gravity: Vec3,
    ) -> Option<(Vec3, Vec3, Vec3)> {
        // What this step's refresh read is of the same set, so it is still tracked.
        let seen = self.seen.get(handle.0).filter(|m| m.step == self.step);
        let (velocity, angular_velocity, accel) = match seen {
            Some(m) => (m.velocity, m.angular_velocity, m.accel),
            None if tracked(body) && body.is_dynamic() => {
                (body.linvel(), body.angvel(), free_fall(body, gravity))
            }
            None => (body.linvel(), body.angvel(), Vec3::ZERO),
        };
        (velocity.is_finite() && angular_velocity.is_finite() && accel.is_finite()).then_some((
            velocity,
            angular_velocity,
            accel,
        ))
    }
}

/// Whether [`Movers`] estimates how `body` accelerates: it is kinematic, or dynamic,
/// awake and with a mass.
fn tracked(body: &RigidBody) -> bool {
    body.is_kinematic() || (body.is_dynamic() && !body.is_sleeping() && body.mass() > 0.0)
}

/// A dynamic body's acceleration with nothing holding it: its gravity and the user's force.
fn free_fall(body: &RigidBody, gravity: Vec3) -> Vec3 {
    body.gravity_scale() * gravity + body.user_force() / body.mass()
}

/// Whether some collider of `body` is in contact with something, in rapier's contact graph.
fn touches(body: &RigidBody, narrow_phase: &NarrowPhase) -> bool {
    body.colliders().iter().any(|&collider| {
        narrow_phase
            .contact_pairs_with(collider)
            .any(|pair| pair.has_any_active_contact())
    })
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
