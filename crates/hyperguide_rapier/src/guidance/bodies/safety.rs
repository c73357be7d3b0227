//! The safety filter, last: it may override the command, force and torque, to keep every
//! pair able to stop (SPEC §11).

use glam::Vec3;
use hyperguide_field::{Safety, Wrench};

use super::super::settings::BodySettings;
use super::super::snapshot::Snapshot;
use super::Push;

/// What the filter made of one body's command.
pub(super) struct Filtered {
    /// The filtered wrench; the command itself when the filter is not `active`.
    pub wrench: Wrench,
    /// The filter changed the command.
    pub active: bool,
    /// Not every constraint could be met.
    pub infeasible: bool,
    /// The gyroscopic term rapier adds, `ω × Iω` (zero when the body does not integrate
    /// it), N·m.
    pub gyroscopic: Vec3,
    /// See [`BodyReport::under_actuated`](crate::BodyReport::under_actuated).
    pub under_actuated: bool,
}

/// Filters a body's `command`, for a body that brakes with `braking` m/s² (see
/// [`Snapshot::braking`]). Each constraint's bias is what its witness point does with no
/// command: the spin, the gyroscopic term (rapier adds `-ω × Iω` when the body integrates
/// it), its drift (gravity, the user's force and torque, damping; [`Snapshot::drift`]),
/// less an unguided partner's acceleration.
pub(super) fn filter(
    settings: &BodySettings,
    snap: &Snapshot,
    push: &mut Push,
    command: Wrench,
    braking: f32,
    (gravity, dt): (Vec3, f32),
) -> Filtered {
    let (state, mass) = (&snap.state, &snap.mass);
    let w = state.angular_velocity;
    let gyroscopic = if snap.gyroscopic {
        w.cross(mass.world_inertia * w)
    } else {
        Vec3::ZERO
    };
    let drift = snap.drift(gravity, gyroscopic, dt);
    for (c, witness) in push.safety.iter_mut().zip(&push.witnesses) {
        let arm = witness.arm;
        let bias =
            drift.angular.cross(arm) + w.cross(w.cross(arm)) + drift.linear - witness.partner_accel;
        // The damping scales the command's acceleration as it does the drift's (the
        // torque's part is taken at the linear scale).
        c.bound = (c.bound - c.normal.dot(bias)) / drift.linear_scale;
    }
    let filtered = Safety::filter(
        command.force / mass.mass,
        command.torque,
        &push.safety,
        settings.limits.max_force / mass.mass,
        settings.limits.max_torque,
    );
    Filtered {
        wrench: if filtered.active {
            Wrench {
                force: mass.mass * filtered.accel,
                torque: filtered.torque,
            }
        } else {
            command
        },
        active: filtered.active,
        infeasible: filtered.infeasible,
        gyroscopic,
        // Its gains ask for more than its actuators give beyond holding it up and against
        // the user's force, or they give nothing at all to brake with.
        under_actuated: braking <= 0.0 || settings.gains.max_accel() > braking,
    }
}
