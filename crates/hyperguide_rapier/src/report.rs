//! What one guidance step did: the step report.

use rapier3d::prelude::{ColliderHandle, RigidBodyHandle};

/// Why a body left guidance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DropReason {
    /// It is no longer in the `RigidBodySet`.
    Removed,
    /// Its state, or a force or torque on it, became non-finite (rapier quarantines such
    /// bodies).
    NonFinite,
    /// It is no longer dynamic, or lost its mass.
    NotGuidable,
}

/// Why [`Guidance::step`](crate::Guidance::step) stepped nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Refusal {
    /// The step's `dt` was not finite and positive (a paused game gives 0): nothing was
    /// computed, the forces on the bodies are as they were, and the clock did not move.
    Timestep {
        /// The `dt` given, s.
        dt: f32,
    },
}

/// A body that guidance dropped during the step, and why. It is never forgotten silently.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DroppedBody {
    /// The body.
    pub handle: RigidBodyHandle,
    /// Why it was dropped.
    pub reason: DropReason,
}

/// A pair of colliders, the bodies they belong to, and their witness points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColliderPair {
    /// The guided body's collider.
    pub collider1: ColliderHandle,
    /// The other collider.
    pub collider2: ColliderHandle,
    /// The guided body.
    pub body1: RigidBodyHandle,
    /// The other body, if the collider has one.
    pub body2: Option<RigidBodyHandle>,
    /// The closest point on the first collider, world frame.
    pub witness1: glam::Vec3,
    /// The closest point on the second collider, world frame.
    pub witness2: glam::Vec3,
}

/// Why a body's goal cannot be reached (SPEC §10): found when the goal is given, and kept
/// until it changes. The goal is accepted: the body goes as near as its barrier lets it,
/// makes no escape attempt, and reports its stall with [`StallReason::GoalBlocked`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalBlock {
    /// The body's colliders, placed at its goal pose, overlap this fixed collider.
    Obstacle(ColliderHandle),
    /// The body's colliders at its goal pose come within the safety margin `d_s` of this
    /// guided body's colliders at that body's goal pose: they cannot both arrive.
    Goal(RigidBodyHandle),
}

/// Why a stalled body is stalled, as far as the guidance knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StallReason {
    /// Its goal is blocked (see [`BodyReport::goal_blocked`]).
    GoalBlocked,
    /// It made [`Escape::max_attempts`](crate::Escape::max_attempts) escape attempts
    /// without getting nearer its goal, and has stopped trying.
    EscapeExhausted,
    /// The last plan found no route to its goal around the static colliders.
    NoRoute,
    /// Held by what is around it, with escape attempts left to make.
    Held,
}

/// One guided body after the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyReport {
    /// The body.
    pub handle: RigidBodyHandle,
    /// `|r - r_G|`, m.
    pub position_error: f32,
    /// The error angle, degrees.
    pub attitude_error_deg: f32,
    /// `|ṙ - ṙ_G|`, m/s.
    pub speed: f32,
    /// `|Ω|`, rad/s: the angular speed relative to the goal frame's turn (`|ω|` for a
    /// goal that does not turn).
    pub angular_speed: f32,
    /// The linear acceleration the guidance's force gives the body after actuator
    /// limits, with gravity (compensated or not), m/s² (world frame). Contacts and the
    /// user's own forces are not included.
    pub commanded_accel: glam::Vec3,
    /// The commanded angular acceleration after actuator limits, rad/s² (world frame).
    pub commanded_angular_accel: glam::Vec3,
    /// This body's part of `W` (without its pairs).
    pub energy: f32,
    /// The force or the torque was scaled down to the actuator limit.
    pub saturated: bool,
    /// Within tolerance of its goal and at rest.
    pub converged: bool,
    /// Stuck, not merely slow (SPEC §10, [`Tolerances`](crate::Tolerances)): away from
    /// its goal, and over the last one to two stall times either slow, pushed or turned by
    /// an obstacle, with no progress, while nothing that pushes it is on its way; or
    /// pushed back from its goal and losing ground. This step's judgement, not a latch;
    /// [`Guidance::stall_history`](crate::Guidance::stall_history) keeps the history.
    pub stalled: bool,
    /// A guided body that pushes it is escaping, making way for it: it waits, and is not
    /// stalled.
    pub waiting: bool,
    /// Following a route around static colliders that block its way to its goal, or
    /// sidestepping the bodies that hold it.
    pub escaping: bool,
    /// While escaping, the point the well pulls toward instead of the goal.
    pub sub_goal: Option<glam::Vec3>,
    /// Routes and sidesteps started, replanned and ended for this body so far (see
    /// [`Escape`](crate::Escape)).
    pub escape_switches: u32,
    /// The last plan found no route to the goal around the static colliders.
    pub no_route: bool,
    /// Its goal cannot be reached, and why (see [`GoalBlock`]).
    pub goal_blocked: Option<GoalBlock>,
    /// While stalled, why (`None` when it is not).
    pub stall_reason: Option<StallReason>,
    /// The gyroscopic deflection turned this body this step.
    pub deflecting: bool,
    /// The safety filter changed this body's command this step, to keep a pair able to
    /// stop before its margin.
    pub safety_active: bool,
    /// The safety filter could not meet every pair's constraint: the body gives what the
    /// most violated combination of them asks for, force and torque each at its limit.
    pub infeasible: bool,
    /// Pairs that needed the safety filter this step but were left out because more
    /// urgent ones filled its slots (it keeps the 8 with the least `h`). The body then
    /// counts as strained: its partners take the whole of their pairs' requirement.
    pub unguarded_pairs: u32,
    /// Its gains ask for more acceleration (`a_max`) than its actuators can give beyond
    /// holding it up (`max_force / m`, less gravity when it compensates it), or they give
    /// nothing beyond that: the field saturates, and braking relies on the safety filter,
    /// which brakes with what there is. Judged every step, with this step's gravity.
    pub under_actuated: bool,
    /// Its docking's figures, when it is docking (see [`Guidance::dock`](crate::Guidance::dock)).
    pub docking: Option<crate::DockingReport>,
    /// Pairs within its reach whose shapes parry cannot measure (in parry 0.30,
    /// voxels): nothing pushes, turns or guards it against them, and the
    /// guarantee does not hold there. `StepReport::unsupported_pairs` counts each such
    /// pair once.
    pub unmeasured_pairs: u32,
    /// It is so far from the origin that f32 cannot resolve a tenth of the safety margin
    /// at its coordinates (the spacing of f32 there, `|x| · 2⁻²³`, is larger: beyond about
    /// 42 km for the default 5 cm): its distances, and the guarantee, are that coarse.
    pub imprecise: bool,
    /// Its command this step was not finite (a fault: a state near f32's overflow, say),
    /// so the guidance took its force and torque off the body instead of writing it.
    pub command_withheld: bool,
}

