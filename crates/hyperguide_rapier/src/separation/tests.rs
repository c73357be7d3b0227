//! Every path of the exact model against parry's queries and f64 references.

use super::bounds::extent;
use super::closed::Rounded;
use super::gjk::by_dispatcher;
use super::*;
use glam::Quat;
use rand::{Rng, SeedableRng, rngs::StdRng};
use rapier3d::geometry::{ColliderBuilder, SharedShape};
use rapier3d::math::Pose;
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
        let reference = by_dispatcher(&dispatcher, &first, &second, max_distance).unwrap();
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
                let on_first = first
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
