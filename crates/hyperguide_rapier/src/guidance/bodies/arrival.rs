//! How far a body is from its goal, whether it has arrived, and whether it may sleep.

use hyperguide_field::{error_angle, error_quaternion, relative_angular_velocity};

use super::super::GuidedBody;
use super::super::settings::Tolerances;
use super::super::snapshot::Snapshot;

/// A body may fall asleep once its errors are below this fraction of its tolerances, or
/// once f32 can no longer resolve its motion toward the goal (see [`judge`]).
const SETTLED_FRACTION: f32 = 0.1;

/// One body's errors, and what they say.
pub(super) struct Arrival {
    pub position_error: f32,
    pub attitude_error_deg: f32,
    pub speed: f32,
    pub angular_speed: f32,
    /// Within its tolerances and at rest.
    pub converged: bool,
    /// Converged, and no closer to settle: it may sleep.
    pub settled: bool,
}

pub(super) fn judge(
    guided: &GuidedBody,
    snap: &Snapshot,
    tolerances: &Tolerances,
    substep_dt: f32,
) -> Arrival {
    let (state, goal) = (&snap.state, &guided.goal);
    let position_error = state.position.distance(goal.position);
    let q_e = error_quaternion(state.rotation, goal.rotation);
    let attitude_error_deg = error_angle(q_e).to_degrees();
    let speed = (state.velocity - goal.velocity).length();
    let angular_speed =
        relative_angular_velocity(state.angular_velocity, q_e, goal.angular_velocity).length();
    let at_rest = speed <= tolerances.speed && angular_speed <= tolerances.angular_speed;
    let converged = at_rest
        && position_error <= tolerances.position
        && attitude_error_deg <= tolerances.attitude_deg;
    // rapier would otherwise freeze a body asleep at the edge of its tolerances. Far from
    // the origin a converged body can stop short of a tenth of its tolerance: once its
    // displacement per substep is below half the f32 spacing of its coordinates, rapier's
    // integrator no longer moves it. It is settled then too.
    let resolution = f32::EPSILON * state.position.abs().max_element();
    let settled = converged
        && ((position_error <= SETTLED_FRACTION * tolerances.position
            && attitude_error_deg <= SETTLED_FRACTION * tolerances.attitude_deg)
            || speed * substep_dt <= resolution);
    Arrival {
        position_error,
        attitude_error_deg,
        speed,
        angular_speed,
        converged,
        settled,
    }
}
