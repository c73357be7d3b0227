//! Separation of two colliders: exact, or the paper's superquadric model.
//!
//! The exact model measures each pair the cheapest exact way (SPEC §5 *Exactness*): balls
//! and capsules with each other and a ball with a cuboid in closed form, cuboids with
//! cuboids and capsules by the separating-axis test and its certificate ([`cuboid`]), and
//! the rest, or the ties, with parry's GJK or its query dispatcher.

mod cuboid;

use glam::{Mat3, Vec3};
use hyperguide_field::Superquadric;
use rapier3d::geometry::Collider;
use rapier3d::math::Pose;
use rapier3d::parry::query::contact::contact_support_map_support_map_with_params;
use rapier3d::parry::query::gjk::{GJKResult, VoronoiSimplex};
use rapier3d::parry::query::{QueryDispatcher, Unsupported};
use rapier3d::parry::shape::{Cuboid, Segment, Shape, SupportMap, TypedShape};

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
    /// With the exact model, balls and capsules with each other and a ball with a cuboid
    /// are measured in closed form. Otherwise, with `test_axis`, a pair farther apart than
    /// `max_distance` along `axis` (or, without one, along the line between their centres)
    /// is rejected from two support points, without the distance query: the gap along any
    /// axis is a lower bound of the distance. Then a cuboid with a cuboid or a capsule goes
    /// to the separating-axis test; GJK (on a capsule's segment and radius, where it
    /// converges far faster) takes what that leaves, and parry's dispatcher the rest.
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
        Ok(
            match self.measure_from(dispatcher, first, second, max_distance, axis, test_axis)? {
                Measured::Within(separation) => Some(separation),
                Measured::Beyond(_) => None,
            },
        )
    }

    /// [`ObstacleModel::separation_from`], with a lower bound of the distance of a pair
    /// found beyond `max_distance` (at least `max_distance`; exactly it where the query
    /// proves no more).
    pub(crate) fn measure_from(
        &self,
        dispatcher: &dyn QueryDispatcher,
        first: &Collider,
        second: &Collider,
        max_distance: f32,
        axis: &mut Vec3,
        test_axis: bool,
    ) -> Result<Measured, Unsupported> {
        // A query's distance beyond `max_distance` is not a lower bound (GJK's and
        // parry's read long), so it proves only `max_distance`.
        let beyond = |separation: Option<Separation>| match separation {
            Some(separation) if separation.distance <= max_distance => Measured::Within(separation),
            _ => Measured::Beyond(max_distance),
        };
        if *self != Self::Exact {
            return Ok(beyond(self.separation(
                dispatcher,
                first,
                second,
                max_distance,
            )?));
        }
        let (pos1, pos2) = (first.position(), second.position());
        let (core1, core2) = (Core::of(first.shape()), Core::of(second.shape()));
        if let Some(separation) = closed_form(pos1, core1, pos2, core2) {
            // Cores that meet have no normal of their own: the dispatcher's penetration.
            return Ok(match separation {
                Some(separation) => {
                    *axis = separation.normal;
                    Measured::exact(separation, max_distance)
                }
                None => {
                    let separation = exact(dispatcher, first, second, max_distance)?;
                    if let Some(separation) = separation {
                        *axis = separation.normal;
                    }
                    beyond(separation)
                }
            });
        }
        let probe = if *axis == Vec3::ZERO {
            (pos1.translation - pos2.translation).normalize_or_zero()
        } else {
            *axis
        };
        if test_axis && probe != Vec3::ZERO {
            let gap = gap_along(probe, first, second);
            if gap > max_distance {
                *axis = probe;
                return Ok(Measured::Beyond(gap));
            }
        }
        if let Some(measured) = cuboid_pair(pos1, core1, pos2, core2, max_distance) {
            if let Measured::Within(separation) = measured {
                *axis = separation.normal;
            }
            return Ok(measured);
        }
        let (margin1, margin2) = (core1.margin(), core2.margin());
        // GJK starts from the line between the origins, as parry's own query does, not
        // from `axis`: its f32 tolerance (about 1e-3 of the distance) would otherwise make
        // the result depend on the history of the pair.
        let pos12 = pos1.inv_mul(pos2);
        let gjk = gjk(&pos12, core1, core2, max_distance + margin1 + margin2);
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
                let gap = if *axis == Vec3::ZERO {
                    max_distance
                } else {
                    gap_along(*axis, first, second)
                };
                return Ok(Measured::Beyond(gap.max(max_distance)));
            }
            // Not two support maps (or GJK gave up): parry's dispatcher.
            GJKResult::Intersection | GJKResult::Proximity(_) => {
                exact(dispatcher, first, second, max_distance)?
            }
        };
        if let Some(separation) = separation {
            *axis = separation.normal;
        }
        Ok(beyond(separation))
    }
}

