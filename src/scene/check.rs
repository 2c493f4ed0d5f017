//! The rules every number of a scene obeys, and the error that names the key breaking one.

use glam::DVec3;

use super::limits;

/// A broken rule: which key of its table is at fault, and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldError {
    /// The key (as spelled in the scene file) whose value breaks the rule.
    pub key: &'static str,
    /// What is wrong, in words.
    pub message: String,
}

impl FieldError {
    pub(super) fn new(key: &'static str, message: impl Into<String>) -> FieldError {
        FieldError {
            key,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

pub(super) fn check_range(key: &'static str, v: u32, lo: u32, hi: u32) -> Result<(), FieldError> {
    if v < lo || v > hi {
        return Err(FieldError::new(
            key,
            format!("{key} must be in {lo}..={hi}, got {v}"),
        ));
    }
    Ok(())
}

/// Which magnitude limit a number obeys.
#[derive(Clone, Copy)]
pub(super) enum Kind {
    /// A coordinate or length ([`limits::MAX_COORDINATE`]).
    Geometry,
    /// A colour, coefficient, intensity ([`limits::MAX_RADIOMETRIC`]).
    Radiometric,
}

impl Kind {
    fn limit(self) -> f64 {
        match self {
            Kind::Geometry => limits::MAX_COORDINATE,
            Kind::Radiometric => limits::MAX_RADIOMETRIC,
        }
    }
}

pub(super) fn check_finite(key: &'static str, v: f64, kind: Kind) -> Result<(), FieldError> {
    if !v.is_finite() {
        return Err(FieldError::new(
            key,
            format!("{key} must be a finite number, got {v}"),
        ));
    }
    if v.abs() > kind.limit() {
        return Err(FieldError::new(
            key,
            format!(
                "{key} must be a finite number of magnitude at most {:e}, got {v:e}",
                kind.limit()
            ),
        ));
    }
    Ok(())
}

pub(super) fn check_vec(key: &'static str, v: DVec3, kind: Kind) -> Result<(), FieldError> {
    if !v.is_finite() {
        return Err(FieldError::new(
            key,
            format!(
                "{key} must hold finite numbers, got [{}, {}, {}]",
                v.x, v.y, v.z
            ),
        ));
    }
    if v.abs().max_element() > kind.limit() {
        return Err(FieldError::new(
            key,
            format!(
                "{key} must hold finite numbers of magnitude at most {:e}, got [{:e}, {:e}, {:e}]",
                kind.limit(),
                v.x,
                v.y,
                v.z
            ),
        ));
    }
    Ok(())
}
