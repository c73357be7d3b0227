//! Superquadric obstacles, the paper's obstacle model (SPEC §6; the paper's refs \[7\], \[11\]).

use glam::{Quat, Vec3};

use crate::error::{ParameterError, positive};

/// A superquadric `F(p) = (|x/a|^(2/ε2) + |y/b|^(2/ε2))^(ε2/ε1) + |z/c|^(2/ε1)` in its own
/// body frame: `F < 1` inside, `F = 1` on the surface, `F > 1` outside.
///
/// Everything is computed through `ln F`, because box-like shapes (`ε ≈ 0.1`) raise
/// coordinates to powers around 20, which overflows f32.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Superquadric {
    /// `(a, b, c)`, the semi-axes, in metres.
    pub half_extents: Vec3,
    /// `ε1`, the roundness along `z` (1 = round, → 0 = square), in `(0, 2]`.
    pub eps1: f32,
    /// `ε2`, the roundness in the `xy` plane, in `(0, 2]`.
    pub eps2: f32,
}

/// A superquadric's radial distance to a world point, with its gradients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadialDistance {
    /// `d_r = |p| (1 - F(p)^(-ε1/2))`, in metres: negative inside, zero on the surface.
    pub distance: f32,
    /// `∂d_r/∂x`, the gradient with respect to the world point (world frame). The gradient
    /// with respect to the superquadric's centre is its negative.
    pub point_gradient: Vec3,
    /// `∂d_r/∂δ`, the gradient with respect to a small world-frame rotation `δ` of the
    /// superquadric about its centre (`R → exp(δ) R`).
    pub attitude_gradient: Vec3,
}

impl Superquadric {
    /// A superquadric with the given semi-axes and roundness exponents.
    ///
    /// # Errors
    /// [`ParameterError`] naming `half_extents.x|y|z`, `eps1` or `eps2` when a semi-axis is
    /// not finite and positive, or an exponent is outside `(0, 2]`.
    pub fn new(half_extents: Vec3, eps1: f32, eps2: f32) -> Result<Self, ParameterError> {
        positive("half_extents.x", half_extents.x)?;
        positive("half_extents.y", half_extents.y)?;
        positive("half_extents.z", half_extents.z)?;
        for (field, value) in [("eps1", eps1), ("eps2", eps2)] {
            if positive(field, value)? > 2.0 {
                return Err(ParameterError::OutOfRange {
                    field,
                    value,
                    range: "(0, 2]",
                });
            }
        }
        Ok(Self {
            half_extents,
            eps1,
            eps2,
        })
    }

    /// The superquadric inscribed in a cuboid of the given half-extents, with
    /// `ε1 = ε2 = roundness` (0.1 is a box with slightly rounded edges; 1 an ellipsoid).
    ///
    /// # Errors
    /// As [`Superquadric::new`], with `roundness` reported as `eps1`.
    pub fn from_cuboid(half_extents: Vec3, roundness: f32) -> Result<Self, ParameterError> {
        Self::new(half_extents, roundness, roundness)
    }

    /// `ln F(p)` for a point `p` in the body frame; `-inf` at the centre.
    #[must_use]
    pub fn ln_inside_outside(&self, p: Vec3) -> f32 {
        self.log_terms(p).ln_f
    }

    /// `F(p)` for a point `p` in the body frame. May be `+inf` far outside box-like shapes;
    /// use [`Superquadric::ln_inside_outside`] or [`Superquadric::radial_distance`] there.
    #[must_use]
    pub fn inside_outside(&self, p: Vec3) -> f32 {
        self.ln_inside_outside(p).exp()
    }

    /// The radial distance `d_r(p) = |p| (1 - F(p)^(-ε1/2))` of a body-frame point and its
    /// body-frame gradient. Exact for spheres. At the centre itself, where the direction is
    /// undefined, it returns minus the smallest semi-axis and a zero gradient (never NaN).
    #[must_use]
    pub fn radial_distance(&self, p: Vec3) -> (f32, Vec3) {
        let terms = self.log_terms(p);
        let r = p.length();
        if r == 0.0 {
            return (-self.half_extents.min_element(), Vec3::ZERO);
        }
        // s = F^(-ε1/2): 1 on the surface, → 0 far away, → ∞ near the centre.
        let s = (-0.5 * self.eps1 * terms.ln_f).exp();
        let distance = r * (1.0 - s);
        let gradient = p / r * (1.0 - s) + (0.5 * self.eps1 * r * s) * terms.ln_f_gradient;
        (distance, gradient)
    }

