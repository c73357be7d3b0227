//! The other body of a pair, seen from one of its ends: its *partner*. A guided partner is
//! read from its snapshot, an unguided one by [`Movers`], a static obstacle is at rest.

use glam::Vec3;
use rapier3d::dynamics::RigidBodySet;
use rapier3d::geometry::{Collider, ColliderSet};

use super::StepWorld;
use super::movers::Movers;
use crate::neighbours::CandidatePair;

/// The other body of a pair, as the pair and body stages see it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Partner {
    pub velocity: Vec3,
    pub angular_velocity: Vec3,
    pub centre: Vec3,
    /// Its acceleration as estimated for an unguided body (gravity and the user's force
    /// for a dynamic one, the change of its velocity for a kinematic one), m/s²; zero for
    /// a guided body, whose filter decides its own.
    pub accel: Vec3,
    /// Its braking by force, m/s² (see [`BodySettings::braking`](super::BodySettings::braking)):
    /// 0 unless it is guided.
    pub braking: f32,
    /// It is guided, and could not meet its safety constraints last step: this body takes
    /// the whole of their pair's requirement.
    pub strained: bool,
    /// It is guided, and still getting closer to its goal.
    pub advancing: bool,
    /// It is guided, and escaping: it makes way.
    pub escaping: bool,
    /// Its priority (see [`BodySettings::priority`](super::BodySettings::priority)), if it
    /// is guided.
    pub priority: Option<f32>,
}

impl Partner {
    /// A static obstacle.
    pub const STILL: Self = Self {
        velocity: Vec3::ZERO,
        angular_velocity: Vec3::ZERO,
        centre: Vec3::ZERO,
        accel: Vec3::ZERO,
        braking: 0.0,
        strained: false,
        advancing: false,
        escaping: false,
        priority: None,
    };

    /// The velocity of its point `at`.
    pub fn velocity_at(&self, at: Vec3) -> Vec3 {
        self.velocity + self.angular_velocity.cross(at - self.centre)
    }
}

/// Where the partners of one step come from.
#[derive(Clone, Copy)]
pub(super) struct Partners<'a> {
    /// Each guided body as its partners see it (`None` if it could not be read).
    pub guided: &'a [Option<Partner>],
    pub movers: &'a Movers,
    pub colliders: &'a ColliderSet,
    pub bodies: &'a RigidBodySet,
    pub gravity: Vec3,
}

impl<'a> Partners<'a> {
    /// The partners of this step: the guided bodies as `guided` holds them, the others
    /// from the world.
    pub fn new(
        guided: &'a [Option<Partner>],
        movers: &'a Movers,
        world: &StepWorld<'a>,
        bodies: &'a RigidBodySet,
    ) -> Self {
        Self {
            guided,
            movers,
            colliders: world.colliders,
            bodies,
            gravity: world.gravity,
        }
    }

    /// The velocity and braking of the first collider's partner, which is all a pair's
    /// motion needs: a guided partner's read in place, not copied out whole.
    pub fn motion_of_second(&self, pair: &CandidatePair) -> (Vec3, f32) {
        match self.guided_of(pair, false) {
            Some(partner) => (partner.velocity, partner.braking),
            None => {
                let partner = self.in_world(pair, false);
                (partner.velocity, partner.braking)
            }
        }
    }

    /// The partner of a pair's end (`second`: of the pair's second collider, whose partner
    /// is the first) if it is guided and was read, in place: a copy of it cost more than
    /// most of what is read of it. Only a guided partner brakes.
    pub fn guided_of(&self, pair: &CandidatePair, second: bool) -> Option<&'a Partner> {
        let guided = if second {
            Some(pair.guided1)
        } else {
            pair.guided2
        };
        guided.and_then(|j| self.guided[j].as_ref())
    }

    /// The partner of a pair's end that [`Partners::guided_of`] does not give (an
    /// unguided body, or a guided one that could not be read), from the world; at rest
    /// without a body.
    pub fn in_world(&self, pair: &CandidatePair, second: bool) -> Partner {
        let other = if second {
            pair.collider1
        } else {
            pair.collider2
        };
        self.colliders
            .get(other)
            .and_then(Collider::parent)
            .and_then(|h| self.bodies.get(h).map(|b| (h, b)))
            .map_or(Partner::STILL, |(h, body)| {
                // None of them brakes; one whose motion is not finite is taken at rest.
                match self.movers.motion(h, body, self.gravity) {
                    Some((velocity, angular_velocity, accel)) => Partner {
                        velocity,
                        angular_velocity,
                        centre: body.center_of_mass(),
                        accel,
                        ..Partner::STILL
                    },
                    None => Partner::STILL,
                }
            })
    }
}
