//! Separation of two colliders: exact, or the paper's superquadric model.
//!
//! The exact model measures each pair the cheapest exact way (SPEC §5 *Exactness*): balls
//! and capsules with each other and a ball with a cuboid in closed form, cuboids with
//! cuboids and capsules by the separating-axis test and its certificate, and the rest, or
//! the ties, with parry's GJK or its query dispatcher.
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | the models, and the dispatcher that picks each pair's way |
//! | `closed.rs` | balls and capsules with each other, a ball with a cuboid |
//! | `cuboid.rs` | cuboids with cuboids and capsules: the separating-axis test and its certificate |
//! | `gjk.rs` | GJK on support maps, and parry's query dispatcher |
//! | `bounds.rs` | lower bounds of the distance from support points |
//! | `superquadric.rs` | the paper's model |
//! | `tests.rs` | every path against parry and f64 references |

mod bounds;
mod closed;
mod cuboid;
mod gjk;
mod superquadric;
#[cfg(test)]
mod tests;

use glam::Vec3;
use rapier3d::geometry::Collider;
use rapier3d::parry::query::gjk::GJKResult;
use rapier3d::parry::query::{QueryDispatcher, Unsupported};
use rapier3d::parry::shape::{Cuboid, Shape, SupportMap, TypedShape};

pub(crate) use bounds::gap_along;
use closed::{Rounded, closed_form};
use cuboid::cuboid_pair;
use gjk::{by_dispatcher, gjk};
use superquadric::superquadric;

/// How the guidance measures the separation of two colliders.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "scenario", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "scenario",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
pub enum ObstacleModel {
    /// Exact signed distance and witness points from parry. The default, and the only
    /// conservative one.
    #[default]
    Exact,
    /// The paper's model (SPEC §6): the other collider is replaced by the superquadric
    /// inscribed in its local bounding box with roundness `ε1 = ε2 = roundness` (a ball
    /// stays a sphere), and the distance is its radial distance to the point of this
    /// collider nearest the superquadric's centre.
    ///
    /// **Not conservative**: crossing beams can read as metres apart while they
    /// intersect. For comparison with the paper only.
    Superquadric {
        /// `ε`, in `(0, 2]`; 0.1 is box-like.
        roundness: f32,
    },
}

/// One measured pair, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Separation {
    /// Signed distance, m (negative when overlapping).
    pub distance: f32,
    /// Unit normal from the second collider toward the first.
    pub normal: Vec3,
    /// The witness point on the first collider.
    pub witness1: Vec3,
    /// The witness point on the second collider.
    pub witness2: Vec3,
}

impl ObstacleModel {
    /// The separation of `first` and `second`, or `None` when it exceeds `max_distance`.
    ///
    /// # Errors
    /// [`Unsupported`] when parry cannot measure this pair of shapes.
    #[doc(hidden)]
    pub fn separation(
        &self,
        dispatcher: &dyn QueryDispatcher,
        first: &Collider,
        second: &Collider,
        max_distance: f32,
    ) -> Result<Option<Separation>, Unsupported> {
        match *self {
            Self::Exact => by_dispatcher(dispatcher, first, second, max_distance),
            Self::Superquadric { roundness } => {
                Ok(superquadric(first, second, roundness)?.filter(|s| s.distance <= max_distance))
            }
        }
    }

    /// [`ObstacleModel::separation`] for a pair measured step after step. `axis` is the
    /// separating direction the last call found (world frame, from `second` toward
    /// `first`), or zero; it is updated.
    ///
    /// With the exact model, balls and capsules with each other and a ball with a cuboid
    /// are measured in closed form. Otherwise, with `test_axis`, a pair farther apart than
    /// `max_distance` along `axis` (or, without one, along the line between their centres)
    /// is rejected from two support points, without the distance query: the gap along any
    /// axis is a lower bound of the distance. Then a cuboid with a cuboid or a capsule goes
    /// to the separating-axis test; GJK (on a capsule's segment and radius, where it
    /// converges far faster) takes what that leaves, and parry's dispatcher the rest.
    ///
    /// # Errors
    /// [`Unsupported`] when parry cannot measure this pair of shapes.
    #[doc(hidden)]
    pub fn separation_from(
        &self,
        dispatcher: &dyn QueryDispatcher,
        first: &Collider,
        second: &Collider,
        max_distance: f32,
        axis: &mut Vec3,
        test_axis: bool,
    ) -> Result<Option<Separation>, Unsupported> {
        Ok(
            match self.measure_from(dispatcher, first, second, max_distance, axis, test_axis)? {
                Measured::Within(separation) => Some(separation),
                Measured::Beyond(_) => None,
            },
        )
    }

