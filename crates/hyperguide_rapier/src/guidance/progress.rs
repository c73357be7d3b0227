//! Whether a body is still getting closer to its goal, and when it is stalled (SPEC §10).

use super::bodies::BodyStep;
use super::settings::Tolerances;
use crate::report::BodyReport;

/// Tracks whether a body is still getting closer to its goal: its error, in tolerances,
/// at the last two checkpoints, a stall time apart.
#[derive(Clone, Copy, Debug)]
pub(super) struct Progress {
    checkpoint: f32,
    previous: f32,
    /// Time since the last checkpoint, s.
    age: f32,
    pub stalled: bool,
    /// Away from its goal and getting closer: a body it holds waits for it.
    pub advancing: bool,
    /// How long it has been stuck, s (see [`Progress::judge`]).
    stuck_for: f32,
}

/// The least fall of its error, per stall time and as a fraction of what is left, of a
/// body that others wait for: at that rate it arrives within ten stall times.
const ADVANCING: f32 = 0.1;

/// How long, as a fraction of the stall time, a body must be stuck to be flagged.
const ONSET: f32 = 0.4;

impl Progress {
    pub(super) const START: Self = Self {
        checkpoint: f32::INFINITY,
        previous: f32::INFINITY,
        age: 0.0,
        stalled: false,
        advancing: false,
        stuck_for: 0.0,
    };

    /// Judges the body's progress afresh from the next step on: it cannot be stalled
    /// again for a stall time. `stalled` stays as it was, so that the next judgement closes
    /// an open stall event.
    pub(super) fn restart(&mut self) {
        *self = Self {
            stalled: self.stalled,
            ..Self::START
        };
    }

    /// Records this step's error and returns whether the body is stalled (SPEC §10). It is
    /// stuck when it is away from its goal, no guided body that pushes it is advancing or
    /// escaping (a body that waits while another passes or settles is not stuck; two that
    /// hold each other are), and either
    ///
    /// - it gets nowhere: slower than the stall speed, its error (in tolerances) fell by
    ///   less than the stall progress, or than a tenth of what is left to arrive if that is
    ///   less, since the checkpoint before last, one to two stall times ago (the second
    ///   keeps a body's slow exponential approach of its tolerance from reading as a
    ///   stall), an obstacle pushes or turns it or it follows a sub-goal, and no other
    ///   body's witness point of a pushing pair moves faster than the stall speed; or
    /// - it loses ground: pushed back from its goal, further from it at the last checkpoint
    ///   than at the one before and no nearer since, neither deflecting nor escaping.
    ///
    /// It is stalled once it has been stuck for [`ONSET`] stall times; a stalled body stays
    /// stalled up to twice the stall speed and the least progress.
    pub(super) fn judge(
        &mut self,
        report: &BodyReport,
        step: &BodyStep,
        tolerances: &Tolerances,
        dt: f32,
    ) -> bool {
        let error = (report.position_error / tolerances.position)
            .max(report.attitude_error_deg / tolerances.attitude_deg);
        if !self.checkpoint.is_finite() {
            self.checkpoint = error;
        }
        self.age += dt;
        if self.age >= tolerances.stall_time {
            self.previous = self.checkpoint;
            self.checkpoint = error;
            self.age = 0.0;
        }
        // Hysteresis: a stalled body must go twice as fast, or make twice the progress,
        // to be moving again, so that one jittering about a threshold does not flicker.
        let factor = if self.stalled { 2.0 } else { 1.0 };
        let least_progress = tolerances.stall_progress.min(0.1 * (error - 1.0));
        let slow = factor * tolerances.stall_speed;
        // A body nothing pushes or turns, pulled by its own goal, is on its way: `W`
        // falls. Toward a sub-goal it is not.
        let pressed = step.pressed || report.escaping;
        let progress = self.previous - error;
        let getting_nowhere = report.speed <= slow && progress < factor * least_progress;
        // At its rate, it arrives within a few stall times: a body it holds may wait.
        self.advancing = error > 1.0 && progress >= least_progress.max(ADVANCING * (error - 1.0));
        // Pushed back from its goal, further from it at each checkpoint, it is losing
        // ground, however fast; unless the deflection turns it, which is how bodies pass,
        // or it escapes, away from its goal on purpose.
        let losing_ground = step.pushed_back
            && !report.deflecting
            && !report.escaping
            && self.previous + factor * least_progress < self.checkpoint
            && self.checkpoint <= error;
        let stuck = error > 1.0
            && !step.held_by_advancing
            && ((getting_nowhere && pressed && step.stirring <= slow) || losing_ground);
        // Only a stall that lasts counts: a body that a passing push holds for a moment
        // is not stuck.
        self.stuck_for = if stuck { self.stuck_for + dt } else { 0.0 };
        self.stalled = stuck && (self.stalled || self.stuck_for >= ONSET * tolerances.stall_time);
        self.stalled
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;

    /// Judges a body held 5 cm from its goal, at rest, for `seconds`; `step` says what
    /// holds it. Returns when it was first flagged, s.
    fn first_flagged(step: &BodyStep, error_per_second: f32, seconds: f32) -> Option<f32> {
        let tolerances = Tolerances::default();
        let dt = 1.0 / 60.0;
        let mut progress = Progress::START;
        let mut report = step.report;
        (0..(seconds / dt) as usize).find_map(|k| {
            let t = k as f32 * dt;
            report.position_error = 0.05 + error_per_second * t;
            progress.judge(&report, step, &tolerances, dt).then_some(t)
        })
    }

    fn held_at_rest() -> BodyStep {
        let mut step = BodyStep::scratch();
        step.pressed = true;
        step.held = Vec3::X;
        step
    }

    /// A body an obstacle holds at rest is flagged within two stall times and the onset;
    /// the same body with nothing pushing it is on its way (`W` falls) and never is.
    #[test]
    fn only_a_held_body_stalls() {
        let tolerances = Tolerances::default();
        let flagged = first_flagged(&held_at_rest(), 0.0, 30.0).expect("never flagged");
        assert!(
            flagged <= (2.0 + ONSET) * tolerances.stall_time + 0.05,
            "{flagged} s"
        );
        assert!(
            flagged >= ONSET * tolerances.stall_time,
            "{flagged} s: no onset"
        );
        let free = BodyStep::scratch();
        assert_eq!(first_flagged(&free, 0.0, 30.0), None);
    }

    /// A body held by a guided body that is still on its way, or by one whose witness point
    /// moves faster than the stall speed, waits: it is not stuck.
    #[test]
    fn a_body_that_waits_is_not_stalled() {
        let mut waiting = held_at_rest();
        waiting.held_by_advancing = true;
        assert_eq!(first_flagged(&waiting, 0.0, 30.0), None);
        let mut stirred = held_at_rest();
        stirred.stirring = 2.0 * Tolerances::default().stall_speed;
        assert_eq!(first_flagged(&stirred, 0.0, 30.0), None);
    }

    /// Pushed back from its goal and further from it at every checkpoint, a body is losing
    /// ground and stalled, however fast it moves; unless the deflection is turning it.
    #[test]
    fn losing_ground_is_a_stall_however_fast() {
        let mut pushed = held_at_rest();
        pushed.report.speed = 0.1;
        pushed.pushed_back = true;
        assert!(first_flagged(&pushed, 0.01, 30.0).is_some());
        pushed.pushed_back = false;
        assert_eq!(first_flagged(&pushed, 0.01, 30.0), None, "not pushed back");
        pushed.pushed_back = true;
        pushed.report.deflecting = true;
        assert_eq!(first_flagged(&pushed, 0.01, 30.0), None, "deflecting");
    }
}
