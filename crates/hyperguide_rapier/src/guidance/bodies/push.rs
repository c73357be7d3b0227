//! What a body's pairs do to it: the barrier's push at the witness points, the
//! deflection's turn rate, and the pairs the safety filter must keep able to stop, ranked
//! by urgency.

use arrayvec::ArrayVec;
use glam::Vec3;
use hyperguide_field::safety::{HalfSpace, PairState};
use hyperguide_field::{Deflection, ObstacleWrench, Safety};

use super::super::pairs::{PairOutcome, PairSlot};
use super::super::partners::Partner;
use super::super::passing::{Approach, Pass, is_passing};
use super::super::snapshot::Snapshot;
use crate::neighbours::Spheres;

/// The safety filter keeps at most this many pairs per body, the most urgent (the least
/// `h`); the rest are counted in [`BodyReport::unguarded_pairs`](crate::BodyReport::unguarded_pairs).
pub(super) const MAX_SAFETY_PAIRS: usize = hyperguide_field::safety::MAX_CONSTRAINTS;

/// What a body's pairs do to it: the barrier's push, the deflection's turn rate, and the
/// pairs the safety filter must keep able to stop. Filled in place: with its constraints'
/// room it is several hundred bytes, which a returned value copied twice per body.
#[derive(Clone, Debug, Default)]
pub(super) struct Push {
    pub wrench: ObstacleWrench,
    /// `Σ Ω_k`, rad/s (see [`Deflection`]).
    pub turn: Vec3,
    /// The fastest that the partner's witness point of a pushing pair moves, m/s: what
    /// holds the body is still moving.
    pub stirring: f32,
    /// Some pushing pair's partner is guided and still getting closer to its goal, or
    /// escaping: this body is held by one on its way.
    pub held_by_advancing: bool,
    /// Some pushing pair's partner is guided and escaping: it makes way for this one.
    pub given_way: bool,
    /// The most urgent pairs' constraints, without this body's own bias until the safety
    /// filter adds it in place: the slice it is given, not a copy.
    pub safety: ArrayVec<HalfSpace, MAX_SAFETY_PAIRS>,
    /// Beside each constraint, what its bias needs.
    pub witnesses: ArrayVec<Witness, MAX_SAFETY_PAIRS>,
    /// Pairs that asked for something but were left out for more urgent ones.
    pub unguarded: u32,
    /// Pairs within reach whose shapes parry cannot measure: nothing guards them.
    pub unmeasured: u32,
}

/// One pair the safety filter guards, as the body stage finishes it.
#[derive(Clone, Copy, Debug)]
struct Guarded {
    /// Its constraint without the body's own bias.
    constraint: HalfSpace,
    witness: Witness,
}

/// What a guarded pair's bias needs besides the body.
#[derive(Clone, Copy, Debug)]
pub(super) struct Witness {
    /// This body's witness point, from its centre of mass.
    pub arm: Vec3,
    /// An unguided partner's acceleration toward this one, which the bias counts
    /// against.
    pub partner_accel: Vec3,
}

impl Push {
    /// Keeps a pair's constraint if it is among the most urgent (least slack); a pair
    /// that is not, or that one pushes out, is counted as unguarded.
    fn keep(&mut self, guarded: Guarded) {
        if !self.safety.is_full() {
            self.safety.push(guarded.constraint);
            self.witnesses.push(guarded.witness);
            return;
        }
        self.unguarded += 1;
        if let Some((k, _)) = self
            .safety
            .iter()
            .enumerate()
            .max_by(|(_, a), (_, b)| a.slack.total_cmp(&b.slack))
            .filter(|(_, c)| c.slack > guarded.constraint.slack)
        {
            self.safety[k] = guarded.constraint;
            self.witnesses[k] = guarded.witness;
        }
    }
}

/// One pair as seen from this body: the normal points toward it.
#[derive(Clone, Copy)]
struct Seen {
    distance: f32,
    normal: Vec3,
    /// (this body's, the partner's) witness points, when the pair was measured exactly.
    witnesses: Option<(Vec3, Vec3)>,
}

/// What the safety filter needs of one body to guard its pairs.
struct Guard<'a> {
    snap: &'a Snapshot,
    safety: &'a Safety,
    own: Own,
    dt: f32,
}

/// The body's own part in giving way.
#[derive(Clone, Copy, Debug)]
pub(super) struct Own {
    /// Its braking by force, m/s².
    pub braking: f32,
    /// Its priority (see [`BodySettings::priority`](super::super::BodySettings::priority)).
    pub priority: f32,
}

