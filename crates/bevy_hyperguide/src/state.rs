//! The plugin's resources: the rapier guidance with its entity ↔ handle bookkeeping, and
//! the docking's.

use std::collections::{HashMap, HashSet};

use bevy::prelude::*;
use bevy_rapier3d::rapier::prelude::RigidBodyHandle;
use hyperguide_rapier::Guidance;

/// The rapier adapter's guidance for the default rapier context, and the entity ↔ handle
/// bookkeeping around it.
#[derive(Resource)]
pub struct GuidanceState {
    pub(crate) guidance: Guidance,
    pub(crate) entities: HashMap<RigidBodyHandle, Entity>,
    handles: HashMap<Entity, RigidBodyHandle>,
    pub(crate) converged: HashSet<Entity>,
    pub(crate) stalled: HashSet<Entity>,
    /// Whether the guidance stepped this run of the schedule (not while physics is paused).
    pub(crate) stepped: bool,
}

impl GuidanceState {
    pub(crate) fn new(guidance: Guidance) -> Self {
        Self {
            guidance,
            entities: HashMap::new(),
            handles: HashMap::new(),
            converged: HashSet::new(),
            stalled: HashSet::new(),
            stepped: false,
        }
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
        self.converged.remove(&entity);
        self.stalled.remove(&entity);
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
        self.converged.remove(&entity);
        self.stalled.remove(&entity);
        old
    }
}

/// Which entities have docked, and which `DockWith`s were rejected (until they change).
#[derive(Resource, Default)]
pub(crate) struct DockingBook {
    pub docked: HashSet<Entity>,
    pub rejected: HashSet<Entity>,
}

impl DockingBook {
    /// Forgets an entity that is no longer guided.
    pub fn forget(&mut self, entity: Entity) {
        self.docked.remove(&entity);
        self.rejected.remove(&entity);
    }
}
