//! Helpers shared by the integration tests: independent contact checks on a rapier world.

use rapier3d::parry::query;
use rapier3d::prelude::{ColliderHandle, PhysicsWorld};

/// The smallest exact parry distance over *every* pair of colliders on different bodies
/// (not only the pairs the guidance looked at), with the pair.
pub fn min_distance_over_all_pairs(
    world: &PhysicsWorld,
) -> (f32, Option<(ColliderHandle, ColliderHandle)>) {
    let colliders: Vec<_> = world.colliders.iter().collect();
    let mut best = (f32::INFINITY, None);
    for (a, (h1, c1)) in colliders.iter().enumerate() {
        for (h2, c2) in &colliders[a + 1..] {
            if c1.parent().is_some() && c1.parent() == c2.parent() {
                continue;
            }
            let d = query::distance(c1.position(), c1.shape(), c2.position(), c2.shape())
                .expect("test shapes are all supported by parry");
            if d < best.0 {
                best = (d, Some((*h1, *h2)));
            }
        }
    }
    best
}

/// How many of rapier's narrow-phase pairs have an active contact.
pub fn active_contacts(world: &PhysicsWorld) -> usize {
    world
        .narrow_phase
        .contact_pairs()
        .filter(|p| p.has_any_active_contact())
        .count()
}

/// The smallest exact distance over every pair of colliders on different bodies whose
/// AABBs come within `margin` of each other; pairs farther apart cannot touch, so the
/// result is `min(margin, true minimum)` and is positive exactly when nothing touches.
pub fn min_distance_near_pairs(world: &PhysicsWorld, margin: f32) -> f32 {
    use rapier3d::parry::bounding_volume::BoundingVolume;
    let colliders: Vec<_> = world
        .colliders
        .iter()
        .map(|(_, c)| (c, c.compute_aabb()))
        .collect();
    let mut best = margin;
    for (a, (c1, aabb1)) in colliders.iter().enumerate() {
        for (c2, aabb2) in &colliders[a + 1..] {
            if (c1.parent().is_some() && c1.parent() == c2.parent())
                || !aabb1.loosened(margin).intersects(aabb2)
            {
                continue;
            }
            let d = query::distance(c1.position(), c1.shape(), c2.position(), c2.shape())
                .expect("test shapes are all supported by parry");
            best = best.min(d);
        }
    }
    best
}

/// The small-scene guidance settings the adapter and plugin tests share: 0.5 m/s² at most,
/// coasting at 0.5 m/s, critically damped; a FIRAS barrier within 0.5 m.
pub fn small_scene_config() -> hyperguide::rapier::GuidanceConfig {
    use hyperguide::field::{Barrier, Tuning};
    use hyperguide::rapier::{BodySettings, GuidanceConfig};
    let gains = Tuning {
        max_accel: 0.5,
        coast_speed: 0.5,
        smoothing_length: 2.0,
        ..Tuning::default()
    }
    .gains_without_overshoot()
    .expect("a critically damped tuning");
    GuidanceConfig {
        barrier: Barrier::Firas {
            strength: 0.01,
            influence: 0.5,
        },
        default_settings: BodySettings {
            gains,
            ..BodySettings::default()
        },
        ..GuidanceConfig::default()
    }
}

/// A rapier world without gravity.
pub fn free_space() -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = glam::Vec3::ZERO;
    world
}

/// A static goal at `(x, y, z)` with the identity attitude.
pub fn goal(x: f32, y: f32, z: f32) -> hyperguide::field::Goal {
    hyperguide::field::Goal::at(glam::Vec3::new(x, y, z), glam::Quat::IDENTITY)
}
