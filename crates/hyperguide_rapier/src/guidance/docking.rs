//! The docking stage: each docking body's goal from its station's pose and motion, and,
//! once the pairs are measured, the pairs between docking faces that may touch.

use glam::Vec3;
use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};
use rapier3d::geometry::ColliderSet;

use super::Guidance;
use super::pairs::PairOutcome;
use super::settings::validate_goal;
use crate::docking::{Docking, DockingPhase, DockingReport, DockingState};
use crate::error::{GuidanceError, ParameterScope};

impl Guidance {
    /// Docks a guided body: its goal becomes `docking`'s port on the station, approached
    /// along the corridor, with the station's motion as feed-forward, and the two docking
    /// faces may touch at the end (see [`Docking`] and SPEC §13). A later
    /// [`Guidance::set_goal`], [`Guidance::move_goal`] or registration ends the docking.
    ///
    /// # Errors
    /// [`GuidanceError::NotGuided`], [`GuidanceError::UnknownBody`] for the station,
    /// [`GuidanceError::DockingWithItself`], [`GuidanceError::DockingCollider`] when the
    /// collider of a face cannot be told, or [`GuidanceError::Parameter`] naming a bad
    /// field of `docking`.
    pub fn dock(
        &mut self,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        handle: RigidBodyHandle,
        docking: Docking,
    ) -> Result<(), GuidanceError> {
        let i = self.guided_index(handle)?;
        if docking.station == handle {
            return Err(GuidanceError::DockingWithItself(handle));
        }
        let station = bodies
            .get(docking.station)
            .ok_or(GuidanceError::UnknownBody(docking.station))?;
        let body = bodies
            .get(handle)
            .ok_or(GuidanceError::UnknownBody(handle))?;
        docking
            .validate()
            .map_err(|source| GuidanceError::Parameter {
                scope: ParameterScope::Body(handle),
                context: "docking",
                source,
            })?;
        let carriers = docking.colliders((handle, body), station, colliders)?;
        let guided = &mut self.bodies[i];
        guided.docking = Some(DockingState::new(docking, carriers));
        self.maybe_docking = true;
        guided.escape.reset();
        // Its goal is a contact, by design.
        guided.goal_block = None;
        Ok(())
    }

    /// Ends a body's docking; it holds its current goal. Returns whether it was docking.
    ///
    /// # Errors
    /// [`GuidanceError::NotGuided`].
    pub fn undock(&mut self, handle: RigidBodyHandle) -> Result<bool, GuidanceError> {
        let i = self.guided_index(handle)?;
        Ok(self.bodies[i].docking.take().is_some())
    }

    /// The docking figures of a docking body, as of the last step.
    #[must_use]
    pub fn docking(&self, handle: RigidBodyHandle) -> Option<&DockingReport> {
        let i = *self.index.get(handle.0)?;
        self.bodies[i].docking.as_ref().map(|d| &d.report)
    }

    /// Each docking body's goal for this step, from its station where it stands now. A
    /// station that is gone leaves its body holding the last goal, at rest, reported as
    /// [`DockingPhase::StationLost`].
    pub(super) fn update_docking(&mut self, bodies: &RigidBodySet, dt: f32) {
        if !self.maybe_docking {
            return;
        }
        let time = self.elapsed;
        let mut docking = false;
        for guided in &mut self.bodies {
            let Some(state) = &mut guided.docking else {
                continue;
            };
            docking = true;
            if state.report.phase == DockingPhase::StationLost {
                continue;
            }
            let was = state.report.phase;
            // A station that is gone, or whose state gives no finite goal, is lost: the
            // body holds its last goal rather than chase a NaN.
            let planned = match (bodies.get(guided.handle), bodies.get(state.docking.station)) {
                (Some(body), Some(station)) => {
                    let goal = state.plan(body, station, time, dt);
                    validate_goal(guided.handle, &goal).map_err(|_| "is not finite")
                }
                _ => Err("is gone"),
            };
            let goal = match planned {
                Ok(goal) => goal,
                Err(why) => {
                    log::warn!(
                        "hyperguide: the station of docking body {:?} {why}; it holds its last goal",
                        guided.handle
                    );
                    state.report.phase = DockingPhase::StationLost;
                    state.report.contact_allowed = false;
                    let goal = &mut guided.goal;
                    (goal.velocity, goal.acceleration) = (Vec3::ZERO, Vec3::ZERO);
                    (goal.angular_velocity, goal.angular_acceleration) = (Vec3::ZERO, Vec3::ZERO);
                    continue;
                }
            };
            guided.goal = goal;
            if was == DockingPhase::Approach && state.report.phase != DockingPhase::Approach {
                // In the corridor, the route is the corridor.
                guided.escape.reset();
            }
        }
        self.maybe_docking = docking;
    }

    /// Marks the measured pair of the colliders that carry a docking body's face and its
    /// station's port, when its witness points lie on the two faces and the docking allows
    /// contact: nothing pushes, guards or turns it, and the report counts it apart.
    pub(super) fn exempt_docking_pairs(&mut self, bodies: &RigidBodySet) {
        if !self.maybe_docking {
            return;
        }
        let (neighbours, slots) = (&self.neighbours, &mut self.pair_slots);
        for (i, guided) in self.bodies.iter().enumerate() {
            let Some(state) = &guided.docking else {
                continue;
            };
            if !state.report.contact_allowed {
                continue;
            }
            let docking = &state.docking;
            let (Some(body), Some(station)) =
                (bodies.get(guided.handle), bodies.get(docking.station))
            else {
                continue;
            };
            for &(k, second) in neighbours.pairs_of(i) {
                let pair = &neighbours.pairs[k];
                let (mine, other) = if second {
                    (pair.collider2, pair.collider1)
                } else {
                    (pair.collider1, pair.collider2)
                };
                let slot = &mut slots[k];
                let PairOutcome::Within(separation) = slot.outcome else {
                    continue;
                };
                if (mine, other) != (state.face_collider, state.port_collider) {
                    continue;
                }
                let (mine, theirs) = if second {
                    (separation.witness2, separation.witness1)
                } else {
                    (separation.witness1, separation.witness2)
                };
                if docking.faces_meet(body, station, mine, theirs) {
                    slot.outcome = PairOutcome::Docking(separation.distance);
                    (slot.force, slot.energy) = (Vec3::ZERO, 0.0);
                }
            }
        }
    }
}