/// A stretch of time during which a body was stalled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StallEvent {
    /// The body.
    pub handle: RigidBodyHandle,
    /// The time of the first step it was stalled, s.
    pub since: f64,
    /// The time of the first step it was no longer stalled, s; `None` while it still is.
    pub until: Option<f64>,
}

/// The result of one [`Guidance::step`](crate::Guidance::step).
#[derive(Debug, PartialEq)]
pub struct StepReport {
    /// Simulated time of the state this step read, s (the sum of the earlier steps' `dt`).
    pub time: f64,
    /// The Lyapunov function `W = Σ bodies + Σ pairs φ(d)`.
    pub w: f64,
    /// The smallest separation over the pairs measured exactly this step (those within
    /// `d0`, and beyond it those closing fast enough for the safety filter), m (`f32::INFINITY`
    /// when there is none, and before the first step). As exact as parry's f32 queries:
    /// GJK stops within about 1e-3 of the distance.
    pub min_separation: f32,
    /// The pair at `min_separation`.
    pub min_separation_pair: Option<ColliderPair>,
    /// Pairs evaluated this step.
    pub pairs_evaluated: usize,
    /// Pairs at or below zero separation (touching or overlapping) this step.
    pub overlapping_pairs: usize,
    /// Pairs whose shapes parry cannot measure (skipped, and counted so that it shows).
    pub unsupported_pairs: usize,
    /// The largest commanded linear acceleration over the bodies, m/s².
    pub max_accel: f32,
    /// The largest commanded angular acceleration over the bodies, rad/s².
    pub max_angular_accel: f32,
    /// Bodies whose command was scaled down to their actuator limits.
    pub saturated: usize,
    /// Every body within tolerance of its goal and at rest (false with no bodies).
    pub converged: bool,
    /// Some body is stalled this step (see [`BodyReport::stalled`]).
    pub stalled: bool,
    /// Bodies following a route around static colliders this step.
    pub escaping: usize,
    /// Bodies the deflection turned this step.
    pub deflecting: usize,
    /// The escape switches of all guided bodies so far.
    pub escape_switches: u64,
    /// Bodies whose command the safety filter changed this step.
    pub safety_active: usize,
    /// Bodies whose safety constraints could not all be met this step.
    pub infeasible: usize,
    /// Bodies whose goal is blocked (see [`BodyReport::goal_blocked`]).
    pub blocked_goals: usize,
    /// Pairs the safety filter had to leave out this step, over all bodies (see
    /// [`BodyReport::unguarded_pairs`]).
    pub unguarded_pairs: usize,
    /// Pairs between docking faces allowed to touch this step (see
    /// [`Guidance::dock`](crate::Guidance::dock)): left out of `min_separation` and
    /// `overlapping_pairs`, which stay the contacts nobody planned.
    pub docking_pairs: usize,
    /// Of `docking_pairs`, those touching or overlapping: the planned contacts.
    pub docking_contacts: usize,
    /// Per guided body, in registration order.
    pub bodies: Vec<BodyReport>,
    /// Bodies dropped from guidance during this step.
    pub dropped: Vec<DroppedBody>,
    /// Bodies whose command was not finite, and was not written (see
    /// [`BodyReport::command_withheld`]).
    pub withheld_commands: usize,
    /// This call stepped nothing, and why; the rest of the report is the last step's.
    pub refused: Option<Refusal>,
    /// The broad phase did not yet hold every collider (e.g. before the first physics
    /// step), so this step searched a freshly built tree instead.
    pub rebuilt_search_tree: bool,
    /// The candidate pairs were listed afresh this step (see
    /// [`CandidateSearch`](crate::CandidateSearch)).
    pub candidates_rebuilt: bool,
    /// How many candidate pairs there are; `pairs_evaluated` of them were within `d0`.
    pub candidate_pairs: usize,
    /// Candidate pairs left unmeasured this step because how far their colliders can have
    /// moved since a query put them beyond the exact reach proves that they still are.
    pub pairs_kept_apart: usize,
    /// Candidate pairs that kept last step's measurement: neither collider moved, to the
    /// bit, and the pair's motion is as it was (SPEC §5 *Pairs at rest*). They are not
    /// counted in `pairs_kept_apart`.
    pub quiet_pairs: usize,
    /// Bodies whose command is last step's, not computed again: at rest to the bit (as
    /// rapier leaves a body it has put to sleep), no pair within any range, and their goal,
    /// settings and escape as they were (SPEC §8 *Quiet bodies*).
    pub quiet_bodies: usize,
}