/// What [`ObstacleModel::measure_from`] found.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Measured {
    /// Within the distance asked about.
    Within(Separation),
    /// Beyond it: a lower bound of the distance.
    Beyond(f32),
}

/// How much longer than the truth an exact path's distance may read, m: the closed forms'
/// f32 rounding (the tests bound it by 1e-6 m), and the cuboids' certificate.
const EXACT_TO: f32 = 1e-5;

impl Measured {
    /// A separation exact to [`EXACT_TO`], against `max_distance`: within it, or beyond
    /// it by at least the distance less that.
    fn exact(separation: Separation, max_distance: f32) -> Self {
        if separation.distance <= max_distance {
            Self::Within(separation)
        } else {
            Self::Beyond((separation.distance - EXACT_TO).max(max_distance))
        }
    }
}

/// What the exact query sees of a shape.
#[derive(Clone, Copy)]
enum Core<'a> {
    /// A ball or a capsule: closed forms with each other.
    Rounded(Rounded),
    Cuboid(&'a Cuboid),
    /// Another support map, for GJK.
    Support(&'a dyn SupportMap),
    /// Not a support map: parry's dispatcher.
    Other,
}

impl<'a> Core<'a> {
    fn of(shape: &'a dyn Shape) -> Self {
        match shape.as_typed_shape() {
            TypedShape::Ball(ball) => Self::Rounded(Rounded::Ball(ball.radius)),
            TypedShape::Capsule(capsule) => Self::Rounded(Rounded::Capsule {
                segment: capsule.segment,
                radius: capsule.radius,
            }),
            TypedShape::Cuboid(cuboid) => Self::Cuboid(cuboid),
            _ => shape.as_support_map().map_or(Self::Other, Self::Support),
        }
    }

    /// How far the shape reaches out from what GJK runs on: a capsule's radius.
    fn margin(self) -> f32 {
        match self {
            Self::Rounded(Rounded::Capsule { radius, .. }) => radius,
            _ => 0.0,
        }
    }
}

/// The pairs with a closed form: balls and capsules with each other, and a ball with a
/// cuboid. `Some(None)` when the cores meet (no normal of their own); `None` for other
/// pairs.
fn closed_form(pos1: &Pose, core1: Core, pos2: &Pose, core2: Core) -> Option<Option<Separation>> {
    Some(match (core1, core2) {
        (Core::Rounded(Rounded::Ball(radius1)), Core::Rounded(Rounded::Ball(radius2))) => {
            Some(balls(pos1, radius1, pos2, radius2))
        }
        (Core::Rounded(rounded1), Core::Rounded(rounded2)) => {
            rounded_pair(pos1, rounded1, pos2, rounded2)
        }
        (Core::Rounded(Rounded::Ball(radius)), Core::Cuboid(cuboid)) => {
            ball_cuboid(pos1.translation, radius, pos2, cuboid)
        }
        (Core::Cuboid(cuboid), Core::Rounded(Rounded::Ball(radius))) => {
            ball_cuboid(pos2.translation, radius, pos1, cuboid).map(Separation::swapped)
        }
        _ => return None,
    })
}

/// A cuboid and a cuboid or a capsule, by the separating-axis test and its certificate
/// (see [`cuboid`]); `None` for other pairs, and where the certificate fails (GJK then).
fn cuboid_pair(
    pos1: &Pose,
    core1: Core,
    pos2: &Pose,
    core2: Core,
    max_distance: f32,
) -> Option<Measured> {
    // The cuboid's frame is the frame of the test; `swap` when it is the second's.
    let (frame, cuboid, other_pose, other, swap) = match (core1, core2) {
        (Core::Cuboid(cuboid), other) => (pos1, cuboid, pos2, other, false),
        (other, Core::Cuboid(cuboid)) => (pos2, cuboid, pos1, other, true),
        _ => return None,
    };
    let relative = frame.inv_mul(other_pose);
    let (oriented, margin) = match other {
        Core::Cuboid(box2) => (
            cuboid::Oriented {
                centre: relative.translation,
                axes: Mat3::from_quat(relative.rotation),
                half: box2.half_extents,
            },
            0.0,
        ),
        Core::Rounded(Rounded::Capsule { segment, radius }) => (
            cuboid::Oriented::segment(relative * segment.a, relative * segment.b),
            radius,
        ),
        _ => return None,
    };
    match cuboid::cuboid_and_box(cuboid.half_extents, &oriented, max_distance + margin) {
        cuboid::Sat::Beyond(gap) => Some(Measured::Beyond(
            (gap - margin - EXACT_TO).max(max_distance),
        )),
        cuboid::Sat::Undecided => None,
        cuboid::Sat::Certified(found) => {
            let separation = Separation {
                distance: found.distance - margin,
                normal: -(frame.rotation * found.normal),
                witness1: frame * found.point1,
                witness2: frame * (found.point2 - margin * found.normal),
            };
            let separation = if swap {
                separation.swapped()
            } else {
                separation
            };
            Some(Measured::exact(separation, max_distance))
        }
    }
}

/// Parry's GJK on the pair's cores, with the cuboids and segments by type rather than
/// behind `dyn`, so that their support functions inline; `Intersection` (the dispatcher)
/// for shapes that are not support maps, or for a ball with anything but a ball, a capsule
/// or a cuboid (parry's point projection is exact there, and cheaper).
fn gjk(pos12: &Pose, core1: Core, core2: Core, max_distance: f32) -> GJKResult {
    fn with<G1: SupportMap + ?Sized>(pos12: &Pose, g1: &G1, core2: Core, max: f32) -> GJKResult {
        match core2 {
            Core::Cuboid(g2) => run(pos12, g1, g2, max),
            Core::Rounded(Rounded::Capsule { segment, .. }) => run(pos12, g1, &segment, max),
            Core::Support(g2) => run(pos12, g1, g2, max),
            Core::Rounded(Rounded::Ball(_)) | Core::Other => GJKResult::Intersection,
        }
    }
    fn run<G1, G2>(pos12: &Pose, g1: &G1, g2: &G2, max: f32) -> GJKResult
    where
        G1: SupportMap + ?Sized,
        G2: SupportMap + ?Sized,
    {
        let simplex = &mut VoronoiSimplex::new();
        contact_support_map_support_map_with_params(pos12, g1, g2, max, simplex, None)
    }
    match core1 {
        Core::Cuboid(g1) => with(pos12, g1, core2, max_distance),
        Core::Rounded(Rounded::Capsule { segment, .. }) => {
            with(pos12, &segment, core2, max_distance)
        }
        Core::Support(g1) => with(pos12, g1, core2, max_distance),
        Core::Rounded(Rounded::Ball(_)) | Core::Other => GJKResult::Intersection,
    }
}

/// A ball and a cuboid, in closed form: the ball's centre clamped into the cuboid, in the
/// cuboid's frame. `None` when the centre is inside, where the clamp gives no normal.
/// The separation is the ball's (normal from the cuboid toward the ball).
fn ball_cuboid(centre: Vec3, radius: f32, pose: &Pose, cuboid: &Cuboid) -> Option<Separation> {
    let local = pose.rotation.inverse() * (centre - pose.translation);
    let half = cuboid.half_extents;
    let closest = local.clamp(-half, half);
    let between = local - closest;
    let length = between.length();
    (length > 0.0).then(|| {
        let normal = pose.rotation * (between / length);
        Separation {
            distance: length - radius,
            normal,
            witness1: centre - radius * normal,
            witness2: pose * closest,
        }
    })
}

impl Separation {
    /// The same separation seen from the other collider.
    fn swapped(self) -> Self {
        Self {
            distance: self.distance,
            normal: -self.normal,
            witness1: self.witness2,
            witness2: self.witness1,
        }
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

/// A ball or a capsule: a point or a segment (in the shape's frame) grown by a radius, whose
/// separation from another has a closed form.
#[derive(Clone, Copy, Debug)]
enum Rounded {
    Ball(f32),
    Capsule { segment: Segment, radius: f32 },
}

impl Rounded {
    /// The core's ends in the world, and the radius.
    fn in_world(self, pose: &Pose) -> (Vec3, Vec3, f32) {
        match self {
            Self::Ball(radius) => (pose.translation, pose.translation, radius),
            Self::Capsule { segment, radius } => (pose * segment.a, pose * segment.b, radius),
        }
    }
}

/// A capsule and a ball or a capsule, in closed form: the closest points of their cores
/// (segment–segment, or point–segment), each a radius out along the line between them.
/// `None` when the cores meet, where that line has no direction.
fn rounded_pair(pos1: &Pose, core1: Rounded, pos2: &Pose, core2: Rounded) -> Option<Separation> {
    let (a1, b1, radius1) = core1.in_world(pos1);
    let (a2, b2, radius2) = core2.in_world(pos2);
    let (core_point1, core_point2) = closest_on_segments((a1, b1), (a2, b2));
    let between = core_point1 - core_point2;
    let length = between.length();
    (length > 0.0).then(|| {
        let normal = between / length;
        Separation {
            distance: length - radius1 - radius2,
            normal,
            witness1: core_point1 - radius1 * normal,
            witness2: core_point2 + radius2 * normal,
        }
    })
}

/// The closest points of two segments (either may be a point): the closest of the four
/// endpoints' projections on the other segment and, unless the segments are parallel,
/// the clamped closest points of their lines (Ericson, *Real-Time Collision Detection*
/// §5.1.9). Every candidate is a pair of points on the segments, so the result never
/// reads shorter than the truth, and one candidate is exact in every case: an endpoint
/// when the closest points include one, the lines' otherwise. (parry's version takes
/// short segments within a few degrees of parallel as parallel and then reads up to 1 mm
/// long.)
fn closest_on_segments((a1, b1): (Vec3, Vec3), (a2, b2): (Vec3, Vec3)) -> (Vec3, Vec3) {
    let (d1, d2, r) = (b1 - a1, b2 - a2, a1 - a2);
    let (a, e) = (d1.length_squared(), d2.length_squared());
    let project = |p: Vec3, start: Vec3, d: Vec3, dd: f32| {
        if dd > 0.0 {
            start + ((p - start).dot(d) / dd).clamp(0.0, 1.0) * d
        } else {
            start
        }
    };
    let mut best = (a1, project(a1, a2, d2, e));
    let mut consider = |p1: Vec3, p2: Vec3| {
        if p1.distance_squared(p2) < best.0.distance_squared(best.1) {
            best = (p1, p2);
        }
    };
    consider(b1, project(b1, a2, d2, e));
    consider(project(a2, a1, d1, a), a2);
    consider(project(b2, a1, d1, a), b2);
    let (b, c, f) = (d1.dot(d2), d1.dot(r), d2.dot(r));
    let denom = a * e - b * b;
    // Positive only if neither segment is a point (a, e > 0).
    if denom > 0.0 {
        let s = ((b * f - c * e) / denom).clamp(0.0, 1.0);
        let t = (b * s + f) / e;
        let (s, t) = if t < 0.0 {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else if t > 1.0 {
            (((b - c) / a).clamp(0.0, 1.0), 1.0)
        } else {
            (s, t)
        };
        consider(a1 + s * d1, a2 + t * d2);
    }
    best
}

/// How far apart `first` and `second` are along the unit `axis` (pointing from `second`
/// toward `first`): `min a·axis - max b·axis`. A lower bound of their distance.
pub(crate) fn gap_along(axis: Vec3, first: &Collider, second: &Collider) -> f32 {
    -extent(first, -axis) - extent(second, axis)
}

/// `max x·direction` over the collider: exact for support maps (in closed form for balls,
/// cuboids and capsules), its bounding sphere's otherwise.
fn extent(collider: &Collider, direction: Vec3) -> f32 {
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

    fn random_pose(rng: &mut StdRng, spread: f32) -> Pose {
        let position = Vec3::from_array(std::array::from_fn(|_| rng.random_range(-spread..spread)));
        let axis = Vec3::from_array(std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let rotation = Quat::from_axis_angle(
            axis.try_normalize().unwrap_or(Vec3::Z),
            rng.random_range(0.0..6.3),
        );
        Pose::from_parts(position, rotation)
    }

    /// The closed-form extents of balls, cuboids and capsules are parry's support points.
    #[test]
    fn closed_form_extents_are_the_support_points() {
        let mut rng = StdRng::seed_from_u64(5);
        for _ in 0..20_000 {
            let collider = random_collider(&mut rng);
            let direction = Vec3::from_array(std::array::from_fn(|_| rng.random_range(-1.0..1.0)))
                .normalize_or_zero();
            let Some(support) = collider.shape().as_support_map() else {
                continue;
            };
            let reference = support
                .support_point(collider.position(), direction)
                .dot(direction);
            let ours = extent(&collider, direction);
            assert!((ours - reference).abs() < 1e-5, "{ours} vs {reference}");
        }
    }

    /// The distance from `p` to segment `a`–`b`, in f64.
    fn point_segment(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
        let d: [f64; 3] = std::array::from_fn(|i| b[i] - a[i]);
        let ap: [f64; 3] = std::array::from_fn(|i| p[i] - a[i]);
        let dd: f64 = d.iter().map(|x| x * x).sum();
        let t = if dd > 0.0 {
            (ap.iter().zip(&d).map(|(x, y)| x * y).sum::<f64>() / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (0..3)
            .map(|i| (ap[i] - t * d[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// An independent reference for the distance of two segments, in f64: the distance of a
    /// point sliding along the first to the second is convex in where it is, so a golden
    /// section search finds its minimum.
    fn segment_segment(a1: [f64; 3], b1: [f64; 3], a2: [f64; 3], b2: [f64; 3]) -> f64 {
        let along = |s: f64| {
            let p = std::array::from_fn(|i| a1[i] + s * (b1[i] - a1[i]));
            point_segment(p, a2, b2)
        };
        let ratio = (5f64.sqrt() - 1.0) / 2.0;
        let (mut low, mut high) = (0.0, 1.0);
        for _ in 0..90 {
            let (x1, x2) = (high - ratio * (high - low), low + ratio * (high - low));
            if along(x1) <= along(x2) {
                high = x2;
            } else {
                low = x1;
            }
        }
        along(0.5 * (low + high)).min(along(0.0)).min(along(1.0))
    }

    /// Capsule–capsule and capsule–ball pairs in closed form agree with an f64 reference
    /// to 1e-5 m on 10⁵ random pairs, and never read longer than it (beyond f32 rounding),
    /// which is the unsafe direction for a barrier.
    #[test]
    fn closed_form_capsule_pairs_match_an_f64_reference() {
        let mut rng = StdRng::seed_from_u64(8);
        let dispatcher = DefaultQueryDispatcher;
        let (mut measured, mut worst, mut longest) = (0, 0.0f64, f64::NEG_INFINITY);
        for n in 0..100_000 {
            let capsule = |rng: &mut StdRng, ball: bool| {
                let radius = rng.random_range(0.02..0.4);
                let shape = if ball {
                    SharedShape::ball(radius)
                } else {
                    SharedShape::capsule_y(rng.random_range(0.01..0.8), radius)
                };
                ColliderBuilder::new(shape)
                    .position(random_pose(rng, 1.0))
                    .build()
            };
            let first = capsule(&mut rng, n % 4 == 1);
            let second = capsule(&mut rng, n % 4 == 2);
            let mut axis = Vec3::ZERO;
            let Some(ours) = ObstacleModel::Exact
                .separation_from(&dispatcher, &first, &second, f32::MAX, &mut axis, true)
                .unwrap()
            else {
                panic!("a pair within any distance is measured");
            };
            let core = |collider: &Collider| {
                let pose = collider.position();
                let Core::Rounded(core) = Core::of(collider.shape()) else {
                    unreachable!("balls and capsules only");
                };
                let (a, b, radius) = match core {
                    Rounded::Ball(radius) => (Vec3::ZERO, Vec3::ZERO, radius),
                    Rounded::Capsule { segment, radius } => (segment.a, segment.b, radius),
                };
                let world = |p: Vec3| (pose * p).as_dvec3().to_array();
                (world(a), world(b), f64::from(radius))
            };
            let ((a1, b1, r1), (a2, b2, r2)) = (core(&first), core(&second));
            let truth = segment_segment(a1, b1, a2, b2) - r1 - r2;
            if truth <= 0.0 {
                continue;
            }
            measured += 1;
            let error = f64::from(ours.distance) - truth;
            worst = worst.max(error.abs());
            longest = longest.max(error);
            assert!(
                error.abs() < 1e-5,
                "{ours:?} vs {truth}: {a1:?} {b1:?} {a2:?} {b2:?}"
            );
            assert!(error < 2e-6, "reads long: {ours:?} vs {truth}");
            let gap = ours.witness1 - ours.witness2;
            assert!(
                (gap - ours.distance * ours.normal).length() < 1e-5,
                "{ours:?}"
            );
        }
        println!("{measured} pairs apart: worst error {worst:e} m, longest {longest:e} m");
        assert!(measured > 50_000, "{measured}");
    }

    /// Ball–cuboid pairs in closed form agree with an f64 reference (the centre clamped
    /// into the cuboid, in f64) to 1e-5 m on 10⁵ random pairs, and never read longer than
    /// it beyond f32 rounding.
    #[test]
    fn closed_form_ball_cuboid_matches_an_f64_reference() {
        let mut rng = StdRng::seed_from_u64(9);
        let dispatcher = DefaultQueryDispatcher;
        let (mut measured, mut worst, mut longest) = (0, 0.0f64, f64::NEG_INFINITY);
        for n in 0..100_000 {
            let half = Vec3::from_array(std::array::from_fn(|_| rng.random_range(0.02..0.6)));
            let radius = rng.random_range(0.02..0.4);
            let cuboid = ColliderBuilder::cuboid(half.x, half.y, half.z)
                .position(random_pose(&mut rng, 1.0))
                .build();
            let ball = ColliderBuilder::ball(radius)
                .position(random_pose(&mut rng, 1.0))
                .build();
            let (first, second) = if n % 2 == 0 {
                (&ball, &cuboid)
            } else {
                (&cuboid, &ball)
            };
            let mut axis = Vec3::ZERO;
            let ours = ObstacleModel::Exact
                .separation_from(&dispatcher, first, second, f32::MAX, &mut axis, true)
                .unwrap()
                .expect("a pair within any distance is measured");
            let pose = cuboid.position();
            let rotation = pose.rotation.as_dquat();
            let local = rotation.inverse()
                * (ball.position().translation.as_dvec3() - pose.translation.as_dvec3());
            let clamped = local.clamp(-half.as_dvec3(), half.as_dvec3());
            let truth = local.distance(clamped) - f64::from(radius);
            if truth <= 0.0 {
                continue;
            }
            measured += 1;
            let error = f64::from(ours.distance) - truth;
            worst = worst.max(error.abs());
            longest = longest.max(error);
            assert!(error.abs() < 1e-5, "{ours:?} vs {truth}");
            assert!(error < 2e-6, "reads long: {ours:?} vs {truth}");
            let gap = ours.witness1 - ours.witness2;
            assert!(
                (gap - ours.distance * ours.normal).length() < 1e-5,
                "{ours:?}"
            );
            let on_cuboid = if n % 2 == 0 {
                ours.witness2
            } else {
                ours.witness1
            };
            let off = cuboid.shape().distance_to_point(pose, on_cuboid, true);
            assert!(off < 1e-5, "{ours:?}");
        }
        println!("{measured} pairs apart: worst error {worst:e} m, longest {longest:e} m");
        assert!(measured > 50_000, "{measured}");
    }
}
