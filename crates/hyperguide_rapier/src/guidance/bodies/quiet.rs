//! Quiet bodies (SPEC §8): at rest to the bit (as rapier leaves a body it has put to
//! sleep), with no pair in range, and nothing about them changed since last step. Their
//! command is a function of what [`Inputs`] holds and of what every body shares (the
//! gravity, the substep and the tolerances, compared once per step), so last step's is
//! reused instead of computed again.

use glam::Vec3;
use hyperguide_field::Goal;
use rapier3d::dynamics::RigidBodyHandle;

use super::super::GuidedBody;
use super::super::pairs::{PairOutcome, PairSlot};
use super::super::settings::BodySettings;
use super::super::snapshot::Snapshot;
use crate::docking::DockingReport;
use crate::report::GoalBlock;

/// Everything of its own a body's command is computed from when none of its pairs is in
/// range (its push is empty). Floats compare as numbers: `-0.0` equals `0.0`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Inputs {
    handle: RigidBodyHandle,
    snapshot: Snapshot,
    goal: Goal,
    settings: BodySettings,
    sub_goal: Option<Vec3>,
    escape_switches: u32,
    no_route: bool,
    goal_block: Option<GoalBlock>,
    docking: Option<DockingReport>,
}

/// Whether a body may be quiet: exactly at rest (a moving body's inputs change every step,
/// and are not worth keeping), and none of its `pairs` in range (or unmeasurable, which
/// its report counts).
pub(super) fn may_be_quiet<'a>(
    snapshot: &Snapshot,
    mut pairs: impl Iterator<Item = &'a PairSlot>,
) -> bool {
    let state = &snapshot.state;
    state.velocity == Vec3::ZERO
        && state.angular_velocity == Vec3::ZERO
        && !pairs.any(|slot| {
            matches!(
                slot.outcome,
                PairOutcome::Within(_) | PairOutcome::Near { .. } | PairOutcome::Unsupported
            )
        })
}

impl Inputs {
    /// What a body's command this step is computed from.
    pub fn of(guided: &GuidedBody, snapshot: &Snapshot) -> Self {
        Self {
            handle: guided.handle,
            snapshot: *snapshot,
            goal: guided.goal,
            settings: guided.settings,
            sub_goal: guided.escape.sub_goal(),
            escape_switches: guided.escape.switches,
            no_route: guided.escape.no_route,
            goal_block: guided.goal_block,
            docking: guided.docking.as_ref().map(|d| d.report),
        }
    }

    /// Whether the command is computed from these inputs this step too: every field of
    /// [`Inputs::of`], compared where it is. The snapshot is not compared when the
    /// snapshot stage kept last step's reading (`read_again`): these inputs were made from
    /// it or compared with it last step, and the handle, compared first, says they are
    /// this body's. (Building the inputs to compare them whole cost 11 % of a sleeping
    /// body's step, and 1.6 % of the moving lattice's, in callgrind.)
    pub fn unchanged(&self, guided: &GuidedBody, snapshot: &Snapshot, read_again: bool) -> bool {
        self.handle == guided.handle
            && (read_again || self.snapshot == *snapshot)
            && self.goal == guided.goal
            && self.settings == guided.settings
            && self.sub_goal == guided.escape.sub_goal()
            && self.escape_switches == guided.escape.switches
            && self.no_route == guided.escape.no_route
            && self.goal_block == guided.goal_block
            && self.docking == guided.docking.as_ref().map(|d| d.report)
    }
}