    /// The radial distance of the world point `x` to this superquadric placed at `centre`
    /// with attitude `rotation` (body to world), with its gradients with respect to the
    /// point and to the attitude.
    #[must_use]
    pub fn radial_distance_at(&self, centre: Vec3, rotation: Quat, x: Vec3) -> RadialDistance {
        let offset = x - centre;
        let (distance, local_gradient) = self.radial_distance(rotation.inverse() * offset);
        let point_gradient = rotation * local_gradient;
        // p = Rᵀ (x - c); rotating the obstacle by δ moves p by -Rᵀ(δ × (x - c)), so
        // ∂d/∂δ = -(x - c) × ∂d/∂x.
        RadialDistance {
            distance,
            point_gradient,
            attitude_gradient: point_gradient.cross(offset),
        }
    }

    /// `ln F` and its gradient, by log-sum-exp so that nothing overflows.
    fn log_terms(&self, p: Vec3) -> LogTerms {
        let q = p / self.half_extents;
        let (e1, e2) = (self.eps1, self.eps2);
        // The logs of |x/a|^(2/ε2), |y/b|^(2/ε2), |z/c|^(2/ε1).
        let lx = (2.0 / e2) * q.x.abs().ln();
        let ly = (2.0 / e2) * q.y.abs().ln();
        let lz = (2.0 / e1) * q.z.abs().ln();
        let ln_xy = log_sum_exp(lx, ly);
        let ln_t1 = (e2 / e1) * ln_xy;
        let ln_f = log_sum_exp(ln_t1, lz);
        if ln_f == f32::NEG_INFINITY {
            return LogTerms {
                ln_f,
                ln_f_gradient: Vec3::ZERO,
            };
        }
        // ∂ln F/∂x = (2/ε1) (T1/F) (X/(X+Y)) / x, and similarly for y; ∂ln F/∂z = (2/ε1)(Z/F)/z.
        let w_t1 = (ln_t1 - ln_f).exp();
        let share = |l: f32, total: f32, coordinate: f32| {
            if coordinate == 0.0 {
                0.0
            } else {
                (l - total).exp() / coordinate
            }
        };
        let ln_f_gradient = (2.0 / e1)
            * Vec3::new(
                w_t1 * share(lx, ln_xy, p.x),
                w_t1 * share(ly, ln_xy, p.y),
                share(lz, ln_f, p.z),
            );
        LogTerms {
            ln_f,
            ln_f_gradient,
        }
    }
}

struct LogTerms {
    ln_f: f32,
    ln_f_gradient: Vec3,
}

