//! The command before the safety filter: the corrected Eq. 15 toward the goal (or the
//! escape's sub-goal), gravity compensation, the actuator limits, and the deflection
//! within what the limits leave.

use glam::Vec3;
use hyperguide_field::{Actuation, Deflection, Goal};

use super::super::GuidedBody;
use super::super::snapshot::Snapshot;
use super::Push;

/// The command of one body, before the safety filter.
pub(super) struct Command {
    /// The wrench within the actuator limits, with the deflection.
    pub actuation: Actuation,
    /// The body's weight, N (what gravity does to it, compensated or not).
    pub weight: Vec3,
    /// The deflection turned the body.
    pub deflecting: bool,
}

pub(super) fn command(guided: &GuidedBody, snap: &Snapshot, push: &Push, gravity: Vec3) -> Command {
    let (state, mass, goal) = (&snap.state, &snap.mass, &guided.goal);
    let settings = &guided.settings;
    // A sub-goal is a waypoint: it does not move, but the attitude goal still turns.
    let target = guided.escape.sub_goal().map_or(*goal, |position| Goal {
        position,
        velocity: Vec3::ZERO,
        acceleration: Vec3::ZERO,
        ..*goal
    });
    let law = settings.gains.command(state, mass, &target, &push.wrench);
    let mut wrench = law.wrench(state, mass, snap.gyroscopic);
    let weight = mass.mass * snap.gravity_scale * gravity;
    if settings.gravity_compensation {
        wrench.force -= weight;
    }
    let mut actuation = settings.limits.apply(wrench);
    // The deflection is saturated on its own, within the force the limits leave: scaled,
    // it stays normal to ė and does no work.
    let e_dot = state.velocity - target.velocity;
    let deflection = Deflection::acceleration(push.turn, e_dot, settings.gains.max_accel());
    let budget = (settings.limits.max_force - actuation.wrench.force.length()).max(0.0);
    let deflecting = deflection != Vec3::ZERO;
    if deflecting {
        actuation.wrench.force += (mass.mass * deflection).clamp_length_max(budget);
    }
    Command {
        actuation,
        weight,
        deflecting,
    }
}
