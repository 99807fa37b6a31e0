//! What every section of a task file reads the same way: arrays of an exact length, finite
//! numbers within the limits, poses, and the context of an error (the file and the field).

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde::Deserialize;

use crate::limits::{self, at_most, LimitError};
use crate::tasks::TaskError;

/// Deserializes an optional array of exactly `N` values: serde's fixed-size arrays ignore extra
/// values (`position = [x, y, z, 5]` would load), so read a list and check its length.
pub(super) fn exact<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    exact_required(d).map(Some)
}

/// [`exact`] for a required array.
pub(super) fn exact_required<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let v: Vec<T> = Vec::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| serde::de::Error::invalid_length(n, &format!("exactly {N} values").as_str()))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPose {
    #[serde(default, deserialize_with = "exact")]
    position: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact")]
    rpy: Option<[f64; 3]>,
}

/// Where a task file is read: names the file in every error.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
}

impl Ctx<'_> {
    pub(super) fn err(&self, field: impl Into<String>, message: impl Into<String>) -> TaskError {
        TaskError::Field {
            file: self.file.to_owned(),
            field: field.into(),
            message: message.into(),
        }
    }

    pub(super) fn missing(&self, field: impl Into<String>, expected: &str) -> TaskError {
        self.err(field, format!("missing (expected {expected})"))
    }

    pub(super) fn finite(&self, field: &str, v: &[f64]) -> Result<(), TaskError> {
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(self.err(field, format!("expected finite numbers, found {x}")));
        }
        if let Some(x) = v.iter().find(|x| x.abs() > limits::MAX_ABS_COORDINATE) {
            return Err(LimitError::new(
                self.file,
                field,
                limits::number(*x),
                format!("magnitude at most {}", limits::MAX_ABS_COORDINATE),
            )
            .into());
        }
        Ok(())
    }

    pub(super) fn limit<T: PartialOrd + std::fmt::Display>(
        &self,
        field: &str,
        value: T,
        max: T,
    ) -> Result<T, TaskError> {
        Ok(at_most(self.file, field, value, max)?)
    }

    pub(super) fn pose(&self, field: &str, p: &RawPose) -> Result<Isometry3<f64>, TaskError> {
        let t = p
            .position
            .ok_or_else(|| self.missing(format!("{field}.position"), "[x, y, z]"))?;
        let r = p.rpy.unwrap_or([0.0; 3]);
        self.finite(field, &t)?;
        self.finite(field, &r)?;
        Ok(Isometry3::from_parts(
            Translation3::new(t[0], t[1], t[2]),
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
        ))
    }
}
