//! A cuboid and a cuboid or a segment (a capsule's core), exactly and without GJK: the
//! separating-axis test gives a lower bound of the distance, pairs of points on the two
//! shapes give upper bounds, and the answer stands only when the two meet.
//!
//! - **Lower bounds.** The gap along any unit axis is a lower bound of the distance. The
//!   fifteen axes of the separating-axis test (three face normals each, nine edge
//!   crosses; Ericson, *Real-Time Collision Detection* §4.4.1) contain the direction of
//!   the closest points whenever a face or two edge interiors hold them.
//! - **Upper bounds.** The closest points of the features the best axis picks (its two
//!   support edges, or a face's support point projected back and forth), and otherwise
//!   every vertex of each shape clamped into the other: when no face or edge pair holds
//!   the closest points, a vertex does, and clamping a point into a box is exact.
//! - **The certificate.** The distance reported is the gap along the line of the closest
//!   points found, a lower bound, so it never reads longer than the truth; it stands only
//!   if those points are within [`CERTIFIED`] of it. Otherwise (or when the shapes touch)
//!   the caller falls back to GJK.

use glam::{Mat3, Vec3};
use rapier3d::math::Pose;

use super::closed::Rounded;
use super::closed::closest_on_segments;
use super::{Core, EXACT_TO, Measured, Separation};

/// How close the upper and lower bounds must be for the distance to stand, m.
const CERTIFIED: f32 = 1e-5;

/// Features whose points lie within this of each other along the normal, m, tie for the
/// closest (see [`tied`]).
const TIED: f32 = 1e-3;

/// Edge pairs closer to parallel than this (the sine of their angle) have no axis of their
/// own: the face axes and the vertices cover them.
const PARALLEL: f32 = 1e-4;

/// A box in the first cuboid's frame: a cuboid, or a segment (two zero half extents).
#[derive(Clone, Copy, Debug)]
pub(super) struct Oriented {
    pub centre: Vec3,
    /// Unit axes, right-handed (`x × y = z`).
    pub axes: Mat3,
    pub half: Vec3,
}

impl Oriented {
    /// A segment from `a` to `b`, as a box along its local `y`.
    pub fn segment(a: Vec3, b: Vec3) -> Self {
        let along = b - a;
        let length = along.length();
        let y = if length > 0.0 {
            along / length
        } else {
            Vec3::Y
        };
        let (x, _) = y.any_orthonormal_pair();
        Self {
            centre: 0.5 * (a + b),
            axes: Mat3::from_cols(x, y, x.cross(y)),
            half: Vec3::new(0.0, 0.5 * length, 0.0),
        }
    }

    /// The point of the box nearest `p`.
    fn clamp(&self, p: Vec3) -> Vec3 {
        let local = self.axes.transpose() * (p - self.centre);
        self.centre + self.axes * local.clamp(-self.half, self.half)
    }

    /// A point of the box farthest along `direction`.
    fn support(&self, direction: Vec3) -> Vec3 {
        let local = self.axes.transpose() * direction;
        self.centre + self.axes * Vec3::select(local.cmplt(Vec3::ZERO), -self.half, self.half)
    }

    /// Half the box's extent along the unit `direction`.
    fn radius(&self, direction: Vec3) -> f32 {
        (self.axes.transpose() * direction).abs().dot(self.half)
    }

    /// Vertex `k` (of 8; a segment repeats its two ends).
    fn vertex(&self, k: usize) -> Vec3 {
        let sign = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
        let corner = Vec3::new(sign(1), sign(2), sign(4)) * self.half;
        self.centre + self.axes * corner
    }
}

/// What [`cuboid_and_box`] found: the distance, the unit normal from the first cuboid
/// toward the other, and the closest points, all in the first cuboid's frame.
#[derive(Clone, Copy, Debug)]
pub(super) struct Certified {
    pub distance: f32,
    pub normal: Vec3,
    pub point1: Vec3,
    pub point2: Vec3,
}

/// The outcome of [`cuboid_and_box`].
#[derive(Clone, Copy, Debug)]
pub(super) enum Sat {
    /// Farther apart than asked: a lower bound of the distance.
    Beyond(f32),
    Certified(Certified),
    /// Touching, or the bounds did not meet: ask GJK.
    Undecided,
}

