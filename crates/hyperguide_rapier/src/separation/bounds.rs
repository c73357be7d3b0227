//! Lower bounds of the distance from two support points: the gap along an axis.

use glam::Vec3;
use rapier3d::geometry::Collider;
use rapier3d::math::Pose;
use rapier3d::parry::shape::TypedShape;

/// How far apart `first` and `second` are along the unit `axis` (pointing from `second`
/// toward `first`): `min a·axis - max b·axis`. A lower bound of their distance.
pub(crate) fn gap_along(axis: Vec3, first: &Collider, second: &Collider) -> f32 {
    -extent(first, -axis) - extent(second, axis)
}

/// `max x·direction` over the collider: exact for support maps (in closed form for balls,
/// cuboids and capsules), its bounding sphere's otherwise.
pub(super) fn extent(collider: &Collider, direction: Vec3) -> f32 {
    let pose: &Pose = collider.position();
    let shape = collider.shape();
    let local = || pose.rotation.inverse() * direction;
    let centre = pose.translation.dot(direction);
    match shape.as_typed_shape() {
        TypedShape::Ball(ball) => centre + ball.radius,
        TypedShape::Cuboid(cuboid) => centre + local().abs().dot(cuboid.half_extents),
        TypedShape::Capsule(capsule) => {
            let local = local();
            let segment = &capsule.segment;
            centre + segment.a.dot(local).max(segment.b.dot(local)) + capsule.radius
        }
        _ => match shape.as_support_map() {
            Some(support) => support.support_point(pose, direction).dot(direction),
            None => {
                let sphere = shape.compute_local_bounding_sphere();
                (pose * sphere.center).dot(direction) + sphere.radius
            }
        },
    }
}
