//! Registering guided entities: new and changed goals, gains, limits and gravity
//! compensation go to the guidance; removed goals leave it.

use bevy::ecs::entity::{Entities, EntityHashSet};
use bevy::ecs::query::ROQueryItem;
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy_rapier3d::plugin::context::{DefaultRapierContext, RapierRigidBodySet};
use bevy_rapier3d::prelude::RapierRigidBodyHandle;
use bevy_rapier3d::rapier::prelude::RigidBodySet;
use hyperguide_rapier::{BodySettings, DropReason, GuidanceError, centre_of_mass_goal};

use crate::components::{
    GravityCompensation, GuidanceGains, GuidanceGoal, GuidanceInfluence, GuidanceLimits,
    GuidancePriority, GuidanceStatus,
};
use crate::follow::GoalFollows;
use crate::path::GuidancePath;
use crate::state::{DockingBook, GuidanceState};
use crate::telemetry::{GuidanceDropped, GuidanceRejected, announce};

/// What registering an entity reads of it.
type GoalData = (
    Entity,
    &'static GuidanceGoal,
    Option<&'static RapierRigidBodyHandle>,
    Option<&'static GuidanceGains>,
    Option<&'static GuidanceLimits>,
    Option<&'static GuidancePriority>,
    Option<&'static GuidanceInfluence>,
    Has<GravityCompensation>,
    Has<GoalFollows>,
    Has<GuidancePath>,
);

type GoalQuery<'w, 's> = Query<'w, 's, GoalData>;

/// One row of [`GoalQuery`].
type GoalRow<'a> = ROQueryItem<'a, 'a, GoalData>;

type ChangedGoals = Or<(Changed<GuidanceGoal>, ChangedSettings)>;

/// A settings component given or changed, or a new rapier body: the entity registers
/// afresh (its settings built from its components and compared).
type ChangedSettings = Or<(
    Changed<GuidanceGains>,
    Changed<GuidanceLimits>,
    Changed<GuidancePriority>,
    Changed<GuidanceInfluence>,
    Added<GravityCompensation>,
    Added<RapierRigidBodyHandle>,
)>;

/// What registration reports.
#[derive(SystemParam)]
pub(crate) struct RegisterMessages<'w, 's> {
    rejected: MessageWriter<'w, GuidanceRejected>,
    dropped: MessageWriter<'w, GuidanceDropped>,
    commands: Commands<'w, 's>,
}

impl RegisterMessages<'_, '_> {
    /// Reports a rejected goal; the entity's status goes back to pending.
    fn rejected(&mut self, event: GuidanceRejected) {
        self.commands
            .entity(event.entity)
            .insert(GuidanceStatus::default());
        announce(&mut self.rejected, &mut self.commands, event);
    }

    fn dropped(&mut self, event: GuidanceDropped) {
        announce(&mut self.dropped, &mut self.commands, event);
    }
}

/// The entities whose guidance changed this run.
#[derive(SystemParam)]
pub(crate) struct GoalChanges<'w, 's> {
    goals: GoalQuery<'w, 's>,
    changed: Query<'w, 's, GoalData, (With<GuidanceGoal>, ChangedGoals)>,
    changed_settings: Query<'w, 's, Entity, (With<GuidanceGoal>, ChangedSettings)>,
    removed_goals: RemovedComponents<'w, 's, GuidanceGoal>,
    /// A settings component removed: the entity goes back to the plugin's default.
    removed_settings: RemovedSettings<'w, 's>,
    /// This run's entities whose settings may differ from those they were registered
    /// with. Kept, as `removed` is, so that steady runs do not allocate.
    resettled: Local<'s, EntityHashSet>,
    /// This run's entities that lost a settings component.
    removed: Local<'s, Vec<Entity>>,
}

/// The settings components removed since the last run.
#[derive(SystemParam)]
pub(crate) struct RemovedSettings<'w, 's> {
    compensation: RemovedComponents<'w, 's, GravityCompensation>,
    gains: RemovedComponents<'w, 's, GuidanceGains>,
    limits: RemovedComponents<'w, 's, GuidanceLimits>,
    priority: RemovedComponents<'w, 's, GuidancePriority>,
    influence: RemovedComponents<'w, 's, GuidanceInfluence>,
}

impl RemovedSettings<'_, '_> {
    fn read(&mut self) -> impl Iterator<Item = Entity> + '_ {
        self.compensation
            .read()
            .chain(self.gains.read())
            .chain(self.limits.read())
            .chain(self.priority.read())
            .chain(self.influence.read())
    }
}

