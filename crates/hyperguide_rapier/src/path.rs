//! Paths of waypoints: a goal that leads a body through them without stopping at each
//! corner, then holds at the last or loops.
//!
//! Each step the body is projected on the path, and its goal is the point `lookahead`
//! further along (pure pursuit), moving along the path at `speed` as the goal's
//! feed-forward: the law tracks a moving goal (SPEC §12), so the body keeps its speed
//! through the corners and cuts them by about the lookahead. Toward the end of a path that
//! holds, the feed-forward falls to zero over the last `lookahead`, and the body arrives
//! and stops at the last waypoint.

use glam::{Quat, Vec3};
use hyperguide_field::{Goal, ParameterError};

/// How the goal's attitude follows the path.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Clone, Debug, PartialEq)]
pub enum PathHeading {
    /// One attitude all along.
    Fixed(Quat),
    /// Turn the body's `forward` axis (its own frame) onto the path's direction.
    Along {
        /// The body axis that points along the path.
        forward: Vec3,
    },
    /// One attitude per waypoint (body to world, as many as the waypoints): along each
    /// segment the goal turns from its start's attitude to its end's, the shorter way, at
    /// the rate its speed along the segment gives, which is its angular feed-forward.
    Waypoints(Vec<Quat>),
}

/// A path of waypoints and how a body flies it. Give its goal with
/// [`PathFollower::goal`] each step, through `Guidance::move_goal` (which keeps the stall
/// detection going); `bevy_hyperguide::GuidancePath` does that for you.
#[derive(Clone, Debug, PartialEq)]
pub struct PathFollower {
    waypoints: Vec<Vec3>,
    /// Back to the first waypoint after the last, for ever; otherwise hold at the last.
    pub looped: bool,
    /// The speed along the path, m/s (the body's coast speed is a good choice).
    pub speed: f32,
    /// How far ahead of the body, along the path, its goal leads it, m.
    pub lookahead: f32,
    /// How close the body must come to a waypoint for it to count as passed, m (it also
    /// counts once the body's projection is beyond it).
    pub pass_radius: f32,
    /// The goal's attitude (checked against the waypoints by [`PathFollower::set_heading`]).
    heading: PathHeading,
    /// The segment the body is along: `waypoints[segment]..waypoints[segment + 1]`.
    segment: usize,
    /// A path that holds was finished.
    done: bool,
}

/// One step's goal on a path, and the waypoint passed this step, if any.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathStep {
    /// The goal to hand to `Guidance::move_goal`.
    pub goal: Goal,
    /// The index of a waypoint the body passed this step (the last one when it finishes).
    pub passed: Option<usize>,
    /// A path that holds has led the body to within `pass_radius` of its last waypoint,
    /// where its goal now rests.
    pub finished: bool,
}

impl PathFollower {
    /// A path through `waypoints` (at least two, all finite), flown at `speed` with the
    /// goal `lookahead` ahead, passing each waypoint within `pass_radius`; it holds at the
    /// last waypoint, with the attitude `Fixed(Quat::IDENTITY)`.
    ///
    /// # Errors
    /// [`ParameterError`] naming the bad field: fewer than two waypoints, a non-finite
    /// waypoint, or a speed, lookahead or pass radius that is not finite and positive.
    pub fn new(
        waypoints: Vec<Vec3>,
        speed: f32,
        lookahead: f32,
        pass_radius: f32,
    ) -> Result<Self, ParameterError> {
        if waypoints.len() < 2 {
            return Err(ParameterError::OutOfRange {
                field: "waypoints",
                value: waypoints.len() as f32,
                range: "at least 2 waypoints",
            });
        }
        if let Some(bad) = waypoints.iter().find(|w| !w.is_finite()) {
            let value = [bad.x, bad.y, bad.z]
                .into_iter()
                .find(|v| !v.is_finite())
                .unwrap_or(f32::NAN);
            return Err(ParameterError::NotFinite {
                field: "waypoints",
                value,
            });
        }
        check_tuning(speed, lookahead, pass_radius)?;
        Ok(Self {
            waypoints,
            looped: false,
            speed,
            lookahead,
            pass_radius,
            heading: PathHeading::Fixed(Quat::IDENTITY),
            segment: 0,
            done: false,
        })
    }