/// `ln(eᵃ + eᵇ)` without overflow; `-inf` when both are `-inf`.
fn log_sum_exp(a: f32, b: f32) -> f32 {
    let m = a.max(b);
    if m == f32::NEG_INFINITY {
        m
    } else {
        m + ((a - m).exp() + (b - m).exp()).ln()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{
        central_difference_gradient, central_difference_rotation_gradient, random_rotation,
        random_vec,
    };
    use rand::{Rng, SeedableRng, rngs::StdRng};

    #[test]
    fn radial_distance_is_exact_for_a_sphere() {
        let sphere = Superquadric::new(Vec3::splat(1.5), 1.0, 1.0).unwrap();
        let mut rng = StdRng::seed_from_u64(17);
        for _ in 0..1000 {
            let p = random_vec(&mut rng, 10.0);
            let (d, g) = sphere.radial_distance(p);
            assert!(
                (d - (p.length() - 1.5)).abs() < 1e-5 * p.length().max(1.0),
                "at {p}"
            );
            assert!((g - p.normalize()).length() < 1e-4, "gradient at {p}: {g}");
        }
    }

    /// ε = 0.1 box-like superquadric: points well inside the box (within 0.85 of each
    /// semi-axis) read `F < 1`, points beyond 1.02 of any semi-axis read `F > 1`, with no
    /// overflow even far away.
    #[test]
    fn box_like_shape_classifies_inside_and_outside() {
        let half = Vec3::new(1.5, 0.1, 0.1);
        let beam = Superquadric::from_cuboid(half, 0.1).unwrap();
        let mut rng = StdRng::seed_from_u64(19);
        for _ in 0..2000 {
            let inside = random_vec(&mut rng, 0.85) * half;
            assert!(
                beam.ln_inside_outside(inside) < 0.0,
                "{inside} should be inside"
            );
            assert!(beam.radial_distance(inside).0 < 0.0);
            let mut outside = random_vec(&mut rng, 1.0) * half;
            let axis = rng.random_range(0..3);
            outside[axis] = half[axis] * rng.random_range(1.02..50.0f32).copysign(outside[axis]);
            let ln_f = beam.ln_inside_outside(outside);
            assert!(
                ln_f.is_finite() && ln_f > 0.0,
                "{outside} should be outside"
            );
            assert!(beam.radial_distance(outside).0 > 0.0);
        }
    }

    /// Point and attitude gradients against central differences, for an ellipsoid-like and
    /// a box-like shape, at 500 random poses and points outside each. Steps 1e-3 m and
    /// 1e-3 rad; tolerance 2e-2 relative to `max(|∇d|, 1)`: box corners have large
    /// curvature at ε = 0.3, and f32 loses digits there.
    #[test]
    fn gradients_match_central_differences() {
        let mut rng = StdRng::seed_from_u64(23);
        let shapes = [
            Superquadric::new(Vec3::new(1.0, 0.6, 0.4), 1.0, 0.8).unwrap(),
            Superquadric::from_cuboid(Vec3::new(1.5, 0.3, 0.3), 0.3).unwrap(),
        ];
        for shape in shapes {
            for _ in 0..500 {
                let centre = random_vec(&mut rng, 3.0);
                let rotation = random_rotation(&mut rng);
                let x = centre + rotation * (random_vec(&mut rng, 1.0).normalize() * 2.5);
                let at = shape.radial_distance_at(centre, rotation, x);
                let numeric_point = central_difference_gradient(
                    |x| shape.radial_distance_at(centre, rotation, x).distance,
                    x,
                    1e-3,
                );
                let numeric_attitude = central_difference_rotation_gradient(
                    |r| shape.radial_distance_at(centre, r, x).distance,
                    rotation,
                    1e-3,
                );
                let tolerance = 2e-2 * at.point_gradient.length().max(1.0);
                assert!(
                    (at.point_gradient - numeric_point).length() <= tolerance,
                    "point: {} vs {numeric_point}",
                    at.point_gradient
                );
                let tolerance = 2e-2 * at.attitude_gradient.length().max(1.0);
                assert!(
                    (at.attitude_gradient - numeric_attitude).length() <= tolerance,
                    "attitude: {} vs {numeric_attitude}",
                    at.attitude_gradient
                );
            }
        }
    }

    #[test]
    fn homogeneous_of_degree_two_over_eps1() {
        let shape = Superquadric::new(Vec3::new(1.0, 2.0, 0.5), 0.5, 0.7).unwrap();
        let p = Vec3::new(0.3, -0.8, 0.2);
        let scale = 1.7f32;
        let expected = shape.ln_inside_outside(p) + (2.0 / shape.eps1) * scale.ln();
        assert!((shape.ln_inside_outside(scale * p) - expected).abs() < 1e-5);
    }

    #[test]
    fn centre_and_axes_are_finite() {
        let beam = Superquadric::from_cuboid(Vec3::new(1.5, 0.1, 0.1), 0.1).unwrap();
        for p in [Vec3::ZERO, Vec3::X, Vec3::Y * 0.05, Vec3::Z * 1e6] {
            let (d, g) = beam.radial_distance(p);
            assert!(d.is_finite() && g.is_finite(), "at {p}: {d}, {g}");
        }
    }

    #[test]
    fn bad_shapes_are_named() {
        assert!(matches!(
            Superquadric::from_cuboid(Vec3::new(1.0, 0.0, 1.0), 0.1),
            Err(ParameterError::NotPositive {
                field: "half_extents.y",
                ..
            })
        ));
        assert!(matches!(
            Superquadric::new(Vec3::ONE, 3.0, 1.0),
            Err(ParameterError::OutOfRange { field: "eps1", .. })
        ));
    }
}