/// The cuboid of half extents `half1` at the origin of its frame, and `other` in that
/// frame. Pairs farther apart than `max_distance` get only a lower bound.
pub(super) fn cuboid_and_box(half1: Vec3, other: &Oriented, max_distance: f32) -> Sat {
    let a = half1;
    let (b, t) = (other.half, other.centre);
    // r(i, j): component i of the other box's axis j (the rotation into this frame).
    let columns = other.axes.to_cols_array_2d();
    let r = |i: usize, j: usize| columns[j][i];
    let abs = |i: usize, j: usize| r(i, j).abs();
    let (mut gap, mut axis) = (f32::NEG_INFINITY, Axis::Face1(0));
    let mut consider = |g: f32, candidate: Axis| {
        if g > gap {
            (gap, axis) = (g, candidate);
        }
    };
    for i in 0..3 {
        let rb = b.x * abs(i, 0) + b.y * abs(i, 1) + b.z * abs(i, 2);
        consider(t[i].abs() - a[i] - rb, Axis::Face1(i));
    }
    for j in 0..3 {
        let c = t.x * r(0, j) + t.y * r(1, j) + t.z * r(2, j);
        let ra = a.x * abs(0, j) + a.y * abs(1, j) + a.z * abs(2, j);
        consider(c.abs() - ra - b[j], Axis::Face2(j));
    }
    for i in 0..3 {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        for j in 0..3 {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            // |e_i × u_j| from its two components, not as √(1 - r(i, j)²), which loses
            // its digits for nearly parallel edges.
            let length = (r(i1, j) * r(i1, j) + r(i2, j) * r(i2, j)).sqrt();
            if length < PARALLEL {
                continue;
            }
            // The axis e_i × u_j, in the classic tabulated form.
            let c = t[i2] * r(i1, j) - t[i1] * r(i2, j);
            let ra = a[i1] * abs(i2, j) + a[i2] * abs(i1, j);
            let rb = b[j1] * abs(i, j2) + b[j2] * abs(i, j1);
            consider((c.abs() - ra - rb) / length, Axis::Edge(i, j));
        }
    }
    if gap > max_distance {
        return Sat::Beyond(gap);
    }
    if gap <= 0.0 {
        return Sat::Undecided;
    }
    let normal = axis.direction(other, t);
    let cuboid = Oriented {
        centre: Vec3::ZERO,
        axes: Mat3::IDENTITY,
        half: a,
    };
    let (mut point1, mut point2) = axis.witnesses(&cuboid, other, normal);
    if point1.distance(point2) - gap > CERTIFIED {
        let (vertex1, vertex2) = closest_vertices(&cuboid, other);
        if vertex1.distance_squared(vertex2) < point1.distance_squared(point2) {
            (point1, point2) = (vertex1, vertex2);
        }
    }
    // The gap along the line of the closest points found is a lower bound too: with the
    // points, it certifies the distance, and the normal is the line between them.
    let between = point2 - point1;
    let upper = between.length();
    if upper <= 0.0 {
        return Sat::Undecided;
    }
    let normal = between / upper;
    let distance = normal.dot(t) - cuboid.radius(normal) - other.radius(normal);
    if upper - distance > CERTIFIED || tied(&cuboid, other, normal) {
        return Sat::Undecided;
    }
    Sat::Certified(Certified {
        distance,
        normal,
        point1,
        point2,
    })
}

/// A separating-axis candidate.
#[derive(Clone, Copy, Debug)]
enum Axis {
    /// The first cuboid's face normal `i`.
    Face1(usize),
    /// The other box's face normal `j`.
    Face2(usize),
    /// The cross of the first's edge `i` and the other's edge `j`.
    Edge(usize, usize),
}

impl Axis {
    /// The unit axis, pointing from the first cuboid toward the other's centre `t`.
    fn direction(self, other: &Oriented, t: Vec3) -> Vec3 {
        let axis = match self {
            Self::Face1(i) => Vec3::AXES[i],
            Self::Face2(j) => other.axes.col(j),
            Self::Edge(i, j) => Vec3::AXES[i].cross(other.axes.col(j)).normalize(),
        };
        if axis.dot(t) < 0.0 { -axis } else { axis }
    }

