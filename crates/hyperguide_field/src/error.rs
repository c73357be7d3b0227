//! The typed error for bad parameters.

/// A parameter that cannot be used, named with its value.
///
/// Every constructor and `validate` method of this crate returns this type, so a caller can
/// show the user exactly which field to fix.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ParameterError {
    /// The value is NaN or infinite.
    #[error("`{field}` must be finite, got {value}")]
    NotFinite {
        /// The parameter's name.
        field: &'static str,
        /// The offending value.
        value: f32,
    },
    /// The value must be strictly positive.
    #[error("`{field}` must be > 0, got {value}")]
    NotPositive {
        /// The parameter's name.
        field: &'static str,
        /// The offending value.
        value: f32,
    },
    /// The value is finite and positive but outside the range the formula allows.
    #[error("`{field}` must be in {range}, got {value}")]
    OutOfRange {
        /// The parameter's name.
        field: &'static str,
        /// The offending value.
        value: f32,
        /// The allowed range, as text.
        range: &'static str,
    },
    /// The tuning is valid but the approach to the goal would overshoot (`ζ < 1`).
    ///
    /// Only the checked constructors ([`crate::Tuning::gains_without_overshoot`]) return it.
    #[error("the {motion} approach overshoots: damping ratio ζ = {zeta} < 1 ({hint})")]
    Overshoot {
        /// `"translational"` or `"rotational"`.
        motion: &'static str,
        /// The damping ratio of the linearised loop near the goal.
        zeta: f32,
        /// How to fix it.
        hint: &'static str,
    },
}

/// Checks that `value` is finite. Public so that the adapter's settings are checked, and
/// reported, the same way.
///
/// # Errors
/// [`ParameterError::NotFinite`] naming `field`.
pub fn finite(field: &'static str, value: f32) -> Result<f32, ParameterError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParameterError::NotFinite { field, value })
    }
}

/// Checks that `value` is finite and strictly positive.
///
/// # Errors
/// [`ParameterError::NotFinite`] or [`ParameterError::NotPositive`] naming `field`.
pub fn positive(field: &'static str, value: f32) -> Result<f32, ParameterError> {
    if finite(field, value)? > 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::NotPositive { field, value })
    }
}

/// Checks that `value` is finite and not negative (`f32::INFINITY` allowed means "no limit").
pub(crate) fn non_negative_or_infinite(
    field: &'static str,
    value: f32,
) -> Result<f32, ParameterError> {
    if value.is_nan() || value < 0.0 {
        Err(ParameterError::OutOfRange {
            field,
            value,
            range: "[0, +inf]",
        })
    } else {
        Ok(value)
    }
}
