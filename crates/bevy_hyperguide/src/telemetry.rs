//! What the plugin publishes: the latest step report, and what happened to a body, each as
//! a buffered message (`MessageReader`) and as an entity event for observers (`On<…>`,
//! globally or on the entity).

use std::time::Duration;

use bevy::prelude::*;
use hyperguide_rapier::{BodyReport, DropReason, StepReport};

/// The latest guidance step, with rapier handles translated to entities.
#[derive(Resource, Clone, Debug, Default)]
pub struct GuidanceTelemetry {
    /// The adapter's report of the latest step (rapier handles).
    pub report: StepReport,
    /// The entity of each of `report.bodies`, in the same order (`None` for a body the
    /// plugin knows no entity of). [`GuidanceTelemetry::bodies`] pairs them up.
    pub entities: Vec<Option<Entity>>,
    /// The entities of the closest pair, when both are known (an obstacle collider without
    /// an entity is `None`).
    pub closest_pair: Option<(Entity, Option<Entity>)>,
    /// Physics steps guided so far.
    pub steps: u64,
    /// The wall-clock time of the adapter's latest step (`Guidance::step`), without the
    /// plugin's own systems around it.
    pub step_time: Duration,
}

impl GuidanceTelemetry {
    /// Each guided entity with its report, in the order of `report.bodies`.
    pub fn bodies(&self) -> impl Iterator<Item = (Entity, &BodyReport)> {
        self.entities
            .iter()
            .zip(&self.report.bodies)
            .filter_map(|(entity, report)| Some(((*entity)?, report)))
    }

    /// The report of one guided entity (a linear search).
    #[must_use]
    pub fn body(&self, entity: Entity) -> Option<&BodyReport> {
        self.bodies().find(|(e, _)| *e == entity).map(|(_, r)| r)
    }
}

/// A guided body reached its goal (within tolerance and at rest).
#[derive(Message, EntityEvent, Clone, Copy, Debug, PartialEq, Eq)]
pub struct BodyConverged(pub Entity);

/// A docking entity docked: its face met the port within the arrival criteria (see
/// [`DockWith`](crate::DockWith)).
#[derive(Message, EntityEvent, Clone, Copy, Debug, PartialEq, Eq)]
pub struct BodyDocked(pub Entity);

/// A guided body stalled in a local minimum of the field, away from its goal.
#[derive(Message, EntityEvent, Clone, Copy, Debug, PartialEq, Eq)]
pub struct BodyStalled(pub Entity);

/// A guided body's goal cannot be reached: its shape at the goal overlaps a fixed
/// collider, or comes within the safety margin of another guided body's shape at that
/// body's goal (`hyperguide_rapier::GoalBlock`). Sent once when the guidance finds it; the
/// goal is kept, and the body goes as near as it safely can. Its status reads
/// [`GuidancePhase::Blocked`](crate::GuidancePhase::Blocked) until its goal changes.
#[derive(Message, EntityEvent, Clone, Copy, Debug, PartialEq, Eq)]
pub struct GoalBlocked {
    /// The entity.
    pub entity: Entity,
    /// What blocks it: the fixed collider's entity, or the other guided entity (`None` if
    /// it has none).
    pub by: Option<Entity>,
}

/// A [`GuidancePath`](crate::GuidancePath) entity passed waypoint `index` (the last one
/// when it finishes a path that holds).
#[derive(Message, EntityEvent, Clone, Copy, Debug, PartialEq, Eq)]
pub struct WaypointReached {
    /// The entity.
    pub entity: Entity,
    /// The waypoint's index in the path.
    pub index: usize,
}

/// A guided entity left guidance without the user removing its goal: despawned, its rigid
/// body removed, non-finite, or no longer dynamic.
#[derive(Message, EntityEvent, Clone, Copy, Debug, PartialEq, Eq)]
pub struct GuidanceDropped {
    /// The entity.
    pub entity: Entity,
    /// Why.
    pub reason: DropReason,
}

/// A `GuidanceGoal` could not be used: the entity has no dynamic rigid body, or the goal,
/// gains or limits are invalid. The entity is not guided until the cause is fixed.
#[derive(Message, EntityEvent, Clone, Debug, PartialEq)]
pub struct GuidanceRejected {
    /// The entity.
    pub entity: Entity,
    /// What is wrong, naming the field and value.
    pub error: String,
}

/// A [`GoalFollows`](crate::GoalFollows) entity's target was despawned, or no longer has a
/// pose. The follower holds its last goal, at rest, and its `GoalFollows` is removed.
#[derive(Message, EntityEvent, Clone, Copy, Debug, PartialEq, Eq)]
pub struct FollowTargetLost {
    /// The follower.
    pub entity: Entity,
    /// The target it followed.
    pub target: Entity,
}

/// Writes `event` as a message and triggers it for observers.
pub(crate) fn announce<E>(messages: &mut MessageWriter<E>, commands: &mut Commands, event: E)
where
    E: Message + Clone + for<'t> EntityEvent<Trigger<'t>: Default>,
{
    messages.write(event.clone());
    commands.trigger(event);
}
