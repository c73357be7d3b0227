//! A body's own influence distance (`BodySettings::influence`): its pairs are listed and
//! pushed out to it, with the barrier's closed-form push; a guided pair takes the larger of
//! its two, so both bodies feel one potential; a bad value is refused by name.

use glam::{Quat, Vec3};
use hyperguide_field::Goal;
use hyperguide_rapier::{BodySettings, Guidance, GuidanceError};
use rapier3d::prelude::{ColliderBuilder, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle};

/// Balls of radius 0.25 m at rest at `at`, each holding its own place as its goal, with
/// these influence distances (`None`: a fixed ball); the guidance's `d0` is 0.5 m.
fn scene(at: &[(Vec3, Option<Option<f32>>)]) -> (PhysicsWorld, Guidance, Vec<RigidBodyHandle>) {
    let mut world = PhysicsWorld::new();
    world.gravity = Vec3::ZERO;
    let config = hyperguide_testing::small_scene_config();
    let mut guidance = Guidance::new(config).unwrap();
    let handles = at
        .iter()
        .map(|&(position, guided)| {
            let body = match guided {
                Some(_) => RigidBodyBuilder::dynamic(),
                None => RigidBodyBuilder::fixed(),
            };
            let (handle, _) = world.insert(
                body.translation(position),
                ColliderBuilder::ball(0.25).density(1000.0),
            );
            if let Some(influence) = guided {
                let settings = BodySettings {
                    influence,
                    ..config.default_settings
                };
                let goal = Goal::at(position, Quat::IDENTITY);
                guidance
                    .register_with(&world.bodies, handle, goal, settings)
                    .unwrap();
            }
            handle
        })
        .collect();
    (world, guidance, handles)
}

/// 0.8 m from a fixed ball, beyond the guidance's `d0` = 0.5 m: nothing pushes a body of the
/// default influence; one of 1.2 m gets the barrier's push at 0.8 m for `d0` = 1.2 m,
/// exactly, and the pair's `φ` in `W`.
#[test]
fn a_body_is_pushed_out_to_its_own_influence() {
    let gap = 0.8;
    let obstacle = (Vec3::new(0.5 + gap, 0.0, 0.0), None);
    let (mut world, mut guidance, _) = scene(&[(Vec3::ZERO, Some(None)), obstacle]);
    let report = guidance.step_world(&mut world).clone();
    assert_eq!(report.bodies[0].commanded_accel, Vec3::ZERO);
    let (mut world, mut guidance, _) = scene(&[(Vec3::ZERO, Some(Some(1.2))), obstacle]);
    let report = guidance.step_world(&mut world).clone();
    let barrier = guidance.config().barrier.with_influence(1.2);
    let expected = barrier.pair_force(gap, -Vec3::X);
    let got = report.bodies[0].commanded_accel;
    eprintln!("pushed at {got}, the barrier's closed form {expected}");
    assert!(expected.x < 0.0);
    assert!(
        (got - expected).length() <= 1e-3 * expected.length(),
        "{got} against {expected}"
    );
    assert!(
        (report.w as f32 - barrier.value(gap)).abs() <= 1e-3 * barrier.value(gap),
        "W = {} against φ = {}",
        report.w as f32,
        barrier.value(gap)
    );
}

/// Two guided balls 0.8 m apart, one of influence 1.2 m and one of the default: the pair
/// takes 1.2 m, and both are pushed, equally and oppositely, whichever is registered first.
#[test]
fn a_pair_takes_the_larger_influence() {
    for wide_first in [true, false] {
        let influences = if wide_first {
            [Some(1.2), None]
        } else {
            [None, Some(1.2)]
        };
        let (mut world, mut guidance, _) = scene(&[
            (Vec3::ZERO, Some(influences[0])),
            (Vec3::new(1.3, 0.0, 0.0), Some(influences[1])),
        ]);
        let report = guidance.step_world(&mut world).clone();
        let (a, b) = (
            report.bodies[0].commanded_accel,
            report.bodies[1].commanded_accel,
        );
        eprintln!("{influences:?}: pushed at {a} and {b}");
        assert!(a.x < 0.0 && b.x > 0.0, "{influences:?}: {a} {b}");
        assert!(
            (a + b).length() <= 1e-4 * a.length(),
            "{influences:?}: {a} {b}"
        );
    }
}

#[test]
fn a_bad_influence_is_refused_by_name() {
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let mut world = PhysicsWorld::new();
        let (ball, _) = world.insert(RigidBodyBuilder::dynamic(), ColliderBuilder::ball(0.25));
        let mut guidance = Guidance::new(hyperguide_testing::small_scene_config()).unwrap();
        let settings = BodySettings {
            influence: Some(bad),
            ..BodySettings::default()
        };
        let error = guidance
            .register_with(
                &world.bodies,
                ball,
                Goal::at(Vec3::ZERO, Quat::IDENTITY),
                settings,
            )
            .unwrap_err();
        assert!(
            matches!(error, GuidanceError::Parameter { .. })
                && error.to_string().contains("influence"),
            "{bad}: {error}"
        );
    }
}
