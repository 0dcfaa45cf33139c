//! Dimension checks of systems and output maps against the workspaces built for them.

use super::{LinearSystem, OutputMap};
use crate::error::{Error, Result};

/// An output map that knows its column count must act on `n` state components.
pub(crate) fn output_columns<O: OutputMap + ?Sized>(
    what: &'static str,
    outputs: &O,
    n: usize,
) -> Result<()> {
    match outputs.columns() {
        Some(c) if c != n => Err(Error::DimensionMismatch {
            what,
            expected: (outputs.output_dim(), n),
            found: (outputs.output_dim(), c),
        }),
        _ => Ok(()),
    }
}

/// The system passed to a step must have the dimensions the stepper was built for.
pub(crate) fn system_dims<S: LinearSystem + ?Sized>(system: &S, n: usize, m: usize) -> Result<()> {
    if system.state_dim() != n || system.noise_dim() != m {
        return Err(Error::DimensionMismatch {
            what: "system (state_dim, noise_dim) passed to the step",
            expected: (n, m),
            found: (system.state_dim(), system.noise_dim()),
        });
    }
    Ok(())
}
