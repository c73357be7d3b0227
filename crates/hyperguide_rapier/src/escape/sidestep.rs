//! The sidestep of a body that other bodies hold (SPEC §10): a short move square to its
//! goal direction, the way that is freest.

use glam::{Quat, Vec3};

use super::planner::SplitMix;

/// How many directions square to the goal direction a sidestep chooses from, and the
/// order it tries them in: the preferred one, its opposite, then alternately nearer each.
const DIRECTIONS: usize = 8;
const NEAREST_FIRST: [usize; DIRECTIONS] = [0, 4, 1, 7, 3, 5, 2, 6];

/// What one body's sidestep needs this step.
pub(crate) struct SidestepStep {
    pub time: f64,
    pub position: Vec3,
    pub goal: Vec3,
    /// The obstacles' push on the body last step (`Σ -φ'(d) n`): where what holds it is.
    pub held: Vec3,
    /// How far to step at most: the body's bounding radius plus `d0`, m.
    pub length: f32,
    /// How far the body must get from where it started, and clear of what held it: the
    /// barrier's `d0`, m.
    pub clear_by: f32,
    /// How long the step should take at most, s.
    pub duration: f32,
    /// The body was stalled last step.
    pub stalled: bool,
    /// Seeds the directions tried: the body's number.
    pub seed: u64,
}

/// Whether `push` holds a body back from its goal, `toward` away: it points within 60° of
/// straight back. A body pushed sideways is going around what pushes it, and a stall
/// there passes.
pub(crate) fn pushes_back(push: Vec3, toward: Vec3) -> bool {
    push.dot(toward) < -0.5 * push.length() * toward.length()
}

impl SidestepStep {
    /// Whether last step's push holds the body back from its goal (see [`pushes_back`]).
    pub fn held_back(&self) -> bool {
        pushes_back(self.held, self.goal - self.position)
    }
}

/// A sidestep under way.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sidestep {
    /// Where it leads the well.
    pub to: Vec3,
    from: Vec3,
    length: f32,
    /// How far the body must get from where it started, and clear of what held it: the
    /// barrier's `d0`, m.
    clear_by: f32,
    until: f64,
}

impl Sidestep {
    /// The freest of [`DIRECTIONS`] directions square to the goal direction, starting from
    /// a seeded angle: `free(motion)` is the fraction of `motion` the body can make before
    /// it touches anything. The step stops `d0` short of that; `None` if no direction
    /// leaves `d0` to step.
    pub fn choose(step: &SidestepStep, attempt: u64, free: impl Fn(Vec3) -> f32) -> Option<Self> {
        let mut random = SplitMix(step.seed.wrapping_mul(0x9E37_79B9) ^ attempt);
        let toward = (step.goal - step.position).normalize_or_zero();
        // At the goal (an attitude held), the plane square to the push.
        let axis = if toward == Vec3::ZERO {
            step.held.normalize_or_zero()
        } else {
            toward
        };
        if axis == Vec3::ZERO {
            return None;
        }
        // The directions, nearest `±goal direction × push` first (square to both, it slides
        // past what holds the body), in a seeded sense; the first of the freest wins.
        let across = axis.cross(step.held);
        let first = if across.length() > 0.1 * step.held.length() {
            across.normalize()
        } else {
            Quat::from_axis_angle(axis, std::f32::consts::TAU * random.unit())
                * axis.any_orthonormal_vector()
        };
        let sense = if random.unit() < 0.5 { -1.0 } else { 1.0 };
        let (direction, room) = NEAREST_FIRST
            .iter()
            .map(|&k| {
                let angle = std::f32::consts::TAU * k as f32 / DIRECTIONS as f32;
                let direction = sense * (Quat::from_axis_angle(axis, angle) * first);
                (
                    direction,
                    free(step.length * direction) * step.length - step.clear_by,
                )
            })
            .fold((Vec3::ZERO, f32::NEG_INFINITY), |best, next| {
                if next.1 > best.1 { next } else { best }
            });
        let length = room.min(step.length);
        (length >= step.clear_by).then(|| Self {
            to: step.position + 2.0 * length * direction,
            from: step.position,
            length,
            clear_by: step.clear_by,
            until: step.time + f64::from(step.duration),
        })
    }

    /// Whether the sidestep is over: the body has stepped `d0` and nothing pushes it any
    /// more, or it is within a quarter of the step's length of the point, or its time is
    /// up.
    pub fn done(&self, step: &SidestepStep) -> bool {
        let (position, time) = (step.position, step.time);
        (step.held == Vec3::ZERO && position.distance(self.from) >= self.clear_by)
            || position.distance(self.from) >= 0.75 * self.length
            || time >= self.until
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step() -> SidestepStep {
        SidestepStep {
            time: 10.0,
            position: Vec3::ZERO,
            goal: Vec3::new(5.0, 0.0, 0.0),
            held: Vec3::new(-1.0, 0.2, 0.0),
            length: 2.0,
            clear_by: 0.3,
            duration: 8.0,
            stalled: true,
            seed: 3,
        }
    }

    /// Where every direction is free, the sidestep is square to both the goal direction
    /// and the push (out of their plane), and leads the well twice its length away.
    #[test]
    fn a_free_sidestep_slides_past_what_holds_the_body() {
        let sidestep = Sidestep::choose(&step(), 0, |_| 1.0).expect("room to step");
        let direction = sidestep.to.normalize();
        assert!(direction.z.abs() > 0.999, "{direction}");
        assert!(
            (sidestep.to.length() - 2.0 * 1.7).abs() < 1e-5,
            "{}",
            sidestep.to
        );
    }

    /// The freest direction wins, and the step stops `d0` short of what it would touch.
    #[test]
    fn the_freest_direction_wins() {
        let only_down = |motion: Vec3| {
            if motion.y < -0.9 * motion.length() {
                0.5
            } else {
                0.1
            }
        };
        let sidestep = Sidestep::choose(&step(), 0, only_down).expect("room to step");
        let direction = sidestep.to.normalize();
        assert!(direction.y < -0.99, "{direction}");
        assert!((sidestep.length - (0.5 * 2.0 - 0.3)).abs() < 1e-5);
        let boxed_in = |_: Vec3| 0.1;
        assert!(Sidestep::choose(&step(), 0, boxed_in).is_none(), "no room");
    }

    /// It ends once clear of every push after stepping `d0`, after three quarters of its
    /// length, or when its time is up.
    #[test]
    fn a_sidestep_ends() {
        let sidestep = Sidestep::choose(&step(), 0, |_| 1.0).unwrap();
        let at = |position: Vec3, held: Vec3, time: f64| SidestepStep {
            position,
            held,
            time,
            ..step()
        };
        let pushed = Vec3::X;
        assert!(
            !sidestep.done(&at(Vec3::Z * 0.2, Vec3::ZERO, 11.0)),
            "not d0 yet"
        );
        assert!(sidestep.done(&at(Vec3::Z * 0.4, Vec3::ZERO, 11.0)), "clear");
        assert!(
            !sidestep.done(&at(Vec3::Z * 0.4, pushed, 11.0)),
            "still pushed"
        );
        assert!(
            sidestep.done(&at(Vec3::Z * 1.3, pushed, 11.0)),
            "far enough"
        );
        assert!(sidestep.done(&at(Vec3::ZERO, pushed, 18.0)), "time up");
    }
}
