//! The pairs with a closed form: balls and capsules with each other (the closest points
//! of their cores, Ericson §5.1.9), and a ball with a cuboid (its centre clamped into it).

use glam::Vec3;
use rapier3d::math::Pose;
use rapier3d::parry::shape::{Cuboid, Segment};

use super::{Core, Separation};

/// The pairs with a closed form: balls and capsules with each other, and a ball with a
/// cuboid. `Some(None)` when the cores meet (no normal of their own); `None` for other
/// pairs.
pub(super) fn closed_form(
    pos1: &Pose,
    core1: Core,
    pos2: &Pose,
    core2: Core,
) -> Option<Option<Separation>> {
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
    pub(super) fn swapped(self) -> Self {
        Self {
            distance: self.distance,
            normal: -self.normal,
            witness1: self.witness2,
            witness2: self.witness1,
        }
    }
}

/// Two balls, in closed form (parry's `contact_ball_ball`, without the dispatch).
pub(super) fn balls(pos1: &Pose, radius1: f32, pos2: &Pose, radius2: f32) -> Separation {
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
pub(super) enum Rounded {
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
pub(super) fn closest_on_segments((a1, b1): (Vec3, Vec3), (a2, b2): (Vec3, Vec3)) -> (Vec3, Vec3) {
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