impl Own {
    /// This body's share of a pair's requirement: in proportion to its braking over its
    /// priority; all of it against an unguided or strained partner; between bodies
    /// without force limits, in proportion to the inverse priorities, strained or not
    /// (both taking the whole would correct twice the error in one step, which rings in a
    /// crowd); and none against a partner without a force limit when this body has one.
    fn share(&self, partner: &Partner) -> f32 {
        let (mine_unlimited, theirs_unlimited) =
            (self.braking.is_infinite(), partner.braking.is_infinite());
        let both_unlimited = mine_unlimited && theirs_unlimited;
        let Some(theirs) = partner
            .priority
            .filter(|_| !partner.strained || both_unlimited)
        else {
            return 1.0;
        };
        let (mine, theirs) = match (mine_unlimited, theirs_unlimited) {
            (true, true) => (1.0 / self.priority, 1.0 / theirs),
            (true, false) => return 1.0,
            (false, true) => return 0.0,
            _ if self.braking + partner.braking <= 0.0 => return 1.0,
            _ if theirs == self.priority => (self.braking, partner.braking),
            _ => (self.braking / self.priority, partner.braking / theirs),
        };
        mine / (mine + theirs)
    }

    /// How much of the turning round a guided partner of `priority` this body does, as a
    /// factor of its turn rate: 1 between equals, up to 2 for a body that gives way.
    fn deflection_share(&self, partner: &Partner) -> f32 {
        partner
            .priority
            .map_or(1.0, |theirs| 2.0 * theirs / (self.priority + theirs))
    }
}

/// Adds to `push` (a fresh one) the pushes of a body's pairs within `d0`, in list order,
/// each at its witness point; the turn rates of its closing pairs within the deflection's
/// range (exact within `d0`, from the bounding spheres beyond; the pair stage computes
/// them, once per pair); and its pairs for the safety filter, with their closing speeds
/// at the witness points, ranked by urgency.
/// `guided_partner_of(k, second)` is pair `k`'s partner if it is guided and was read,
/// `partner_in_world(k, second)` the partner otherwise, and `spheres_of(k)` its colliders'
/// bounding spheres (centre, radius), for the pass of an unguided partner.
#[allow(clippy::too_many_arguments)]
pub(super) fn obstacle_push<'p>(
    push: &mut Push,
    pairs: &[(usize, bool)],
    slots: &[PairSlot],
    snap: &Snapshot,
    deflection: &Deflection,
    safety: &Safety,
    own: Own,
    dt: f32,
    guided_partner_of: impl Fn(usize, bool) -> Option<&'p Partner>,
    partner_in_world: impl Fn(usize, bool) -> Partner,
    spheres_of: impl Fn(usize) -> Option<Spheres>,
) {
    let guard = safety.enabled.then_some(Guard {
        snap,
        safety,
        own,
        dt,
    });
    let state = &snap.state;
    let centre = state.position;
    for &(k, second) in pairs {
        let slot = &slots[k];
        // The normal points from the pair's second collider toward its first.
        let sign = if second { -1.0 } else { 1.0 };
        let seen = match slot.outcome {
            PairOutcome::Within(separation) => Seen {
                distance: separation.distance,
                normal: sign * separation.normal,
                witnesses: Some(if second {
                    (separation.witness2, separation.witness1)
                } else {
                    (separation.witness1, separation.witness2)
                }),
            },
            PairOutcome::Near { gap, normal } => Seen {
                distance: gap,
                normal: sign * normal,
                witnesses: None,
            },
            PairOutcome::Unsupported => {
                push.unmeasured += 1;
                continue;
            }
            PairOutcome::Apart | PairOutcome::Docking(_) => continue,
        };
        let pushing = slot.force != Vec3::ZERO;
        if !(pushing || deflection.enabled || guard.is_some()) {
            continue;
        }
        let in_world;
        let partner = match guided_partner_of(k, second) {
            Some(partner) => partner,
            None => {
                in_world = partner_in_world(k, second);
                &in_world
            }
        };
        if pushing && let Some((mine, theirs)) = seen.witnesses {
            push.wrench.add(sign * slot.force, mine, centre);
            push.stirring = push.stirring.max(partner.velocity_at(theirs).length());
            push.held_by_advancing |= partner.advancing || partner.escaping;
            push.given_way |= partner.escaping;
        }
        if deflection.enabled {
            // The pair stage's, from the first end: the same from this one.
            let turn = slot.turn;
            push.turn += match partner.priority {
                Some(theirs) if theirs != own.priority => own.deflection_share(partner) * turn,
                _ => turn,
            };
        }
        // An unguided partner passing by is guarded on its predicted passes: braking
        // along the normal could move the body into its path.
        let Some(guard) = &guard else { continue };
        if let Some(passes) = guard.passes(partner, || spheres_of(k)) {
            passes.into_iter().for_each(|guarded| push.keep(guarded));
        } else if let Some(guarded) = guard.pair(&seen, partner) {
            push.keep(guarded);
        }
    }
}