    /// Closest points of the features this axis picks: its two support edges, or the
    /// support point of the box across from a face, projected onto the face's box and
    /// back (twice, which settles two parallel faces).
    fn witnesses(self, cuboid: &Oriented, other: &Oriented, normal: Vec3) -> (Vec3, Vec3) {
        match self {
            Self::Face1(_) => {
                let point2 = other.support(-normal);
                let point1 = cuboid.clamp(point2);
                let point2 = other.clamp(point1);
                (cuboid.clamp(point2), point2)
            }
            Self::Face2(_) => {
                let point1 = cuboid.support(normal);
                let point2 = other.clamp(point1);
                let point1 = cuboid.clamp(point2);
                (point1, other.clamp(point1))
            }
            Self::Edge(i, j) => {
                let edge = |shape: &Oriented, k: usize, towards: Vec3| {
                    let support = shape.support(towards);
                    let along = shape.axes.col(k);
                    let middle = support - along * along.dot(support - shape.centre);
                    let half = shape.half[k] * along;
                    (middle - half, middle + half)
                };
                closest_on_segments(edge(cuboid, i, normal), edge(other, j, -normal))
            }
        }
    }
}

/// Whether the closest points are not unique, to within [`TIED`]: both shapes present a
/// feature spread across the normal in a shared direction (a face and a face or an edge,
/// or two parallel edges). The exact witnesses would then sit at a corner of the patch
/// where the shapes nearly touch, and jump to the opposite corner as the faces pass
/// through parallel, so that the barrier's torque flips sign; GJK's witnesses, within its
/// tolerance, sit inside the patch. (With the exact ones, 3 of trapbench's first 20
/// `tight` scenes touched.)
fn tied(cuboid: &Oriented, other: &Oriented, normal: Vec3) -> bool {
    let spread = |shape: &Oriented| {
        [0, 1, 2].map(|k| {
            let extent = 2.0 * shape.half[k];
            extent > 0.0 && extent * shape.axes.col(k).dot(normal).abs() < TIED
        })
    };
    let (spread1, spread2) = (spread(cuboid), spread(other));
    let count = |spread: [bool; 3]| spread.iter().filter(|&&s| s).count();
    match (count(spread1), count(spread2)) {
        (0, _) | (_, 0) => false,
        (1, 1) => {
            let along = |spread: [bool; 3]| spread.iter().position(|&s| s).unwrap_or(0);
            let (i, j) = (along(spread1), along(spread2));
            let shorter = (2.0 * cuboid.half[i]).min(2.0 * other.half[j]);
            shorter * cuboid.axes.col(i).cross(other.axes.col(j)).length() < TIED
        }
        _ => true,
    }
}

/// The closest of each box's vertices clamped into the other: exact whenever a vertex is
/// one of the closest points.
fn closest_vertices(cuboid: &Oriented, other: &Oriented) -> (Vec3, Vec3) {
    let mut best = (Vec3::ZERO, Vec3::splat(f32::INFINITY));
    let mut consider = |point1: Vec3, point2: Vec3| {
        if point1.distance_squared(point2) < best.0.distance_squared(best.1) {
            best = (point1, point2);
        }
    };
    for k in 0..8 {
        let vertex = cuboid.vertex(k);
        consider(vertex, other.clamp(vertex));
        let vertex = other.vertex(k);
        consider(cuboid.clamp(vertex), vertex);
    }
    best
}

