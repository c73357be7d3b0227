//! The plugin's resources: the rapier guidance with its entity ↔ handle bookkeeping, and
//! the docking's.

use std::sync::Arc;
use std::time::Duration;

use bevy::ecs::entity::{EntityHashMap, EntityHashSet};
use bevy::platform::collections::{HashMap, HashSet};
use bevy::prelude::*;
use bevy_rapier3d::rapier::prelude::{ColliderHandle, RigidBodyHandle};
use hyperguide_rapier::{Deflection, Escape, Guidance, GuidanceConfig, Safety, Tolerances};

/// A user filter on obstacle colliders, shared: `false` ignores the collider.
pub type SharedObstacleFilter = Arc<hyperguide_rapier::ObstacleFilter>;

/// The rapier adapter's guidance for the default rapier context, and the entity ↔ handle
/// bookkeeping around it.
#[derive(Resource)]
pub struct GuidanceState {
    pub(crate) guidance: Guidance,
    pub(crate) entities: HashMap<RigidBodyHandle, Entity>,
    handles: EntityHashMap<RigidBodyHandle>,
    /// Each body of the last report with its entity, in the report's order, mapped again
    /// only where that order changed: a steady frame publishes without hashing.
    pub(crate) report_entities: Vec<(RigidBodyHandle, Option<Entity>)>,
    pub(crate) converged: EntityHashSet,
    pub(crate) stalled: EntityHashSet,
    /// The entities whose goal is blocked, told once.
    pub(crate) blocked: EntityHashSet,
    /// Whether the guidance stepped this run of the schedule (not while physics is paused).
    pub(crate) stepped: bool,
    /// How long the adapter's step took, if it stepped.
    pub(crate) step_time: Duration,
    /// The colliders of entities marked [`IgnoredByGuidance`](crate::IgnoredByGuidance).
    pub(crate) ignored: HashSet<ColliderHandle>,
    filter: Option<SharedObstacleFilter>,
}

impl GuidanceState {
    pub(crate) fn new(guidance: Guidance) -> Self {
        Self {
            guidance,
            entities: HashMap::default(),
            handles: EntityHashMap::default(),
            report_entities: Vec::new(),
            converged: EntityHashSet::default(),
            stalled: EntityHashSet::default(),
            blocked: EntityHashSet::default(),
            stepped: false,
            step_time: Duration::ZERO,
            ignored: HashSet::default(),
            filter: None,
        }
    }

    /// Ignores every obstacle collider for which `filter` returns `false` (on top of the
    /// [`IgnoredByGuidance`](crate::IgnoredByGuidance) entities), from the next step on;
    /// `None` removes it. As `Guidance::with_filter`: a pair of two guided bodies is
    /// ignored when either collider is.
    pub fn set_obstacle_filter(&mut self, filter: Option<SharedObstacleFilter>) {
        self.filter = filter;
        self.apply_filter();
    }

    /// Hands the guidance the filter that the ignored colliders and the user's filter
    /// make together.
    pub(crate) fn apply_filter(&mut self) {
        if self.ignored.is_empty() && self.filter.is_none() {
            self.guidance.set_filter(None);
            return;
        }
        let (ignored, user) = (self.ignored.clone(), self.filter.clone());
        self.guidance
            .set_filter(Some(Box::new(move |handle, collider| {
                !ignored.contains(&handle)
                    && user.as_ref().is_none_or(|keep| keep(handle, collider))
            })));
    }

    /// The underlying rapier guidance (goals, settings, the last report).
    #[must_use]
    pub fn guidance(&self) -> &Guidance {
        &self.guidance
    }

    pub(crate) fn guidance_mut(&mut self) -> &mut Guidance {
        &mut self.guidance
    }

    /// The entity of a guided rapier body.
    #[must_use]
    pub fn entity(&self, handle: RigidBodyHandle) -> Option<Entity> {
        self.entities.get(&handle).copied()
    }