    /// [`ObstacleModel::separation_from`], with a lower bound of the distance of a pair
    /// found beyond `max_distance` (at least `max_distance`; exactly it where the query
    /// proves no more).
    pub(crate) fn measure_from(
        &self,
        dispatcher: &dyn QueryDispatcher,
        first: &Collider,
        second: &Collider,
        max_distance: f32,
        axis: &mut Vec3,
        test_axis: bool,
    ) -> Result<Measured, Unsupported> {
        // A query's distance beyond `max_distance` is not a lower bound (GJK's and
        // parry's read long), so it proves only `max_distance`.
        let beyond = |separation: Option<Separation>| match separation {
            Some(separation) if separation.distance <= max_distance => Measured::Within(separation),
            _ => Measured::Beyond(max_distance),
        };
        if *self != Self::Exact {
            return Ok(beyond(self.separation(
                dispatcher,
                first,
                second,
                max_distance,
            )?));
        }
        let (pos1, pos2) = (first.position(), second.position());
        let (core1, core2) = (Core::of(first.shape()), Core::of(second.shape()));
        if let Some(separation) = closed_form(pos1, core1, pos2, core2) {
            // Cores that meet have no normal of their own: the dispatcher's penetration.
            return Ok(match separation {
                Some(separation) => {
                    *axis = separation.normal;
                    Measured::from_exact(separation, max_distance)
                }
                None => {
                    let separation = by_dispatcher(dispatcher, first, second, max_distance)?;
                    if let Some(separation) = separation {
                        *axis = separation.normal;
                    }
                    beyond(separation)
                }
            });
        }
        let probe = if *axis == Vec3::ZERO {
            (pos1.translation - pos2.translation).normalize_or_zero()
        } else {
            *axis
        };
        if test_axis && probe != Vec3::ZERO {
            let gap = gap_along(probe, first, second);
            if gap > max_distance {
                *axis = probe;
                return Ok(Measured::Beyond(gap));
            }
        }
        if let Some(measured) = cuboid_pair(pos1, core1, pos2, core2, max_distance) {
            if let Measured::Within(separation) = measured {
                *axis = separation.normal;
            }
            return Ok(measured);
        }
        let (margin1, margin2) = (core1.margin(), core2.margin());
        // GJK starts from the line between the origins, as parry's own query does, not
        // from `axis`: its f32 tolerance (about 1e-3 of the distance) would otherwise make
        // the result depend on the history of the pair.
        let pos12 = pos1.inv_mul(pos2);
        let gjk = gjk(&pos12, core1, core2, max_distance + margin1 + margin2);
        let separation = match gjk {
            // The closest points of rounded shapes lie a margin out from their cores'.
            GJKResult::ClosestPoints(point1, point2_1, normal1) => Some(Separation {
                distance: (point2_1 - point1).dot(normal1) - margin1 - margin2,
                normal: -(pos1.rotation * normal1),
                witness1: pos1 * (point1 + margin1 * normal1),
                witness2: pos1 * (point2_1 - margin2 * normal1),
            }),
            GJKResult::NoIntersection(direction1) => {
                *axis = -(pos1.rotation * direction1).normalize_or_zero();
                let gap = if *axis == Vec3::ZERO {
                    max_distance
                } else {
                    gap_along(*axis, first, second)
                };
                return Ok(Measured::Beyond(gap.max(max_distance)));
            }
            // Not two support maps (or GJK gave up): parry's dispatcher.
            GJKResult::Intersection | GJKResult::Proximity(_) => {
                by_dispatcher(dispatcher, first, second, max_distance)?
            }
        };
        if let Some(separation) = separation {
            *axis = separation.normal;
        }
        Ok(beyond(separation))
    }
}

/// What [`ObstacleModel::measure_from`] found.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Measured {
    /// Within the distance asked about.
    Within(Separation),
    /// Beyond it: a lower bound of the distance.
    Beyond(f32),
}

/// How much longer than the truth an exact path's distance may read, m: the closed forms'
/// f32 rounding (the tests bound it by 1e-6 m), and the cuboids' certificate.
const EXACT_TO: f32 = 1e-5;

impl Measured {
    /// A separation exact to [`EXACT_TO`], against `max_distance`: within it, or beyond
    /// it by at least the distance less that.
    fn from_exact(separation: Separation, max_distance: f32) -> Self {
        if separation.distance <= max_distance {
            Self::Within(separation)
        } else {
            Self::Beyond((separation.distance - EXACT_TO).max(max_distance))
        }
    }
}

/// What the exact query sees of a shape.
#[derive(Clone, Copy)]
enum Core<'a> {
    /// A ball or a capsule: closed forms with each other.
    Rounded(Rounded),
    Cuboid(&'a Cuboid),
    /// Another support map, for GJK.
    Support(&'a dyn SupportMap),
    /// Not a support map: parry's dispatcher.
    Other,
}

impl<'a> Core<'a> {
    pub fn of(shape: &'a dyn Shape) -> Self {
        match shape.as_typed_shape() {
            TypedShape::Ball(ball) => Self::Rounded(Rounded::Ball(ball.radius)),
            TypedShape::Capsule(capsule) => Self::Rounded(Rounded::Capsule {
                segment: capsule.segment,
                radius: capsule.radius,
            }),
            TypedShape::Cuboid(cuboid) => Self::Cuboid(cuboid),
            _ => shape.as_support_map().map_or(Self::Other, Self::Support),
        }
    }

    /// How far the shape reaches out from what GJK runs on: a capsule's radius.
    pub fn margin(self) -> f32 {
        match self {
            Self::Rounded(Rounded::Capsule { radius, .. }) => radius,
            _ => 0.0,
        }
    }
}
