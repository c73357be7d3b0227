//! `From` conversions for poses, goals and wrenches held in nalgebra types (the
//! `nalgebra` feature), so that robotics code that keeps its poses as `Isometry3<f32>`
//! hands them to the law without writing a conversion.
//!
//! They go through nalgebra's own glam 0.32 conversions (`convert-glam032`), so the
//! quaternion conventions (`w` first in nalgebra, last in glam) are nalgebra's, not ours.
//!
//! ```
//! use hyperguide_field::{BodyState, Goal, Wrench};
//! use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
//!
//! let dock = Isometry3::from_parts(
//!     Translation3::new(4.0, 0.0, -2.0),
//!     UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.5),
//! );
//! // A static goal at the pose, or one that moves and turns with its feed-forward.
//! let goal = Goal::from(dock);
//! let moving = Goal::moving(&dock, &Vector3::new(0.1, 0.0, 0.0), &Vector3::new(0.0, 0.05, 0.0));
//! assert_eq!(goal.position, glam::Vec3::new(4.0, 0.0, -2.0));
//! assert_eq!(moving.rotation, goal.rotation);
//!
//! // A body's state from its nalgebra pose and velocities; back to a pose.
//! let state = BodyState::from_nalgebra(&dock, &Vector3::zeros(), &Vector3::zeros());
//! assert_eq!(Isometry3::from(state), dock);
//!
//! // A wrench as the (force, torque) pair a nalgebra-based engine takes.
//! let (force, torque): (Vector3<f32>, Vector3<f32>) = Wrench::default().into();
//! assert_eq!(force + torque, Vector3::zeros());
//! ```

use glam::{Quat, Vec3};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use crate::actuation::{AccelerationCommand, Wrench};
use crate::body::{BodyState, Goal};

fn pose(isometry: &Isometry3<f32>) -> (Vec3, Quat) {
    (*isometry).into()
}

impl Goal {
    /// A goal at `pose`, moving at `velocity` and turning at `angular_velocity` (world
    /// frame, m/s and rad/s), with no acceleration.
    #[must_use]
    pub fn moving(
        pose: &Isometry3<f32>,
        velocity: &Vector3<f32>,
        angular_velocity: &Vector3<f32>,
    ) -> Self {
        Self {
            velocity: (*velocity).into(),
            angular_velocity: (*angular_velocity).into(),
            ..Self::from(*pose)
        }
    }
}

/// A static goal at the pose.
impl From<Isometry3<f32>> for Goal {
    fn from(isometry: Isometry3<f32>) -> Self {
        let (position, rotation) = pose(&isometry);
        Self::at(position, rotation)
    }
}

/// A static goal at the position and attitude.
impl From<(Vector3<f32>, UnitQuaternion<f32>)> for Goal {
    fn from((position, rotation): (Vector3<f32>, UnitQuaternion<f32>)) -> Self {
        Self::at(position.into(), rotation.into())
    }
}

/// The goal's pose.
impl From<Goal> for Isometry3<f32> {
    fn from(goal: Goal) -> Self {
        (goal.position, goal.rotation).into()
    }
}

impl BodyState {
    /// The state of a body at `pose` with linear and angular velocities `linvel` and
    /// `angvel` (world frame, m/s and rad/s).
    #[must_use]
    pub fn from_nalgebra(
        pose: &Isometry3<f32>,
        linvel: &Vector3<f32>,
        angvel: &Vector3<f32>,
    ) -> Self {
        Self {
            velocity: (*linvel).into(),
            angular_velocity: (*angvel).into(),
            ..Self::from(*pose)
        }
    }
}

/// A body at rest at the pose.
impl From<Isometry3<f32>> for BodyState {
    fn from(isometry: Isometry3<f32>) -> Self {
        let (position, rotation) = pose(&isometry);
        Self::at_rest(position, rotation)
    }
}

/// The body's pose.
impl From<BodyState> for Isometry3<f32> {
    fn from(state: BodyState) -> Self {
        (state.position, state.rotation).into()
    }
}

/// `(force, torque)`, N and N·m.
impl From<Wrench> for (Vector3<f32>, Vector3<f32>) {
    fn from(wrench: Wrench) -> Self {
        (wrench.force.into(), wrench.torque.into())
    }
}

/// From `(force, torque)`, N and N·m.
impl From<(Vector3<f32>, Vector3<f32>)> for Wrench {
    fn from((force, torque): (Vector3<f32>, Vector3<f32>)) -> Self {
        Self {
            force: force.into(),
            torque: torque.into(),
        }
    }
}

/// `(linear, angular)` accelerations, m/s² and rad/s².
impl From<AccelerationCommand> for (Vector3<f32>, Vector3<f32>) {
    fn from(command: AccelerationCommand) -> Self {
        (command.linear.into(), command.angular.into())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Translation3};

    use super::*;

    /// A nalgebra pose, converted and used, moves points exactly as nalgebra moves them:
    /// the conventions (quaternion order, the direction of the rotation) survive.
    #[test]
    fn poses_keep_their_meaning_both_ways() {
        let rotation = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
        let iso = Isometry3::from_parts(Translation3::new(1.0, -2.0, 3.5), rotation);
        let goal = Goal::from(iso);
        let point = Point3::new(0.4, 0.1, -0.7);
        let by_nalgebra = iso * point;
        let by_glam = goal.position + goal.rotation * Vec3::new(point.x, point.y, point.z);
        let expected = Vec3::new(by_nalgebra.x, by_nalgebra.y, by_nalgebra.z);
        assert!(
            by_glam.abs_diff_eq(expected, 1e-5),
            "{by_glam} vs {expected}"
        );
        let back = Isometry3::from(goal);
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-5);
        assert_eq!(Goal::from((iso.translation.vector, rotation)), goal);

        let state = BodyState::from_nalgebra(
            &iso,
            &Vector3::new(0.1, 0.2, 0.3),
            &Vector3::new(-0.3, 0.0, 0.5),
        );
        assert_eq!(state.velocity, Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(state.angular_velocity, Vec3::new(-0.3, 0.0, 0.5));
        assert_eq!(Isometry3::from(state), back);
        assert_eq!(BodyState::from(iso).velocity, Vec3::ZERO);
    }

    #[test]
    fn wrenches_and_commands_keep_their_components() {
        let wrench = Wrench::from((Vector3::new(1.0, 2.0, 3.0), Vector3::new(-4.0, 5.0, -6.0)));
        assert_eq!(wrench.force, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(wrench.torque, Vec3::new(-4.0, 5.0, -6.0));
        let (force, torque): (Vector3<f32>, Vector3<f32>) = wrench.into();
        assert_eq!((force.y, torque.z), (2.0, -6.0));
        let command = AccelerationCommand {
            linear: Vec3::X,
            angular: Vec3::Z,
        };
        let (linear, angular): (Vector3<f32>, Vector3<f32>) = command.into();
        assert_eq!((linear, angular), (Vector3::x(), Vector3::z()));
        let moving = Goal::moving(&Isometry3::identity(), &Vector3::x(), &Vector3::y());
        assert_eq!(
            (moving.velocity, moving.angular_velocity),
            (Vec3::X, Vec3::Y)
        );
    }
}
