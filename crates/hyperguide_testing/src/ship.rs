//! The docking ship the docking tests and the docking example fly: a 0.6 × 0.4 × 0.4 m,
//! 10 kg box whose docking face is its +x face, with gains for a gentle approach.

use glam::Vec3;
use hyperguide_field::Tuning;

/// The ship's half extents, m.
pub const HALF_EXTENTS: Vec3 = Vec3::new(0.3, 0.2, 0.2);

/// The ship's mass, kg.
pub const MASS: f32 = 10.0;

/// How far from each face's centre the faces may touch, m: half the diagonal of the ship's
/// 0.4 m square face, and a little.
pub const FACE_RADIUS: f32 = 0.3;

/// The ship's gains: 0.2 m/s² and 0.3 m/s, turning at 0.2 rad/s² and 0.2 rad/s, with its
/// specific inertia as the attitude reference.
pub const TUNING: Tuning = Tuning {
    max_accel: 0.2,
    coast_speed: 0.3,
    smoothing_length: 2.0,
    max_angular_accel: 0.2,
    coast_angular_speed: 0.2,
    reference_specific_inertia: Some(0.043),
};
