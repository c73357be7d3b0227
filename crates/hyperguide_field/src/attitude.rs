//! The error-quaternion attitude potential (SPEC §3; the paper's Eqs. 10–15-b).

use glam::{Quat, Vec3};

/// The error quaternion `q_e = q ⊗ q_G⁻¹`, in the world frame.
///
/// Both inputs are expected to be unit quaternions; the result is then a unit quaternion
/// whose rotation takes the goal attitude onto the current one.
#[must_use]
pub fn error_quaternion(rotation: Quat, goal: Quat) -> Quat {
    rotation * goal.conjugate()
}

/// The error angle `θ ∈ [0, π]` of an error quaternion, taking the short way round
/// (so `q_e` and `-q_e` give the same angle).
#[must_use]
pub fn error_angle(error: Quat) -> f32 {
    // 2 atan2(|v|, |w|), from one `atan` of a ratio in [0, 1]: the guidance evaluates this
    // for every body every step, and libm's `atan2f` costs several times `atanf`.
    let (sine, cosine) = (error.xyz().length(), error.w.abs());
    let half = if sine <= cosine {
        if cosine == 0.0 {
            0.0
        } else {
            (sine / cosine).atan()
        }
    } else {
        std::f32::consts::FRAC_PI_2 - (cosine / sine).atan()
    };
    2.0 * half
}

/// `Ω = ω - R(q_e) ω_G`: the body's angular velocity relative to a goal frame turning at
/// `ω_G` (world frame), as `q_e` sees it: `q̇_e = ½ Ω ⊗ q_e` (SPEC §12). For a goal that
/// does not turn it is `ω`.
#[must_use]
pub fn relative_angular_velocity(angular_velocity: Vec3, error: Quat, goal_rate: Vec3) -> Vec3 {
    angular_velocity - error * goal_rate
}

/// `V_rot = λq |q̄_e|² = λq sin²(θ/2)`, for the gain `λq`.
///
/// Invariant under `q_e → -q_e`, bounded by `λq`, and smooth everywhere.
#[must_use]
pub fn attitude_potential(gain: f32, error: Quat) -> f32 {
    gain * error.xyz().length_squared()
}

/// The gradient of [`attitude_potential`] with respect to a small world-frame rotation of
/// the body, `λq q4 q̄_e`: the restoring term of the corrected Eq. 15-b.
///
/// Its magnitude is `½ λq sin θ` about the error axis. It does not change when
/// `q_e → -q_e`, so the law always turns the short way, and it is exactly zero at `θ = π`
/// (an unstable equilibrium) instead of undefined.
#[must_use]
pub fn attitude_gradient(gain: f32, error: Quat) -> Vec3 {
    gain * error.w * error.xyz()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{
        central_difference_rotation_gradient, random_rotation, rounding_tolerance,
    };
    use rand::{SeedableRng, rngs::StdRng};

    /// `λq q4 q̄_e` against central differences of `V_rot` over small world-frame rotations,
    /// at 1,000 random attitude pairs. Step 1e-2 rad; tolerance 1e-3 λq plus f32 rounding.
    #[test]
    fn gradient_matches_central_differences_over_small_rotations() {
        let mut rng = StdRng::seed_from_u64(3);
        let gain = 0.7;
        for _ in 0..1000 {
            let (q, goal) = (random_rotation(&mut rng), random_rotation(&mut rng));
            let analytic = attitude_gradient(gain, error_quaternion(q, goal));
            let h = 1e-2;
            let numeric = central_difference_rotation_gradient(
                |q| attitude_potential(gain, error_quaternion(q, goal)),
                q,
                h,
            );
            let tolerance = 1e-3 * gain + rounding_tolerance(gain, h);
            assert!(
                (analytic - numeric).length() <= tolerance,
                "analytic {analytic}, numeric {numeric}"
            );
        }
    }

    /// `q̇_e = ½ Ω ⊗ q_e`: one small step of body and goal moves `q_e` as `Ω` says.
    #[test]
    fn relative_rate_moves_the_error_quaternion() {
        let mut rng = StdRng::seed_from_u64(11);
        for _ in 0..100 {
            let (q, goal) = (random_rotation(&mut rng), random_rotation(&mut rng));
            let w = random_rotation(&mut rng) * Vec3::new(0.3, 0.0, 0.0);
            let w_goal = random_rotation(&mut rng) * Vec3::new(0.0, 0.2, 0.0);
            let h = 1e-3;
            let step = |rate: Vec3, q: Quat| Quat::from_scaled_axis(rate * h) * q;
            let before = error_quaternion(q, goal);
            let after = error_quaternion(step(w, q), step(w_goal, goal));
            let omega = relative_angular_velocity(w, before, w_goal);
            let predicted = step(omega, before);
            let gap = (after * predicted.conjugate()).xyz().length();
            assert!(gap < 2e-6, "gap {gap} rad after one step");
        }
    }

    #[test]
    fn law_is_blind_to_the_double_cover() {
        let mut rng = StdRng::seed_from_u64(5);
        for _ in 0..100 {
            let (q, goal) = (random_rotation(&mut rng), random_rotation(&mut rng));
            let e = error_quaternion(q, goal);
            let flipped = error_quaternion(-q, goal);
            assert_eq!(attitude_gradient(1.0, e), attitude_gradient(1.0, flipped));
            assert_eq!(attitude_potential(1.0, e), attitude_potential(1.0, flipped));
            assert_eq!(error_angle(e), error_angle(flipped));
        }
    }

    /// The one-`atan` form agrees with `2 atan2(|v|, |w|)` in f64 over all angles.
    #[test]
    fn error_angle_matches_atan2() {
        let mut rng = StdRng::seed_from_u64(9);
        let mut worst = 0.0f64;
        for k in 0..10_000 {
            let axis = random_rotation(&mut rng) * Vec3::X;
            let theta = std::f32::consts::PI * k as f32 / 9_999.0;
            let e = Quat::from_axis_angle(axis, theta);
            let exact = 2.0 * f64::from(e.xyz().length()).atan2(f64::from(e.w.abs()));
            worst = worst.max((f64::from(error_angle(e)) - exact).abs());
        }
        assert!(worst < 1e-6, "worst error {worst} rad");
        assert_eq!(error_angle(Quat::IDENTITY), 0.0);
    }

    #[test]
    fn half_turn_is_finite_and_has_no_restoring_term() {
        let goal = Quat::IDENTITY;
        let q = Quat::from_axis_angle(Vec3::Y, std::f32::consts::PI);
        let e = error_quaternion(q, goal);
        let g = attitude_gradient(2.0, e);
        assert!(g.is_finite() && g.length() < 1e-6, "gradient at θ = π: {g}");
        assert!((attitude_potential(2.0, e) - 2.0).abs() < 1e-6);
        assert!((error_angle(e) - std::f32::consts::PI).abs() < 1e-6);
    }

    #[test]
    fn restoring_magnitude_is_half_sine_of_the_angle() {
        for degrees in [1.0f32, 30.0, 90.0, 150.0, 179.0] {
            let theta = degrees.to_radians();
            let e = error_quaternion(Quat::from_axis_angle(Vec3::X, theta), Quat::IDENTITY);
            let g = attitude_gradient(1.0, e);
            assert!(
                (g.length() - 0.5 * theta.sin()).abs() < 1e-6,
                "θ = {degrees}°"
            );
            assert!(g.x > 0.0, "points along the error axis");
        }
    }
}
