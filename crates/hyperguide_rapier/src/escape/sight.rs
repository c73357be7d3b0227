//! Line of sight among the static obstacles: to the goal, the body's own colliders swept
//! there and turned as the law turns them; along a route, the body inflated to its
//! bounding sphere plus a margin. The only parry queries the escape makes.

use glam::{Quat, Vec3};
use rapier3d::dynamics::RigidBody;
use rapier3d::geometry::{Collider, ColliderSet};
use rapier3d::math::Pose;
use rapier3d::parry::query::{NonlinearRigidMotion, ShapeCastOptions};
use rapier3d::parry::shape::Ball;
use rapier3d::pipeline::QueryPipeline;

/// What a body can see among the static colliders: its own colliders on the way to its
/// goal, and a ball of its bounding radius, kept `margin` away from them, along a route.
pub(crate) struct Sight<'a> {
    pub query: &'a QueryPipeline<'a>,
    /// The body's bounding radius about its centre of mass, m.
    pub radius: f32,
    /// How far the ball must stay from static colliders, m (`d0` plus the clearance).
    pub margin: f32,
    /// The body, whose colliders the goal's line of sight sweeps.
    pub body: &'a RigidBody,
    /// The world's colliders, the body's among them.
    pub colliders: &'a ColliderSet,
    /// The goal's attitude, which the sweep turns the body to.
    pub goal_rotation: Quat,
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

    /// Whether the goal can be reached in a straight line: the body's own colliders, moved
    /// with their centre of mass from `from` to `goal` and turned at an even rate from the
    /// body's attitude now to the goal's (the short way, as the law turns it), touch no
    /// static collider. A gap the body passes end-on is in sight; its bounding sphere
    /// would not pass. A touch within the bounding radius of the goal does not block: a
    /// goal parked by a wall is left to the barrier and the filter.
    pub fn clear_to_goal(&self, from: Vec3, goal: Vec3) -> bool {
        let motion = goal - from;
        let distance = motion.length();
        // The inflated ball holds the body at every attitude: if it passes, so does the
        // body, and the sweep is not needed.
        if !motion.is_finite() || distance <= self.radius || self.first_hit(from, goal).is_none() {
            return true;
        }
        let mut turn = self.goal_rotation * self.body.rotation().inverse();
        if turn.w < 0.0 {
            turn = -turn;
        }
        let (axis, angle) = turn.to_axis_angle();
        let turn = if angle.is_finite() {
            axis * angle
        } else {
            Vec3::ZERO
        };
        let colliders = self
            .body
            .colliders()
            .iter()
            .filter_map(|&handle| self.colliders.get(handle))
            .filter(|collider| !collider.is_sensor());
        let shift = from - self.body.center_of_mass();
        first_touch(self.query, colliders, shift, motion, turn, from)
            .is_none_or(|t| (1.0 - t) * distance <= self.radius)
    }

    /// Whether the ball can move in a straight line from `from` to the goal, kept
    /// `margin` away from every static collider but within its inflated radius of the
    /// goal (a goal parked by a wall): the route's last edge, as the planner sees it.
    pub fn ball_reaches_goal(&self, from: Vec3, goal: Vec3) -> bool {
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

/// The earliest fraction of `motion` at which any of `colliders`, first moved by `shift`,
/// then carried along `motion` while turning at an even rate by `turn` (axis × angle,
/// world frame) about `pivot` (where the shift puts their body's centre of mass), touches
/// a collider of `query`; none if they all get through. Without a turn to speak of, the
/// linear cast, far cheaper.
pub(crate) fn first_touch<'c>(
    query: &QueryPipeline<'_>,
    colliders: impl Iterator<Item = &'c Collider>,
    shift: Vec3,
    motion: Vec3,
    turn: Vec3,
    pivot: Vec3,
) -> Option<f32> {
    let options = ShapeCastOptions {
        max_time_of_impact: 1.0,
        target_distance: 0.0,
        stop_at_penetration: false,
        compute_impact_geometry_on_penetration: false,
    };
    colliders
        .filter_map(|collider| {
            let start = Pose::from_translation(shift) * *collider.position();
            let hit = if turn.length() < 1e-3 {
                query.cast_shape(&start, motion, collider.shape(), options)
            } else {
                let centre = start.inverse_transform_point(pivot);
                let sweep = NonlinearRigidMotion::new(start, centre, motion, turn);
                query.cast_shape_nonlinear(&sweep, collider.shape(), 0.0, 1.0, false)
            };
            hit.map(|(_, hit)| hit.time_of_impact)
        })
        .reduce(f32::min)
}
