//! The paper's obstacle model (SPEC §6): the other collider as the superquadric inscribed
//! in its local bounding box.

use glam::Vec3;
use hyperguide_field::Superquadric;
use rapier3d::geometry::Collider;
use rapier3d::parry::query::Unsupported;
use rapier3d::parry::shape::{Shape, TypedShape};

use super::Separation;

/// The superquadric standing in for a shape, and its centre in the shape's local frame.
/// Flat shapes (a zero extent) have none.
fn stand_in(shape: &dyn Shape, roundness: f32) -> Result<(Superquadric, Vec3), Unsupported> {
    let (half_extents, eps, centre) = match shape.as_typed_shape() {
        TypedShape::Ball(ball) => (Vec3::splat(ball.radius), 1.0, Vec3::ZERO),
        _ => {
            let aabb = shape.compute_local_aabb();
            (aabb.half_extents(), roundness, aabb.center())
        }
    };
    Superquadric::new(half_extents, eps, eps)
        .map(|quadric| (quadric, centre))
        .map_err(|_| Unsupported)
}

pub(super) fn superquadric(
    first: &Collider,
    second: &Collider,
    roundness: f32,
) -> Result<Option<Separation>, Unsupported> {
    let (quadric, local_centre) = stand_in(second.shape(), roundness)?;
    let pos2 = second.position();
    let centre = pos2 * local_centre;
    let witness1 = first
        .shape()
        .project_point(first.position(), centre, true)
        .point;
    let at = quadric.radial_distance_at(centre, pos2.rotation, witness1);
    // At the superquadric's centre the gradient vanishes; push along the centre line.
    let normal = at
        .point_gradient
        .try_normalize()
        .or_else(|| (first.position().translation - centre).try_normalize())
        .unwrap_or(Vec3::X);
    Ok(Some(Separation {
        distance: at.distance,
        normal,
        witness1,
        witness2: witness1 - at.distance * normal,
    }))
}