    /// Changes the speed, lookahead and pass radius, keeping the body's place on the path.
    ///
    /// # Errors
    /// [`ParameterError`] naming the one that is not finite and positive; nothing changes.
    pub fn retune(
        &mut self,
        speed: f32,
        lookahead: f32,
        pass_radius: f32,
    ) -> Result<(), ParameterError> {
        check_tuning(speed, lookahead, pass_radius)?;
        (self.speed, self.lookahead, self.pass_radius) = (speed, lookahead, pass_radius);
        Ok(())
    }

    /// The same path, with the goal's attitude following `heading`.
    ///
    /// # Errors
    /// As [`PathFollower::set_heading`].
    pub fn with_heading(mut self, heading: PathHeading) -> Result<Self, ParameterError> {
        self.set_heading(heading)?;
        Ok(self)
    }

    /// Changes how the goal's attitude follows the path, keeping the body's place on it.
    ///
    /// # Errors
    /// [`ParameterError`] naming the bad field, and nothing changes: a non-finite or
    /// unnormalised attitude (`heading`, off by more than 1e-3), a `forward` axis that is
    /// zero or not finite, or `Waypoints` with not one attitude per waypoint.
    pub fn set_heading(&mut self, heading: PathHeading) -> Result<(), ParameterError> {
        let attitudes = match &heading {
            PathHeading::Fixed(rotation) => std::slice::from_ref(rotation),
            PathHeading::Along { forward } => {
                if !forward.is_finite() || forward.length_squared() < 1e-12 {
                    return Err(ParameterError::OutOfRange {
                        field: "heading.forward",
                        value: forward.length(),
                        range: "a finite, non-zero axis",
                    });
                }
                &[]
            }
            PathHeading::Waypoints(attitudes) => {
                if attitudes.len() != self.waypoints.len() {
                    return Err(ParameterError::OutOfRange {
                        field: "heading.waypoints",
                        value: attitudes.len() as f32,
                        range: "one attitude per waypoint",
                    });
                }
                attitudes.as_slice()
            }
        };
        for rotation in attitudes {
            let norm = rotation.length();
            if !norm.is_finite() || (norm - 1.0).abs() > 1e-3 {
                return Err(ParameterError::OutOfRange {
                    field: "heading",
                    value: norm,
                    range: "unit quaternions (norm 1 ± 1e-3)",
                });
            }
        }
        self.heading = heading;
        Ok(())
    }

    /// How the goal's attitude follows the path.
    #[must_use]
    pub fn heading(&self) -> &PathHeading {
        &self.heading
    }

    /// The waypoints.
    #[must_use]
    pub fn waypoints(&self) -> &[Vec3] {
        &self.waypoints
    }

    /// The number of segments: one fewer than the waypoints, or as many on a loop.
    fn segments(&self) -> usize {
        self.waypoints.len() - usize::from(!self.looped)
    }

    /// Where `position` projects on the line of segment `segment`: 0 at its start, 1 at
    /// its end (not clamped).
    fn along(&self, segment: usize, position: Vec3) -> f32 {
        let (a, b) = self.ends(segment);
        (position - a).dot(b - a) / (b - a).length_squared().max(1e-12)
    }

    /// The point of segment `segment` nearest `position`.
    fn nearest_on(&self, segment: usize, position: Vec3) -> Vec3 {
        let (a, b) = self.ends(segment);
        a.lerp(b, self.along(segment, position).clamp(0.0, 1.0))
    }

    /// How far `position` is from segment `segment`, m.
    fn distance_to(&self, segment: usize, position: Vec3) -> f32 {
        position.distance(self.nearest_on(segment % self.segments(), position))
    }

    fn ends(&self, segment: usize) -> (Vec3, Vec3) {
        let n = self.waypoints.len();
        (
            self.waypoints[segment % n],
            self.waypoints[(segment + 1) % n],
        )
    }