impl Guard<'_> {
    /// The constraints of an unguided partner passing this body, on its two predicted
    /// passes (see [`passing`](super::super::passing)); `None` when the partner is not
    /// passing or its pass is not predicted, and the barrier's constraint guards it.
    fn passes(
        &self,
        partner: &Partner,
        spheres: impl FnOnce() -> Option<Spheres>,
    ) -> Option<[Guarded; 2]> {
        let state = &self.snap.state;
        if partner.priority.is_some() || !is_passing(state.velocity, partner.velocity) {
            return None;
        }
        // An unguided partner is always its pair's second collider: this body's comes first.
        let (own, theirs) = spheres()?;
        let approach = Approach {
            own_centre: state.position,
            partner_centre: partner.centre,
            relative_velocity: state.velocity - partner.velocity,
            partner_accel: partner.accel,
        };
        // Within two steps of its closest approach a pass is the barrier's again.
        let [first, second] = approach.pass(own, theirs, 2.0 * self.dt)?;
        Some([self.pass(&first, partner)?, self.pass(&second, partner)?])
    }

    /// The constraint a predicted pass puts on the body (see [`Pass::constraint`]): on its
    /// centre of mass, so the torque has no part in it, with a step's travel added to the
    /// margin. Its slack is per second to the pass, to rank it with the pairs' speeds.
    fn pass(&self, pass: &Pass, partner: &Partner) -> Option<Guarded> {
        let relative = self.snap.state.velocity - partner.velocity;
        let clearance = self.safety.margin + relative.length() * self.dt;
        let (normal, bound, slack) = pass.constraint(clearance)?;
        Some(Guarded {
            constraint: HalfSpace {
                normal,
                bound,
                slack: slack / pass.time,
                ..HalfSpace::default()
            },
            witness: Witness {
                arm: Vec3::ZERO,
                partner_accel: Vec3::ZERO,
            },
        })
    }

    /// The constraint one pair puts on the body, if it asks for anything.
    fn pair(&self, seen: &Seen, partner: &Partner) -> Option<Guarded> {
        let (
            Seen {
                distance, normal, ..
            },
            safety,
        ) = (*seen, self.safety);
        let state = &self.snap.state;
        let centre = state.position;
        let (mine, theirs) = seen.witnesses.unwrap_or((centre, partner.centre));
        let (arm, their_arm) = (mine - centre, theirs - partner.centre);
        // What the bodies' turning adds to their witness points' velocities.
        let (swing, their_swing) = (
            state.angular_velocity.cross(arm),
            partner.angular_velocity.cross(their_arm),
        );
        // A turning body's closest point can jump to a neighbouring corner that turns in as
        // fast as this one turns (a rolling box against a face): the pair is taken to close
        // by its witness points' turning speeds whatever their direction now.
        let sliding = -(state.velocity - partner.velocity).dot(normal);
        let turning = swing.length() + their_swing.length();
        let witnesses = (state.velocity + swing) - (partner.velocity + their_swing);
        let closing = (-witnesses.dot(normal)).max(sliding + turning);
        // A pair whose witness points separate, outside the margin, asks for nothing this
        // step (its bound is below -γ h < 0): leave it out.
        if closing <= 0.0 && distance > 2.0 * safety.margin {
            return None;
        }
        // The braking counted on is the force's alone: a turn moves a witness point only
        // as far as the body's size allows, so it cannot be counted on over a stopping
        // distance. The filter brakes with the torque only a turn that carries the witness
        // point in (`HalfSpace::turn_cap`).
        let lever = self.snap.mass.world_inverse_inertia * arm.cross(normal);
        let total = self.own.braking + partner.braking;
        let share = self.own.share(partner);
        // A partner without a force limit takes the whole of the pair.
        if share == 0.0 {
            return None;
        }
        // An unguided body accelerating toward this one eats into the braking.
        let toward = partner.accel.dot(normal).max(0.0);
        let pair = PairState {
            distance,
            normal,
            closing_speed: closing,
            braking: total - toward,
            share,
            bias: Vec3::ZERO,
            lever,
            turn_in: (-swing.dot(normal)).max(0.0),
            spin: state.angular_velocity.length_squared() * arm.length()
                + partner.angular_velocity.length_squared() * their_arm.length(),
        };
        // Only what brings it closer counts: an estimate is not trusted to open a gap (a
        // dynamic body resting on something does not fall).
        safety.constraint(&pair, self.dt).map(|constraint| Guarded {
            constraint,
            witness: Witness {
                arm,
                partner_accel: toward * normal,
            },
        })
    }
}
