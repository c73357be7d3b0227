//! Field validators run while a scenario is read, so that an error carries the line,
//! the column and the field path of the offending value.

use std::collections::HashSet;
use std::fmt::Display;

use glam::{Quat, Vec3};
use hyperguide_field::{Barrier, Deflection, Safety};
use rapier3d::parry::shape::ConvexPolyhedron;
use serde::de::{Deserialize, Deserializer, Error};

use super::{BodySpec, GainsSpec, LimitsSpec};
use crate::escape::Escape;
use crate::guidance::Tolerances;

fn check<'de, D: Deserializer<'de>, T>(
    value: T,
    ok: bool,
    message: impl Display,
) -> Result<T, D::Error> {
    if ok {
        Ok(value)
    } else {
        Err(D::Error::custom(message))
    }
}

pub(super) fn positive<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    let v = f32::deserialize(d)?;
    check::<D, _>(
        v,
        v.is_finite() && v > 0.0,
        format!("must be finite and > 0, got {v}"),
    )
}

/// The format version of a file without one: the last release's.
pub(super) fn last_release() -> u32 {
    1
}

pub(super) fn current_version<S: serde::Serializer>(_: &u32, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_u32(super::FORMAT_VERSION)
}

pub(super) fn version<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let version = u32::deserialize(d)?;
    if (1..=super::FORMAT_VERSION).contains(&version) {
        Ok(version)
    } else {
        Err(D::Error::custom(format!(
            "format version {version} is not one this build reads: 1 (the last release's, \
             also a file without `version`) to {}",
            super::FORMAT_VERSION
        )))
    }
}

pub(super) fn finite_vec3<'de, D: Deserializer<'de>>(d: D) -> Result<Vec3, D::Error> {
    let v = Vec3::deserialize(d)?;
    check::<D, _>(v, v.is_finite(), format!("must be finite, got {v}"))
}

pub(super) fn positive_vec3<'de, D: Deserializer<'de>>(d: D) -> Result<Vec3, D::Error> {
    let v = Vec3::deserialize(d)?;
    check::<D, _>(
        v,
        v.is_finite() && v.min_element() > 0.0,
        format!("every component must be finite and > 0, got {v}"),
    )
}

pub(super) fn unit_quat<'de, D: Deserializer<'de>>(d: D) -> Result<Quat, D::Error> {
    let q = Quat::deserialize(d)?;
    let norm = q.length();
    check::<D, _>(
        q / norm,
        q.is_finite() && (norm - 1.0).abs() <= 1e-3,
        format!("must be a unit quaternion [x, y, z, w], got {q} (norm {norm})"),
    )
}

pub(super) fn hull_points<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec3>, D::Error> {
    let points = Vec::<Vec3>::deserialize(d)?;
    let solid = is_solid_hull(&points);
    check::<D, _>(
        points,
        solid,
        "must hold at least four finite points that are not all in one plane",
    )
}

/// Whether parry can build a solid convex hull of the points: finite, and not all in one
/// plane.
pub(super) fn is_solid_hull(points: &[Vec3]) -> bool {
    points.iter().all(|p| p.is_finite())
        && spans_a_volume(points)
        && ConvexPolyhedron::from_convex_hull(points).is_some()
}

/// Whether the points are not all on one plane (parry builds flat hulls without
/// complaint): the farthest point from the first, then from their line, then from their
/// plane, must stand clear of it by more than a millionth of the points' extent.
fn spans_a_volume(points: &[Vec3]) -> bool {
    let Some(&a) = points.first() else {
        return false;
    };
    let farthest = |score: &dyn Fn(Vec3) -> f32| {
        points
            .iter()
            .copied()
            .max_by(|p, q| score(*p).total_cmp(&score(*q)))
            .unwrap_or(a)
    };
    let b = farthest(&|p| p.distance_squared(a));
    let c = farthest(&|p| (p - a).cross(b - a).length_squared());
    let normal = (b - a).cross(c - a);
    let d = farthest(&|p| (p - a).dot(normal).abs());
    let extent = a.distance(b);
    extent > 0.0 && (d - a).dot(normal).abs() > 1e-6 * extent * extent * extent
}

/// Deserialises a `T` and rejects it, with `check`'s message, unless `check` passes.
fn checked<'de, D: Deserializer<'de>, T: Deserialize<'de>, E: Display>(
    d: D,
    check: impl FnOnce(&T) -> Result<(), E>,
) -> Result<T, D::Error> {
    let value = T::deserialize(d)?;
    check(&value).map_err(D::Error::custom)?;
    Ok(value)
}

pub(super) fn gains<'de, D: Deserializer<'de>>(d: D) -> Result<GainsSpec, D::Error> {
    checked(d, |spec: &GainsSpec| spec.gains().map(|_| ()))
}

pub(super) fn optional_gains<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<GainsSpec>, D::Error> {
    gains(d).map(Some)
}

pub(super) fn limits<'de, D: Deserializer<'de>>(d: D) -> Result<LimitsSpec, D::Error> {
    checked(d, |spec: &LimitsSpec| spec.limits().validate())
}

pub(super) fn optional_limits<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<LimitsSpec>, D::Error> {
    limits(d).map(Some)
}

pub(super) fn barrier<'de, D: Deserializer<'de>>(d: D) -> Result<Barrier, D::Error> {
    checked(d, Barrier::validate)
}

pub(super) fn tolerances<'de, D: Deserializer<'de>>(d: D) -> Result<Tolerances, D::Error> {
    checked(d, Tolerances::validate)
}

pub(super) fn deflection<'de, D: Deserializer<'de>>(d: D) -> Result<Deflection, D::Error> {
    checked(d, Deflection::validate)
}

pub(super) fn escape<'de, D: Deserializer<'de>>(d: D) -> Result<Escape, D::Error> {
    checked(d, Escape::validate)
}

pub(super) fn safety<'de, D: Deserializer<'de>>(d: D) -> Result<Safety, D::Error> {
    checked(d, Safety::validate)
}

pub(super) fn unique_bodies<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<BodySpec>, D::Error> {
    let bodies = Vec::<BodySpec>::deserialize(d)?;
    let mut seen = HashSet::new();
    for (i, body) in bodies.iter().enumerate() {
        if !seen.insert(body.name.as_str()) {
            return Err(D::Error::custom(format!(
                "bodies[{i}]: duplicate body name `{}`",
                body.name
            )));
        }
    }
    Ok(bodies)
}