    /// This step's goal for a body at `position`.
    pub fn goal(&mut self, position: Vec3) -> PathStep {
        let mut passed = None;
        // Move on past the waypoints the body has reached, whose segment it is beyond, or
        // whose next segment it is nearer (a fast body cuts a corner wide of its waypoint).
        for _ in 0..self.segments() {
            if !self.looped && self.segment + 1 >= self.segments() {
                break;
            }
            let b = self.ends(self.segment).1;
            let t = self.along(self.segment, position);
            let nearer_next = self.distance_to(self.segment + 1, position)
                < self.distance_to(self.segment, position);
            if t < 1.0 && position.distance(b) > self.pass_radius && !nearer_next {
                break;
            }
            self.segment = (self.segment + 1) % self.segments();
            passed = Some(self.segment % self.waypoints.len());
        }
        // Walk `lookahead` along the path from the body's projection.
        let (mut point, mut segment, mut left) = (
            self.nearest_on(self.segment, position),
            self.segment,
            self.lookahead,
        );
        let mut remaining = None;
        loop {
            let (_, end) = self.ends(segment);
            let to_end = point.distance(end);
            if left <= to_end {
                point += (end - point).normalize_or_zero() * left;
                break;
            }
            left -= to_end;
            point = end;
            if !self.looped && segment + 1 >= self.segments() {
                remaining = Some(0.0);
                break;
            }
            segment = (segment + 1) % self.segments();
        }
        let (start, end) = self.ends(segment);
        let tangent = (end - start).normalize_or_zero();
        // Toward the end of a path that holds, the feed-forward falls to zero over the last
        // lookahead, so the body arrives and stops.
        let to_finish = remaining.unwrap_or_else(|| {
            if self.looped {
                f32::INFINITY
            } else {
                point.distance(end)
                    + (segment + 1..self.segments())
                        .map(|k| {
                            let (a, b) = self.ends(k);
                            a.distance(b)
                        })
                        .sum::<f32>()
            }
        });
        let speed = self.speed * (to_finish / self.lookahead).min(1.0);
        let (rotation, angular_velocity) = self.attitude(segment, position, speed);
        let finished =
            !self.looped && to_finish == 0.0 && position.distance(point) <= self.pass_radius;
        if finished && !self.done {
            // The last waypoint counts as passed when the path is finished.
            passed = Some(self.waypoints.len() - 1);
        }
        self.done |= finished;
        PathStep {
            goal: Goal {
                velocity: speed * tangent,
                angular_velocity,
                ..Goal::at(point, rotation)
            },
            passed,
            finished,
        }
    }
}

impl PathFollower {
    /// The goal's attitude, for the goal on segment `segment` and the body at `position`,
    /// and its rate when the goal moves along at `speed`.
    fn attitude(&self, segment: usize, position: Vec3, speed: f32) -> (Quat, Vec3) {
        let (start, end) = self.ends(segment);
        match &self.heading {
            PathHeading::Fixed(rotation) => (rotation.normalize(), Vec3::ZERO),
            PathHeading::Along { forward } => {
                let tangent = (end - start).normalize_or_zero();
                let rotation = if tangent == Vec3::ZERO {
                    Quat::IDENTITY
                } else {
                    Quat::from_rotation_arc(forward.normalize(), tangent)
                };
                (rotation, Vec3::ZERO)
            }
            // Where the body is, not where its goal leads it: the body passes each waypoint
            // with the waypoint's attitude.
            PathHeading::Waypoints(attitudes) => {
                let n = self.waypoints.len();
                let (from, to) = (
                    attitudes[self.segment % n].normalize(),
                    attitudes[(self.segment + 1) % n].normalize(),
                );
                let (start, end) = self.ends(self.segment);
                let length = start.distance(end);
                if length < 1e-6 {
                    return (to, Vec3::ZERO);
                }
                let fraction = self.along(self.segment, position).clamp(0.0, 1.0);
                // slerp(from, to, s) = turn^s · from: a turn about a world axis.
                let mut turn = to * from.inverse();
                if turn.w < 0.0 {
                    turn = -turn;
                }
                let (axis, angle) = turn.to_axis_angle();
                let rate = if fraction < 1.0 { speed / length } else { 0.0 };
                (from.slerp(to, fraction), axis * angle * rate)
            }
        }
    }
}

/// Checks that a path's speed, lookahead and pass radius are finite and positive.
fn check_tuning(speed: f32, lookahead: f32, pass_radius: f32) -> Result<(), ParameterError> {
    for (field, value) in [
        ("speed", speed),
        ("lookahead", lookahead),
        ("pass_radius", pass_radius),
    ] {
        hyperguide_field::error::positive(field, value)?;
    }
    Ok(())
}
