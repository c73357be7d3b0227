//! `angular_damping` in files, the same in JSON and RON: `{ "uniform": κ }` or
//! `{ "ratio": ζ }`, and the last release's bare number.
//!
//! The derived enum form would be `ratio(ζ)` in RON, which a format-agnostic reader cannot
//! tell from `uniform(ζ)` once it also takes a bare number (RON's `deserialize_any` drops
//! the name), so both formats write the one-entry map that JSON's derived form already
//! is.

use std::fmt;

use serde::de::{Deserializer, Error, MapAccess, Visitor};
use serde::ser::{SerializeMap, Serializer};

use crate::gains::AngularDamping;

const FORMS: &str = "one of: { \"uniform\": κ } (one κ for every axis, 1/s), \
     { \"ratio\": ζ } (the damping ratio about every principal axis), \
     or a bare number κ (the last release's form, read as uniform)";

pub(crate) fn serialize_angular_damping<S: Serializer>(
    damping: &AngularDamping,
    s: S,
) -> Result<S::Ok, S::Error> {
    let (form, value) = match *damping {
        AngularDamping::Uniform(kappa) => ("uniform", kappa),
        AngularDamping::Ratio(zeta) => ("ratio", zeta),
    };
    let mut map = s.serialize_map(Some(1))?;
    map.serialize_entry(form, &value)?;
    map.end()
}

/// Reads any of the three forms; a bare number is read as `uniform`, with a warning.
pub(crate) fn angular_damping<'de, D: Deserializer<'de>>(d: D) -> Result<AngularDamping, D::Error> {
    d.deserialize_any(Forms)
}

struct Forms;

impl<'de> Visitor<'de> for Forms {
    type Value = AngularDamping;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(FORMS)
    }

    fn visit_f64<E: Error>(self, kappa: f64) -> Result<AngularDamping, E> {
        log::warn!(
            "hyperguide: `angular_damping: {kappa}` is the last release's form; read as \
             `{{ \"uniform\": {kappa} }}` (write that, or `{{ \"ratio\": 1.0 }}`)"
        );
        Ok(AngularDamping::Uniform(kappa as f32))
    }

    fn visit_i64<E: Error>(self, kappa: i64) -> Result<AngularDamping, E> {
        self.visit_f64(kappa as f64)
    }

    fn visit_u64<E: Error>(self, kappa: u64) -> Result<AngularDamping, E> {
        self.visit_f64(kappa as f64)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<AngularDamping, A::Error> {
        let Some(form) = map.next_key::<String>()? else {
            return Err(A::Error::custom(format!("an empty map; expected {FORMS}")));
        };
        let value: f32 = map.next_value()?;
        if map.next_key::<String>()?.is_some() {
            return Err(A::Error::custom(format!(
                "more than one form; expected {FORMS}"
            )));
        }
        match form.as_str() {
            "uniform" => Ok(AngularDamping::Uniform(value)),
            "ratio" => Ok(AngularDamping::Ratio(value)),
            other => Err(A::Error::custom(format!(
                "unknown form `{other}`; expected {FORMS}"
            ))),
        }
    }
}