/// A cuboid and a cuboid or a capsule, by the separating-axis test and its certificate
/// (see [`cuboid`]); `None` for other pairs, and where the certificate fails (GJK then).
pub(super) fn cuboid_pair(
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
            Oriented {
                centre: relative.translation,
                axes: Mat3::from_quat(relative.rotation),
                half: box2.half_extents,
            },
            0.0,
        ),
        Core::Rounded(Rounded::Capsule { segment, radius }) => (
            Oriented::segment(relative * segment.a, relative * segment.b),
            radius,
        ),
        _ => return None,
    };
    match cuboid_and_box(cuboid.half_extents, &oriented, max_distance + margin) {
        Sat::Beyond(gap) => Some(Measured::Beyond(
            (gap - margin - EXACT_TO).max(max_distance),
        )),
        Sat::Undecided => None,
        Sat::Certified(found) => {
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
            Some(Measured::from_exact(separation, max_distance))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec3, Quat};
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// A box in f64, for the reference.
    struct Box64 {
        centre: DVec3,
        axes: [DVec3; 3],
        half: DVec3,
    }

    impl Box64 {
        fn of(shape: &Oriented) -> Self {
            Self {
                centre: shape.centre.as_dvec3(),
                axes: [0, 1, 2].map(|k| shape.axes.col(k).as_dvec3()),
                half: shape.half.as_dvec3(),
            }
        }

        fn clamp(&self, p: DVec3) -> DVec3 {
            let d = p - self.centre;
            self.centre
                + (0..3)
                    .map(|k| d.dot(self.axes[k]).clamp(-self.half[k], self.half[k]) * self.axes[k])
                    .sum::<DVec3>()
        }

        fn corner(&self, signs: [f64; 3]) -> DVec3 {
            self.centre
                + (0..3)
                    .map(|k| signs[k] * self.half[k] * self.axes[k])
                    .sum::<DVec3>()
        }

        fn vertices(&self) -> Vec<DVec3> {
            (0..8)
                .map(|v| self.corner([0, 1, 2].map(|k| if v >> k & 1 == 0 { -1.0 } else { 1.0 })))
                .collect()
        }

        /// The 12 edges: along each axis, at each sign of the other two.
        fn edges(&self) -> Vec<(DVec3, DVec3)> {
            let mut edges = Vec::new();
            for k in 0..3 {
                for v in 0..4 {
                    let mut signs = [0.0; 3];
                    let (k1, k2) = ((k + 1) % 3, (k + 2) % 3);
                    signs[k1] = if v & 1 == 0 { -1.0 } else { 1.0 };
                    signs[k2] = if v & 2 == 0 { -1.0 } else { 1.0 };
                    let (mut from, mut to) = (signs, signs);
                    (from[k], to[k]) = (-1.0, 1.0);
                    edges.push((self.corner(from), self.corner(to)));
                }
            }
            edges
        }
    }

    /// The distance of two segments in f64, from their optimality conditions: the closest
    /// points are an end projected on the other segment, or the interior critical point.
    fn segments(a1: DVec3, b1: DVec3, a2: DVec3, b2: DVec3) -> f64 {
        let on = |p: DVec3, a: DVec3, b: DVec3| {
            let d = b - a;
            let t = if d.length_squared() > 0.0 {
                ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            p.distance(a + t * d)
        };
        let mut best = on(a1, a2, b2)
            .min(on(b1, a2, b2))
            .min(on(a2, a1, b1))
            .min(on(b2, a1, b1));
        let (d1, d2, r) = (b1 - a1, b2 - a2, a1 - a2);
        let (a, b, e, c, f) = (d1.dot(d1), d1.dot(d2), d2.dot(d2), d1.dot(r), d2.dot(r));
        let denom = a * e - b * b;
        if denom > 1e-18 * a * e && denom > 0.0 {
            let (s, t) = ((b * f - c * e) / denom, (a * f - b * c) / denom);
            if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
                best = best.min((a1 + s * d1).distance(a2 + t * d2));
            }
        }
        best
    }

    /// The reference distance of two boxes that do not overlap, by brute force over their
    /// features: every vertex clamped into the other box, every pair of edges.
    fn reference(first: &Box64, second: &Box64) -> f64 {
        let mut best = f64::INFINITY;
        for v in first.vertices() {
            best = best.min(v.distance(second.clamp(v)));
        }
        for v in second.vertices() {
            best = best.min(v.distance(first.clamp(v)));
        }
        for (a1, b1) in first.edges() {
            for (a2, b2) in second.edges() {
                best = best.min(segments(a1, b1, a2, b2));
            }
        }
        best
    }

    /// Whether two boxes are apart: some face normal or edge cross separates them, in f64.
    fn apart_in_f64(first: &Box64, second: &Box64) -> bool {
        let radius = |shape: &Box64, l: DVec3| {
            (0..3)
                .map(|k| shape.half[k] * shape.axes[k].dot(l).abs())
                .sum::<f64>()
        };
        let mut axes: Vec<DVec3> = first.axes.iter().chain(&second.axes).copied().collect();
        for u in first.axes {
            for v in second.axes {
                axes.push(u.cross(v));
            }
        }
        axes.into_iter().filter(|l| l.length() > 1e-9).any(|l| {
            let l = l.normalize();
            (second.centre - first.centre).dot(l).abs() - radius(first, l) - radius(second, l) > 0.0
        })
    }

    /// A rotation: any (regime 0), within 5° of the identity (1: nearly parallel faces), or
    /// the identity (2: parallel faces, as in axis-aligned scenes).
    fn rotation(rng: &mut StdRng, regime: usize) -> Quat {
        let axis = Vec3::from_array(std::array::from_fn(|_| rng.random_range(-1.0..1.0)))
            .try_normalize()
            .unwrap_or(Vec3::Z);
        match regime {
            0 => Quat::from_axis_angle(axis, rng.random_range(0.0..6.3)),
            1 => Quat::from_axis_angle(axis, rng.random_range(-5f32..5.0).to_radians()),
            _ => Quat::IDENTITY,
        }
    }

    /// Against the f64 reference on 10⁵ random cuboid–cuboid and cuboid–segment pairs in
    /// three regimes: a certified distance agrees to 1e-5 m and never reads longer (beyond
    /// f32 rounding); a lower bound is one; and GJK is asked about few clearly apart pairs.
    #[test]
    fn certified_distances_match_an_f64_reference() {
        let mut rng = StdRng::seed_from_u64(12);
        let (mut certified, mut worst) = (0, 0.0f64);
        // By regime: clearly apart pairs, and those left to GJK.
        let (mut apart, mut undecided) = ([0; 3], [0; 3]);
        for n in 0..100_000 {
            let regime = n % 3;
            let half1 = Vec3::from_array(std::array::from_fn(|_| rng.random_range(0.02..0.6)));
            let centre = Vec3::from_array(std::array::from_fn(|_| rng.random_range(-1.2..1.2)));
            let other = if n % 2 == 0 {
                let half = Vec3::from_array(std::array::from_fn(|_| rng.random_range(0.02..0.6)));
                Oriented {
                    centre,
                    axes: Mat3::from_quat(rotation(&mut rng, regime)),
                    half,
                }
            } else {
                let along = rotation(&mut rng, regime) * Vec3::Y * rng.random_range(0.01..0.8);
                Oriented::segment(centre - along, centre + along)
            };
            let cuboid = Oriented {
                centre: Vec3::ZERO,
                axes: Mat3::IDENTITY,
                half: half1,
            };
            let (first, second) = (Box64::of(&cuboid), Box64::of(&other));
            let truth = reference(&first, &second);
            // The brute force holds only for boxes apart.
            let overlapping = !apart_in_f64(&first, &second);
            let max_distance = if n % 5 == 0 { 0.3 } else { f32::MAX };
            match cuboid_and_box(half1, &other, max_distance) {
                Sat::Beyond(bound) => {
                    assert!(
                        f64::from(bound) <= truth + 2e-6,
                        "{bound} vs {truth}: {half1:?} {other:?} regime {regime}"
                    );
                    assert!(bound > max_distance);
                }
                Sat::Certified(found) => {
                    assert!(!overlapping, "{found:?} for overlapping boxes");
                    certified += 1;
                    let error = f64::from(found.distance) - truth;
                    worst = worst.max(error.abs());
                    assert!(error.abs() < 1e-5, "{found:?} vs {truth}, {other:?}");
                    assert!(error < 2e-6, "reads long: {found:?} vs {truth}");
                    let on1 = cuboid.clamp(found.point1).distance(found.point1);
                    let on2 = other.clamp(found.point2).distance(found.point2);
                    assert!(on1 < 1e-5 && on2 < 1e-5, "{found:?}");
                }
                Sat::Undecided => {
                    undecided[regime] += usize::from(truth > 0.01 && !overlapping);
                }
            }
            apart[regime] += usize::from(truth > 0.01 && !overlapping);
        }
        println!(
            "{certified} certified (worst error {worst:e} m); clearly apart pairs left to GJK, by regime: {undecided:?} of {apart:?}"
        );
        assert!(certified > 50_000, "{certified}");
        // Parallel faces tie (see `tied`); pairs in general position seldom do.
        assert!(undecided[0] * 100 < apart[0], "{undecided:?} of {apart:?}");
    }
}
