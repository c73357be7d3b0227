//! Stepping the guidance between bevy_rapier's sync and its simulation step.

use bevy::platform::time::Instant;
use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{
    DefaultRapierContext, RapierContextColliders, RapierContextSimulation, RapierRigidBodySet,
    SimulationToRenderTime,
};
use bevy_rapier3d::prelude::{
    ExternalForce, RapierConfiguration, RapierRigidBodyHandle, TimestepMode,
};

use crate::components::GuidanceGoal;
use crate::state::GuidanceState;

/// The simulated time that bevy_rapier's coming `step_simulation` covers, as it will
/// compute it, or `None` when it will not step at all. The guidance commands once per run
/// of the schedule, and its command is held for every rapier step of that run.
fn step_dt(mode: TimestepMode, time: &Time, behind: &SimulationToRenderTime) -> Option<f32> {
    match mode {
        TimestepMode::Fixed { dt, .. } => Some(dt),
        TimestepMode::Variable {
            max_dt, time_scale, ..
        } => Some((time.delta_secs() * time_scale).min(max_dt)),
        // bevy_rapier runs one step of `dt · time_scale` (in substeps) for each `dt` of
        // the render time it is behind: zero, one or several per frame.
        TimestepMode::Interpolated { dt, time_scale, .. } => {
            // A step that is not positive never uses up the time behind (bevy_rapier's own
            // loop spins on it): the guidance refuses it, and its report says so.
            if dt.is_nan() || dt <= 0.0 {
                return Some(dt);
            }
            let mut diff = behind.diff + time.delta_secs();
            let mut steps = 0u32;
            while diff > 0.0 {
                steps += 1;
                diff -= dt;
            }
            (steps > 0).then_some(steps as f32 * dt * time_scale)
        }
    }
}

pub(crate) fn guide(
    mut state: ResMut<GuidanceState>,
    mut context: Query<
        (
            &RapierContextSimulation,
            &RapierContextColliders,
            &mut RapierRigidBodySet,
            &RapierConfiguration,
            &SimulationToRenderTime,
        ),
        With<DefaultRapierContext>,
    >,
    mode: Res<TimestepMode>,
    time: Res<Time>,
    reset_by_bevy_rapier: Query<
        &RapierRigidBodyHandle,
        (With<GuidanceGoal>, Changed<ExternalForce>),
    >,
) {
    state.stepped = false;
    let Ok((simulation, colliders, mut set, configuration, behind)) = context.single_mut() else {
        return;
    };
    // bevy_rapier applies a changed `ExternalForce` by resetting the body's forces, which
    // removed the guidance's previous contribution too, whether or not it steps now.
    for handle in &reset_by_bevy_rapier {
        state.guidance_mut().forget_applied(handle.0);
    }
    if !configuration.physics_pipeline_active {
        return;
    }
    let Some(dt) = step_dt(*mode, &time, behind) else {
        return;
    };
    state.stepped = true;
    let mut params = simulation.integration_parameters;
    params.dt = dt;
    let start = Instant::now();
    state.guidance_mut().step(
        &params,
        configuration.gravity,
        &mut set.bodies,
        &colliders.colliders,
        &simulation.broad_phase,
        &simulation.narrow_phase,
    );
    state.step_time = start.elapsed();
}
