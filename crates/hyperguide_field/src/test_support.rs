//! Helpers shared by the unit tests: random samples and central differences.

use glam::{Quat, Vec3};
use rand::{Rng, rngs::StdRng};

/// A vector with components uniform in `[-scale, scale]`.
pub fn random_vec(rng: &mut StdRng, scale: f32) -> Vec3 {
    Vec3::new(
        rng.random_range(-scale..=scale),
        rng.random_range(-scale..=scale),
        rng.random_range(-scale..=scale),
    )
}

/// A uniformly random unit quaternion (Shoemake's method).
pub fn random_rotation(rng: &mut StdRng) -> Quat {
    let (u1, u2, u3): (f32, f32, f32) = (rng.random(), rng.random(), rng.random());
    let tau = std::f32::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    Quat::from_xyzw(
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    )
}

/// The gradient of `f` at `x` by central differences with step `h`, evaluated in f64-like
/// care: each component is `(f(x + h eᵢ) - f(x - h eᵢ)) / 2h`.
pub fn central_difference_gradient(f: impl Fn(Vec3) -> f32, x: Vec3, h: f32) -> Vec3 {
    let mut g = Vec3::ZERO;
    for i in 0..3 {
        let mut step = Vec3::ZERO;
        step[i] = h;
        g[i] = (f(x + step) - f(x - step)) / (2.0 * h);
    }
    g
}

/// The gradient of `f` with respect to a small world-frame rotation `δ` applied as
/// `exp(δ) ⊗ q`, by central differences with step `h` radians.
pub fn central_difference_rotation_gradient(f: impl Fn(Quat) -> f32, q: Quat, h: f32) -> Vec3 {
    central_difference_gradient(|delta| f(Quat::from_scaled_axis(delta) * q), Vec3::ZERO, h)
}

/// The rounding error of an f32 central difference of a function of size `value` with step
/// `h`: a few ulps of `value`, divided by `2h`.
pub fn rounding_tolerance(value: f32, h: f32) -> f32 {
    4.0 * f32::EPSILON * value.abs() / h
}