// By hand, so that `clone_from` (a bevy app copies the report every frame) reuses the
// copy's buffers; the derived one allocates both lists again.
impl Clone for StepReport {
    fn clone(&self) -> Self {
        Self {
            bodies: self.bodies.clone(),
            dropped: self.dropped.clone(),
            ..*self
        }
    }

    fn clone_from(&mut self, source: &Self) {
        let (mut bodies, mut dropped) = (
            std::mem::take(&mut self.bodies),
            std::mem::take(&mut self.dropped),
        );
        bodies.clone_from(&source.bodies);
        dropped.clone_from(&source.dropped);
        *self = Self {
            bodies,
            dropped,
            ..*source
        };
    }
}

impl Default for StepReport {
    /// The report before the first step: no bodies, no pairs, nothing closer than `∞`.
    fn default() -> Self {
        Self {
            time: 0.0,
            w: 0.0,
            min_separation: f32::INFINITY,
            min_separation_pair: None,
            pairs_evaluated: 0,
            overlapping_pairs: 0,
            unsupported_pairs: 0,
            max_accel: 0.0,
            max_angular_accel: 0.0,
            saturated: 0,
            converged: false,
            stalled: false,
            escaping: 0,
            deflecting: 0,
            escape_switches: 0,
            safety_active: 0,
            infeasible: 0,
            blocked_goals: 0,
            unguarded_pairs: 0,
            docking_pairs: 0,
            docking_contacts: 0,
            bodies: Vec::new(),
            dropped: Vec::new(),
            withheld_commands: 0,
            refused: None,
            rebuilt_search_tree: false,
            candidates_rebuilt: false,
            candidate_pairs: 0,
            pairs_kept_apart: 0,
            quiet_pairs: 0,
            quiet_bodies: 0,
        }
    }
}

impl StepReport {
    /// Starts the report of the step at `time`: every figure as before the first step,
    /// with the lists emptied but their storage kept.
    pub(crate) fn start(&mut self, time: f64) {
        let (mut bodies, mut dropped) = (
            std::mem::take(&mut self.bodies),
            std::mem::take(&mut self.dropped),
        );
        bodies.clear();
        dropped.clear();
        *self = Self {
            time,
            bodies,
            dropped,
            ..Self::default()
        };
    }

    /// The report of a guided body, if it is guided (a linear search over the bodies).
    #[must_use]
    pub fn body(&self, handle: RigidBodyHandle) -> Option<&BodyReport> {
        self.bodies.iter().find(|b| b.handle == handle)
    }

    /// The largest position error over the bodies, m.
    #[must_use]
    pub fn max_position_error(&self) -> f32 {
        self.bodies
            .iter()
            .map(|b| b.position_error)
            .fold(0.0, f32::max)
    }

    /// The largest attitude error over the bodies, degrees.
    #[must_use]
    pub fn max_attitude_error_deg(&self) -> f32 {
        self.bodies
            .iter()
            .map(|b| b.attitude_error_deg)
            .fold(0.0, f32::max)
    }
}

/// Opens a stall event, or closes the body's open one.
pub(crate) fn record_stall(
    history: &mut Vec<StallEvent>,
    handle: RigidBodyHandle,
    stalled: bool,
    time: f64,
) {
    if stalled {
        history.push(StallEvent {
            handle,
            since: time,
            until: None,
        });
    } else if let Some(open) = history
        .iter_mut()
        .rev()
        .find(|e| e.handle == handle && e.until.is_none())
    {
        open.until = Some(time);
    }
}
