//! Separation of two colliders: exact (parry), or the paper's superquadric model.

use glam::Vec3;
use hyperguide_field::Superquadric;
use rapier3d::geometry::Collider;
use rapier3d::math::Pose;
use rapier3d::parry::query::contact::contact_support_map_support_map_with_params;
use rapier3d::parry::query::gjk::{GJKResult, VoronoiSimplex};
use rapier3d::parry::query::{QueryDispatcher, Unsupported};
use rapier3d::parry::shape::{Shape, SupportMap, TypedShape};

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

impl ObstacleModel {
    /// [`ObstacleModel::separation`] for a pair measured step after step. `axis` is the
    /// separating direction the last call found (world frame, from `second` toward
    /// `first`), or zero; it is updated.
    ///
    /// With the exact model and `test_axis`, a pair farther apart than `max_distance` along
    /// `axis` (or, without one, along the line between their centres) is rejected from two
    /// support points, without the distance query: the gap along any axis is a lower bound
    /// of the distance. Otherwise, two support-map shapes run parry's GJK, with a capsule
    /// reduced to its segment and radius (GJK converges far faster on the sharp segment);
    /// other pairs use parry's dispatcher.
    ///
    /// # Errors
    /// [`Unsupported`] when parry cannot measure this pair of shapes.
    pub fn separation_from(
        &self,
        dispatcher: &dyn QueryDispatcher,
        first: &Collider,
        second: &Collider,
        max_distance: f32,
        axis: &mut Vec3,
        test_axis: bool,
    ) -> Result<Option<Separation>, Unsupported> {
        if *self != Self::Exact {
            return self.separation(dispatcher, first, second, max_distance);
        }
        let (pos1, pos2) = (first.position(), second.position());
        let probe = if *axis == Vec3::ZERO {
            (pos1.translation - pos2.translation).normalize_or_zero()
        } else {
            *axis
        };
        if test_axis && probe != Vec3::ZERO && gap_along(probe, first, second) > max_distance {
            *axis = probe;
            return Ok(None);
        }
        let (shape1, shape2) = (first.shape(), second.shape());
        let (mut margin1, mut margin2) = (0.0, 0.0);
        let gjk = match (core(shape1, &mut margin1), core(shape2, &mut margin2)) {
            // Balls have exact closed forms in the dispatcher.
            (Some(s1), Some(s2)) if shape1.as_ball().is_none() && shape2.as_ball().is_none() => {
                // GJK starts from the line between the origins, as parry's own query does,
                // not from `axis`: its f32 tolerance (about 1e-3 of the distance) would
                // otherwise make the result depend on the history of the pair.
                let pos12 = pos1.inv_mul(pos2);
                let simplex = &mut VoronoiSimplex::new();
                contact_support_map_support_map_with_params(
                    &pos12,
                    s1,
                    s2,
                    max_distance + margin1 + margin2,
                    simplex,
                    None,
                )
            }
            _ => GJKResult::Intersection,
        };
        let separation = match gjk {
            // The closest points of rounded shapes lie a margin out from their cores'.
            GJKResult::ClosestPoints(point1, point2_1, normal1) => Some(Separation {
                distance: (point2_1 - point1).dot(normal1) - margin1 - margin2,
                normal: -(pos1.rotation * normal1),
                witness1: pos1 * (point1 + margin1 * normal1),
                witness2: pos1 * (point2_1 - margin2 * normal1),
            }),
            GJKResult::NoIntersection(direction1) => {
                *axis = -(pos1.rotation * direction1).normalize_or_zero();
                return Ok(None);
            }
            // Not two support maps (or GJK gave up): parry's dispatcher.
            GJKResult::Intersection | GJKResult::Proximity(_) => {
                exact(dispatcher, first, second, max_distance)?
            }
        };
        if let Some(separation) = separation {
            *axis = separation.normal;
        }
        Ok(separation)
    }
}

/// The support map GJK runs on, and the margin the shape adds around it: a capsule is its
/// segment grown by its radius, and GJK converges much faster on the sharp segment.
fn core<'a>(shape: &'a dyn Shape, margin: &mut f32) -> Option<&'a dyn SupportMap> {
    if let Some(capsule) = shape.as_capsule() {
        *margin = capsule.radius;
        return Some(&capsule.segment);
    }
    shape.as_support_map()
}

/// How far apart `first` and `second` are along the unit `axis` (pointing from `second`
/// toward `first`): `min a·axis - max b·axis`. A lower bound of their distance.
pub(crate) fn gap_along(axis: Vec3, first: &Collider, second: &Collider) -> f32 {
    -extent(first, -axis) - extent(second, axis)
}

/// `max x·direction` over the collider: exact for support maps, its bounding sphere's
/// otherwise.
fn extent(collider: &Collider, direction: Vec3) -> f32 {
    let pose: &Pose = collider.position();
    match collider.shape().as_support_map() {
        Some(support) => support.support_point(pose, direction).dot(direction),
        None => {
            let sphere = collider.shape().compute_local_bounding_sphere();
            (pose * sphere.center).dot(direction) + sphere.radius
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