pub(crate) fn register_goals(
    mut state: ResMut<GuidanceState>,
    mut book: ResMut<DockingBook>,
    mut context: Query<&mut RapierRigidBodySet, With<DefaultRapierContext>>,
    mut changes: GoalChanges,
    entities: &Entities,
    mut messages: RegisterMessages,
) {
    let Ok(mut set) = context.single_mut() else {
        return;
    };
    let (state, book) = (&mut *state, &mut *book);
    for entity in changes.removed_goals.read() {
        let Some(handle) = state.forget(entity) else {
            continue;
        };
        book.forget(entity);
        // The body may already be gone (despawned with its entity); that is fine.
        let _ = state.guidance_mut().remove(&mut set.bodies, handle);
        if entities.contains(entity) {
            // No longer guided: no status.
            messages
                .commands
                .entity(entity)
                .try_remove::<GuidanceStatus>();
        } else {
            warn!("guided entity {entity} was despawned; its guidance stopped");
            messages.dropped(GuidanceDropped {
                entity,
                reason: DropReason::Removed,
            });
        }
    }
    // An entity registered under its body keeps the settings it was registered with
    // until a settings component is given, changed or removed: in a frame that changes
    // only goals (the common one), its settings are neither rebuilt nor compared.
    let (resettled, removed) = (&mut *changes.resettled, &mut *changes.removed);
    removed.clear();
    removed.extend(changes.removed_settings.read());
    resettled.clear();
    resettled.extend(&changes.changed_settings);
    resettled.extend(removed.iter().copied());
    for row in &changes.changed {
        let resettles = !resettled.is_empty() && resettled.contains(&row.0);
        register(state, book, &mut set.bodies, row, resettles, &mut messages);
    }
    for &entity in removed.iter() {
        if let Ok(row) = changes.goals.get(entity) {
            register(state, book, &mut set.bodies, row, true, &mut messages);
        }
    }
}

/// Registers one entity, gives it its new goal, or reports why it cannot be guided. Its
/// settings are built from its components only if it `resettles` (see
/// [`ChangedSettings`]), to be compared with the guidance's, or if it registers afresh.
fn register(
    state: &mut GuidanceState,
    book: &mut DockingBook,
    bodies: &mut RigidBodySet,
    (entity, goal, handle, gains, limits, priority, influence, compensation, follows, on_path): GoalRow<
        '_,
    >,
    resettles: bool,
    messages: &mut RegisterMessages,
) {
    let Some(&RapierRigidBodyHandle(handle)) = handle else {
        let error = "the entity has no rapier rigid body (add a dynamic `RigidBody`)".to_owned();
        warn!("GuidanceGoal on {entity} ignored: {error}");
        messages.rejected(GuidanceRejected { entity, error });
        return;
    };
    // A goal that a target or a path moves moves on, without starting over.
    let follows = follows || on_path;
    let settings = |defaults: &BodySettings| BodySettings {
        gains: gains.map_or(defaults.gains, |g| g.0),
        limits: limits.map_or(defaults.limits, |l| l.0),
        gravity_compensation: compensation,
        priority: priority.map_or(defaults.priority, |p| p.0),
        influence: influence.map_or(defaults.influence, |d| Some(d.0)),
    };
    let defaults = &state.guidance().config().default_settings;
    // Only the goal changed: a followed goal moves on, one set by hand starts over.
    let goal_only = state.handle(entity) == Some(handle)
        && (!resettles || state.guidance().settings(handle) == Some(&settings(defaults)));
    let guidance = state.guidance_mut();
    let mut unchanged = false;
    let outcome = match bodies.get(handle) {
        None => Err(GuidanceError::UnknownBody(handle)),
        Some(body) => {
            let goal = centre_of_mass_goal(body, goal.as_goal());
            // A write of the goal it has (bevy's change detection sees any write) is no
            // new goal: starting over every frame would drop the escape's route and keep
            // a stuck body from ever being reported stalled. It is compared as the
            // guidance keeps it, its rotation normalised as `Goal::validate` does.
            unchanged = goal_only && guidance.goal(handle) == Some(&goal.with_unit_rotation());
            match (goal_only, follows) {
                _ if unchanged => Ok(()),
                (true, true) => guidance.move_goal(handle, goal),
                (true, false) => guidance.set_goal(handle, goal),
                (false, _) => {
                    let settings = settings(&guidance.config().default_settings);
                    guidance.register_with(bodies, handle, goal, settings)
                }
            }
        }
    };
    match outcome {
        Ok(()) if unchanged || (goal_only && follows) => {}
        // The same body, started over toward a new goal: nothing to re-map.
        Ok(()) if goal_only => state.start_over(entity),
        Ok(()) => {
            // Re-added under a new handle (its rapier body was replaced): the old handle is
            // no longer this entity's, and must not be guided or dropped in its name.
            if let Some(old) = state.remember(entity, handle)
                && old != handle
            {
                let _ = state.guidance_mut().remove(bodies, old);
            }
        }
        Err(error) => {
            // A body that was guided and now cannot be (e.g. made kinematic) stops.
            if let Some(old) = state.forget(entity) {
                book.forget(entity);
                let _ = state.guidance_mut().remove(bodies, old);
            }
            warn!("GuidanceGoal on {entity} rejected: {error}");
            messages.rejected(GuidanceRejected {
                entity,
                error: error.to_string(),
            });
        }
    }
}
