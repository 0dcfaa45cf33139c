//! Dense kernels that no dependency provides: real Schur form, matrix exponential and
//! fixed-small-size helpers. Nothing here knows about noise.
//!
//! - [`RealSchur`]: `A = Q T Qᵀ` with `Q` orthogonal and `T` upper quasi-triangular
//!   (standardized 2×2 blocks for complex-conjugate pairs), by Householder reduction to
//!   Hessenberg form and the Francis double-shift QR iteration. It is the basis of the
//!   Bartels–Stewart solvers in [`crate::lyapunov`].
//! - [`expm`]: the matrix exponential.

pub(crate) mod balance;
pub mod expm;
mod schur;
pub(crate) mod small;

pub use schur::RealSchur;
