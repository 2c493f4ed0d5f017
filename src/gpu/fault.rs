//! The faults a render can be asked to inject, for the tests of what they break.

use crate::{Error, Result};

/// Faults injected for tests ([`GpuRenderer::with_fault`](super::GpuRenderer::with_fault);
/// the binary takes them from the WHITTED_FAULT environment variable, docs/command-line.md, "Environment variables").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// `device-lost`: the device is destroyed after the first dispatch.
    DeviceLost,
    /// `unbounded-loops`: no loop budget, which brings back what it prevents (rays lost under
    /// llvmpipe's loop cap), and the self-check that then fails the render;
    /// `unbounded-loops-unchecked`: the same without the self-check, which writes the image
    /// with rays missing as releases before the budget did. The negative controls of the tests
    /// that rely on the budget and on the check.
    UnboundedLoops {
        /// The self-check stays on.
        checked: bool,
    },
    /// `shifted-placements`: the hardware traversal's top level places every instance's
    /// structure a tenth of the scene's extent off where its instance record (which the
    /// shader's own tests use) puts it: the negative control of the hardware parity tests.
    ShiftedPlacements,
}

impl Fault {
    /// The fault WHITTED_FAULT names (none when it is unset or empty); any other value is an
    /// error, so that a misspelt fault is not a test that silently injects nothing.
    pub fn from_env() -> Result<Option<Fault>> {
        let Some(v) = std::env::var_os("WHITTED_FAULT") else {
            return Ok(None);
        };
        match v.to_str() {
            Some("") => Ok(None),
            Some("device-lost") => Ok(Some(Fault::DeviceLost)),
            Some("unbounded-loops") => Ok(Some(Fault::UnboundedLoops { checked: true })),
            Some("unbounded-loops-unchecked") => Ok(Some(Fault::UnboundedLoops { checked: false })),
            Some("shifted-placements") => Ok(Some(Fault::ShiftedPlacements)),
            _ => Err(Error::Environment(format!(
                "WHITTED_FAULT={}: expected device-lost, unbounded-loops, unbounded-loops-unchecked or shifted-placements",
                crate::escape(&v.to_string_lossy(), 60)
            ))),
        }
    }
}
