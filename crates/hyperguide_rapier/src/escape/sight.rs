//! Line of sight among the static obstacles, for a body inflated to its bounding sphere
//! plus a margin: the only parry queries the escape makes.

use glam::Vec3;
use rapier3d::math::Pose;
use rapier3d::parry::query::ShapeCastOptions;
use rapier3d::parry::shape::Ball;
use rapier3d::pipeline::QueryPipeline;

/// What a body can see among the static colliders: a ball of its bounding radius, kept
/// `margin` away from them.
pub(crate) struct Sight<'a> {
    pub query: &'a QueryPipeline<'a>,
    /// The body's bounding radius about its centre of mass, m.
    pub radius: f32,
    /// How far the ball must stay from static colliders, m (`d0` plus the clearance).
    pub margin: f32,
}

impl Sight<'_> {
    /// The inflated radius: no static collider is nearer a free point than this, m.
    pub fn inflated(&self) -> f32 {
        self.radius + self.margin
    }

    /// Whether the ball can move in a straight line from `from` to `to` and stay `margin`
    /// away from every static collider. A start already within the margin (a body the
    /// barrier holds by a wall) only has to keep the clearance it has.
    pub fn clear(&self, from: Vec3, to: Vec3) -> bool {
        self.first_hit(from, to).is_none()
    }

    /// How far the ball at `point` is from the nearest static collider, up to the margin,
    /// m; 0 when it touches one.
    pub fn clearance(&self, point: Vec3) -> f32 {
        let inflated = self.inflated();
        self.query
            .project_point(point, inflated, true)
            .map_or(self.margin, |(_, projection)| {
                if projection.is_inside {
                    0.0
                } else {
                    (point.distance(projection.point) - self.radius).clamp(0.0, self.margin)
                }
            })
    }

    /// Whether the goal can be reached in a straight line. A goal itself within the
    /// margin of a static collider (a body parked by a wall) is still in sight: a hit
    /// within the inflated radius of the goal does not block.
    pub fn clear_to_goal(&self, from: Vec3, goal: Vec3) -> bool {
        match self.first_hit(from, goal) {
            None => true,
            Some(t) => (1.0 - t) * from.distance(goal) <= self.inflated(),
        }
    }

    /// Whether a ball at `point` is clear of every static collider by the margin.
    pub fn free(&self, point: Vec3) -> bool {
        let ball = Ball::new(self.inflated());
        self.query
            .intersect_shape(Pose::from_translation(point), &ball)
            .next()
            .is_none()
    }

    /// The fraction of the way from `from` to `to` at which the ball first comes within
    /// the margin of a static collider.
    fn first_hit(&self, from: Vec3, to: Vec3) -> Option<f32> {
        let motion = to - from;
        if !motion.is_finite() {
            return None;
        }
        let options = ShapeCastOptions {
            max_time_of_impact: 1.0,
            target_distance: self.margin.min(0.9 * self.clearance(from)),
            stop_at_penetration: false,
            compute_impact_geometry_on_penetration: false,
        };
        self.query
            .cast_shape(
                &Pose::from_translation(from),
                motion,
                &Ball::new(self.radius),
                options,
            )
            .map(|(_, hit)| hit.time_of_impact)
    }
}