    /// The rapier body of a guided entity.
    #[must_use]
    pub fn handle(&self, entity: Entity) -> Option<RigidBodyHandle> {
        self.handles.get(&entity).copied()
    }

    /// Forgets a guided entity, and returns the handle it had.
    pub(crate) fn forget(&mut self, entity: Entity) -> Option<RigidBodyHandle> {
        let handle = self.handles.remove(&entity)?;
        self.entities.remove(&handle);
        self.report_entities.clear();
        self.converged.remove(&entity);
        self.stalled.remove(&entity);
        self.blocked.remove(&entity);
        Some(handle)
    }

    /// Remembers that `entity` is guided as rapier body `handle`.
    pub(crate) fn remember(
        &mut self,
        entity: Entity,
        handle: RigidBodyHandle,
    ) -> Option<RigidBodyHandle> {
        let old = self.handles.insert(entity, handle);
        if let Some(old) = old.filter(|&old| old != handle) {
            self.entities.remove(&old);
        }
        self.entities.insert(handle, entity);
        self.report_entities.clear();
        self.start_over(entity);
        old
    }

    /// Brings [`GuidanceState::report_entities`] up to the last report: a body whose place
    /// in the report holds the handle it held before keeps its entity (the map from
    /// handles to entities changes only in `remember` and `forget`, which empty it).
    pub(crate) fn map_report(&mut self) {
        let bodies = &self.guidance.report().bodies;
        self.report_entities.truncate(bodies.len());
        for (i, body) in bodies.iter().enumerate() {
            let slot = self.report_entities.get_mut(i);
            if slot
                .as_ref()
                .is_some_and(|(handle, _)| *handle == body.handle)
            {
                continue;
            }
            let mapped = (body.handle, self.entities.get(&body.handle).copied());
            match slot {
                Some(slot) => *slot = mapped,
                None => self.report_entities.push(mapped),
            }
        }
    }

    /// Forgets what was told of `entity` toward its last goal: it has a new one.
    pub(crate) fn start_over(&mut self, entity: Entity) {
        unmark(&mut self.converged, entity);
        unmark(&mut self.stalled, entity);
        unmark(&mut self.blocked, entity);
    }
}

/// Takes `entity` out of `set`. Most of these sets are empty most of the time, and a
/// removal hashes even from an empty set; this runs for every guided entity every frame.
pub(crate) fn unmark(set: &mut EntityHashSet, entity: Entity) {
    if !set.is_empty() {
        set.remove(&entity);
    }
}

/// Which entities have docked, and which `DockWith`s were rejected (until they change).
#[derive(Resource, Default)]
pub(crate) struct DockingBook {
    pub docked: EntityHashSet,
    pub rejected: EntityHashSet,
}

impl DockingBook {
    /// Forgets an entity that is no longer guided.
    pub fn forget(&mut self, entity: Entity) {
        self.docked.remove(&entity);
        self.rejected.remove(&entity);
    }
}

/// The guidance-wide settings a game may change while it runs. Change a field and the
/// plugin hands it to the guidance before its next step; a value the guidance refuses is
/// logged, naming the field, and the resource goes back to what the guidance runs with.
#[derive(Resource, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Resource, Debug, PartialEq, Clone)]
pub struct GuidanceSettings {
    /// The braking-aware safety filter (`Safety::OFF` for the barrier alone).
    pub safety: Safety,
    /// The escape from traps (`Escape::OFF` for the paper's law).
    pub escape: Escape,
    /// The gyroscopic deflection (`Deflection::OFF` for the paper's law).
    pub deflection: Deflection,
    /// Arrival, rest and stall criteria.
    pub tolerances: Tolerances,
}

impl GuidanceSettings {
    /// The settings of a guidance configuration.
    #[must_use]
    pub fn of(config: &GuidanceConfig) -> Self {
        Self {
            safety: config.safety,
            escape: config.escape,
            deflection: config.deflection,
            tolerances: config.tolerances,
        }
    }
}
