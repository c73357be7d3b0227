//! What the list knows of each collider: what makes it a pair (its signature), where it
//! was at the build, and its bounding sphere and motion since.

use glam::Vec3;
use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};
use rapier3d::geometry::{Collider, ColliderHandle, ColliderSet, InteractionGroups};
use rapier3d::math::Pose;
use rapier3d::parry::partitioning::Bvh;

use super::{GuidedColliders, Neighbours, index};

/// What decides whether two colliders are a pair; any change forces a rebuild.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Signature {
    handle: ColliderHandle,
    parent: Option<RigidBodyHandle>,
    /// The address of the collider's shared shape: a new shape is a new address.
    shape: usize,
    groups: InteractionGroups,
    enabled: bool,
    sensor: bool,
}

impl Signature {
    pub fn of(handle: ColliderHandle, collider: &Collider) -> Self {
        Self {
            handle,
            parent: collider.parent(),
            shape: std::sync::Arc::as_ptr(&collider.shared_shape().0).cast::<u8>() as usize,
            groups: collider.collision_groups(),
            enabled: collider.is_enabled(),
            sensor: collider.is_sensor(),
        }
    }
}

/// One collider as the list last saw it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tracked {
    pub signature: Signature,
    /// Its pose when the list was built.
    pub built_at: Pose,
    /// Its pose at the last step.
    pub last_pose: Pose,
    /// The farthest any point of its shape is from its origin, m.
    pub radius: f32,
    /// Its bounding sphere's centre, in its own frame.
    pub local_centre: Vec3,
}

/// A tracked collider's bounding sphere and motion: what the tests of each listed pair
/// (every step) and of each candidate leaf (every rebuild) read, kept apart from the rest
/// of what is tracked so that they stay in cache.
#[derive(Clone, Copy, Debug)]
pub(super) struct Sphere {
    /// This step, in the world.
    pub centre: Vec3,
    pub radius: f32,
    /// How far any point of the collider can have moved since the list was built, m (see
    /// [`displacement`]).
    pub moved: f32,
    /// Its body's linear velocity when the list was built, m/s (zero without a body).
    pub velocity: Vec3,
    /// Its body's guided number, if it is guided.
    pub guided: Option<usize>,
    /// Its pose is last step's, to the bit (a sleeping or fixed body's collider).
    pub still: bool,
}

impl Neighbours {
    /// Records every collider's signature, pose, bounding sphere and body. Reuses the
    /// storage.
    pub(super) fn track(&mut self, world: &GuidedColliders<'_>) {
        let (bodies, colliders, guided) = (world.bodies, world.colliders, world.guided);
        self.tracked.iter_mut().for_each(|t| *t = None);
        self.spheres.iter_mut().for_each(|s| *s = None);
        self.static_colliders = 0;
        self.accepted_static_colliders = 0;
        for (handle, collider) in colliders.iter() {
            let body = collider.parent().and_then(|parent| bodies.get(parent));
            let fixed = body.is_none_or(|b| b.is_fixed());
            let solid_static = fixed && !collider.is_sensor();
            self.static_colliders += usize::from(solid_static);
            self.accepted_static_colliders +=
                usize::from(solid_static && world.accepts(handle, collider));
            let i = index(handle);
            if i >= self.tracked.len() {
                self.tracked.resize(i + 1, None);
                self.spheres.resize(i + 1, None);
            }
            let sphere = collider.shape().compute_local_bounding_sphere();
            let pose = collider.position();
            self.tracked[i] = Some(Tracked {
                signature: Signature::of(handle, collider),
                built_at: *pose,
                last_pose: *pose,
                radius: sphere.center.length() + sphere.radius,
                local_centre: sphere.center,
            });
            self.spheres[i] = Some(Sphere {
                centre: pose * sphere.center,
                radius: sphere.radius,
                moved: 0.0,
                velocity: body.map_or(Vec3::ZERO, |b| b.linvel()),
                guided: collider
                    .parent()
                    .and_then(|parent| guided.get(parent.0))
                    .copied(),
                // The pairs' slots start over at a build.
                still: false,
            });
        }
        self.tracked_count = colliders.len();
    }
}

/// One pass over every collider, for the candidate search:
/// - whether rapier's broad phase has a leaf for each enabled collider (it has none before
///   the first physics step, or for colliders inserted since the last one);
/// - how far any collider can have moved since the broad phase stored its AABB: one step
///   at its body's current linear and angular speed, doubled for safety, plus 1 mm.
pub(super) fn scan_colliders(
    dt: f32,
    tree: &Bvh,
    bodies: &RigidBodySet,
    colliders: &ColliderSet,
) -> (bool, f32) {
    let mut complete = true;
    let mut fastest = 0.0f32;
    for (handle, collider) in colliders.iter() {
        complete &= !collider.is_enabled() || tree.leaf_node(handle.into_raw_parts().0).is_some();
        let Some(body) = collider.parent().and_then(|h| bodies.get(h)) else {
            continue;
        };
        if body.is_fixed() {
            continue;
        }
        let sphere = collider.shape().compute_local_bounding_sphere();
        let radius = (collider.position().translation - body.center_of_mass()).length()
            + sphere.center.length()
            + sphere.radius;
        fastest = fastest.max(body.linvel().length() + body.angvel().length() * radius);
    }
    (complete, 2.0 * dt * fastest + 1e-3)
}

/// The farthest any point within `radius` of a collider's origin has moved from `from` to
/// `to`: the origin's displacement plus the chord `2 sin(θ/2) · radius` of the turn.
pub(super) fn displacement(from: &Pose, to: &Pose, radius: f32) -> f32 {
    let cos_half = from.rotation.dot(to.rotation).abs().min(1.0);
    let chord = 2.0 * (1.0 - cos_half * cos_half).sqrt();
    from.translation.distance(to.translation) + chord * radius
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn displacement_bounds_every_point_of_a_turning_shape() {
        let from = Pose::from_parts(Vec3::new(1.0, 2.0, 3.0), Quat::from_rotation_y(0.3));
        let to = Pose::from_parts(Vec3::new(1.1, 2.0, 2.9), Quat::from_rotation_x(1.2));
        let radius = 2.0;
        let bound = displacement(&from, &to, radius);
        for k in 0..200 {
            let t = k as f32 * 0.37;
            let p = Vec3::new(t.sin() * t.cos(), t.cos(), (2.0 * t).sin()).normalize() * radius;
            assert!((to * p).distance(from * p) <= bound * (1.0 + 1e-5) + 1e-6);
        }
        // The bound is tight for a point at the radius, normal to the turn's axis.
        let turn = Pose::from_parts(Vec3::ZERO, Quat::from_rotation_z(0.5));
        let point = Vec3::X * radius;
        let moved = (turn * point).distance(point);
        let bound = displacement(&Pose::IDENTITY, &turn, radius);
        assert!((bound - moved).abs() < 1e-5, "{bound} vs {moved}");
    }
}
