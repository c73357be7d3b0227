//! Separation of two colliders: exact (parry), or the paper's superquadric model.

use glam::Vec3;
use hyperguide_field::Superquadric;
use rapier3d::geometry::Collider;
use rapier3d::parry::query::{QueryDispatcher, Unsupported};
use rapier3d::parry::shape::{Shape, TypedShape};

/// How the guidance measures the separation of two colliders.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleModel {
    /// Exact signed distance and witness points from parry. The default, and the only
    /// conservative one.
    #[default]
    Exact,
    /// The paper's model (SPEC §6): the other collider is replaced by the superquadric
    /// inscribed in its local bounding box with roundness `ε1 = ε2 = roundness` (a ball
    /// stays a sphere), and the distance is its radial distance to the point of this
    /// collider nearest the superquadric's centre.
    ///
    /// **Not conservative**: crossing beams can read as metres apart while they
    /// intersect. For comparison with the paper only.
    Superquadric {
        /// `ε`, in `(0, 2]`; 0.1 is box-like.
        roundness: f32,
    },
}

/// One measured pair, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Separation {
    /// Signed distance, m (negative when overlapping).
    pub distance: f32,
    /// Unit normal from the second collider toward the first.
    pub normal: Vec3,
    /// The witness point on the first collider.
    pub witness1: Vec3,
    /// The witness point on the second collider.
    pub witness2: Vec3,
}

impl ObstacleModel {
    /// The separation of `first` and `second`, or `None` when it exceeds `max_distance`.
    ///
    /// # Errors
    /// [`Unsupported`] when parry cannot measure this pair of shapes.
    pub fn separation(
        &self,
        dispatcher: &dyn QueryDispatcher,
        first: &Collider,
        second: &Collider,
        max_distance: f32,
    ) -> Result<Option<Separation>, Unsupported> {
        match *self {
            Self::Exact => exact(dispatcher, first, second, max_distance),
            Self::Superquadric { roundness } => {
                Ok(superquadric(first, second, roundness)?.filter(|s| s.distance <= max_distance))
            }
        }
    }
}

fn exact(
    dispatcher: &dyn QueryDispatcher,
    first: &Collider,
    second: &Collider,
    max_distance: f32,
) -> Result<Option<Separation>, Unsupported> {
    let (pos1, pos2) = (first.position(), second.position());
    let pos12 = pos1.inv_mul(pos2);
    let contact = dispatcher.contact(&pos12, first.shape(), second.shape(), max_distance)?;
    // parry gives each point in its own shape's frame, and normal1 in the first's frame.
    Ok(contact.map(|c| Separation {
        distance: c.dist,
        normal: -(pos1.rotation * c.normal1),
        witness1: pos1 * c.point1,
        witness2: pos2 * c.point2,
    }))
}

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

fn superquadric(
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
