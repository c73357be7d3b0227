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
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "scenario", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "scenario",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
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
        let (shape1, shape2) = (first.shape(), second.shape());
        if let (Some(ball1), Some(ball2)) = (shape1.as_ball(), shape2.as_ball()) {
            let separation = balls(pos1, ball1.radius, pos2, ball2.radius);
            *axis = separation.normal;
            return Ok(Some(separation).filter(|s| s.distance <= max_distance));
        }
        let probe = if *axis == Vec3::ZERO {
            (pos1.translation - pos2.translation).normalize_or_zero()
        } else {
            *axis
        };
        if test_axis && probe != Vec3::ZERO && gap_along(probe, first, second) > max_distance {
            *axis = probe;
            return Ok(None);
        }
        // A ball and another shape go to the dispatcher, whose point projection is exact
        // and cheaper than GJK.
        let no_ball = shape1.as_ball().is_none() && shape2.as_ball().is_none();
        let (mut margin1, mut margin2) = (0.0, 0.0);
        let gjk = match (core(shape1), core(shape2)) {
            (Some((s1, m1)), Some((s2, m2))) if no_ball => {
                (margin1, margin2) = (m1, m2);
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

/// Two balls, in closed form (parry's `contact_ball_ball`, without the dispatch).
fn balls(pos1: &Pose, radius1: f32, pos2: &Pose, radius2: f32) -> Separation {
    let (centre1, centre2) = (pos1.translation, pos2.translation);
    let normal = (centre1 - centre2).try_normalize().unwrap_or(Vec3::X);
    Separation {
        distance: centre1.distance(centre2) - radius1 - radius2,
        normal,
        witness1: centre1 - radius1 * normal,
        witness2: centre2 + radius2 * normal,
    }
}

/// The support map GJK runs on, and the margin the shape adds around it: a capsule is its
/// segment grown by its radius, and GJK converges much faster on the sharp segment.
fn core(shape: &dyn Shape) -> Option<(&dyn SupportMap, f32)> {
    match shape.as_capsule() {
        Some(capsule) => Some((&capsule.segment, capsule.radius)),
        None => shape.as_support_map().map(|support| (support, 0.0)),
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;
    use rand::{Rng, SeedableRng, rngs::StdRng};
    use rapier3d::geometry::{ColliderBuilder, SharedShape};
    use rapier3d::parry::query::DefaultQueryDispatcher;

    fn random_collider(rng: &mut StdRng) -> Collider {
        let shape = match rng.random_range(0..4) {
            0 => SharedShape::ball(rng.random_range(0.1..0.5)),
            1 => SharedShape::cuboid(
                rng.random_range(0.05..0.6),
                rng.random_range(0.05..0.6),
                rng.random_range(0.05..0.6),
            ),
            2 => SharedShape::capsule_y(rng.random_range(0.05..0.5), rng.random_range(0.05..0.3)),
            _ => SharedShape::convex_hull(&[
                Vec3::ZERO,
                Vec3::X * 0.5,
                Vec3::Y * 0.4,
                Vec3::Z * 0.3,
                Vec3::splat(0.2),
            ])
            .unwrap(),
        };
        let position = Vec3::from_array(std::array::from_fn(|_| rng.random_range(-1.2..1.2)));
        let axis = Vec3::from_array(std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let rotation = Quat::from_axis_angle(
            axis.try_normalize().unwrap_or(Vec3::Z),
            rng.random_range(0.0..6.3),
        );
        ColliderBuilder::new(shape)
            .position(Pose::from_parts(position, rotation))
            .build()
    }

    /// The coherent query agrees with parry's `contact` on random pairs of every shape,
    /// whatever axis it is handed: an axis only ever rejects pairs beyond `max_distance`.
    #[test]
    fn coherent_query_matches_parry_whatever_the_axis() {
        let mut rng = StdRng::seed_from_u64(21);
        let dispatcher = DefaultQueryDispatcher;
        let max_distance = 0.5;
        let (mut within, mut rejected, mut worst) = (0, 0, 0.0f32);
        for _ in 0..5000 {
            let (first, second) = (random_collider(&mut rng), random_collider(&mut rng));
            let reference = exact(&dispatcher, &first, &second, max_distance).unwrap();
            let mut axis = match rng.random_range(0..3) {
                0 => Vec3::ZERO,
                _ => Vec3::from_array(std::array::from_fn(|_| rng.random_range(-1.0..1.0)))
                    .normalize_or_zero(),
            };
            let ours = ObstacleModel::Exact
                .separation_from(&dispatcher, &first, &second, max_distance, &mut axis, true)
                .unwrap();
            match (reference, ours) {
                (Some(r), Some(o)) => {
                    within += 1;
                    // A certificate: the witnesses lie on the shapes, so the distance is
                    // at most |w1 - w2|; the gap along the normal is a lower bound; the two
                    // meet. (parry's `contact` can be 3 mm long on capsules; ours is not.)
                    let on_first =
                        first
                            .shape()
                            .distance_to_point(first.position(), o.witness1, true);
                    let on_second =
                        second
                            .shape()
                            .distance_to_point(second.position(), o.witness2, true);
                    assert!(on_first < 1e-4 && on_second < 1e-4, "{o:?}");
                    let gap = o.witness1 - o.witness2;
                    assert!((gap - o.distance * o.normal).length() < 1e-4, "{o:?}");
                    // GJK stops once its bounds agree to about 1e-3 of the distance.
                    let tolerance = 1e-4 + 2e-3 * o.distance.abs();
                    if o.distance > 0.0 {
                        let bound = gap_along(o.normal, &first, &second);
                        assert!((bound - o.distance).abs() < tolerance, "{bound} vs {o:?}");
                    }
                    assert!(o.distance <= r.distance + tolerance, "{o:?} vs parry {r:?}");
                    worst = worst.max(r.distance - o.distance);
                }
                (None, None) => rejected += 1,
                (Some(r), None) | (None, Some(r)) => {
                    // Only a pair at the edge of max_distance may fall either side.
                    assert!((r.distance - max_distance).abs() < 5e-3, "{r:?}");
                }
            }
        }
        println!("{within} within, {rejected} beyond; parry's contact up to {worst} m longer");
        assert!(
            within > 500 && rejected > 500,
            "{within} within, {rejected} beyond"
        );
    }
}
