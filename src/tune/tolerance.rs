//! The one tolerance policy of the regression checks: a re-computed figure (a golden study's
//! objective in `rehabtune check`, a reproduced claim's figure in the tests) must lie within
//! [`REGRESSION`] of its committed value, absolute. The runs are deterministic and every
//! transcendental function they call is computed by the project's own code (glibc's algorithms,
//! `core::exp`, `core::sincos`) or is the same libm call on every run, so a figure reproduces to
//! the bit; the tolerance only absorbs the last printed digit of a hand-edited file.

/// Absolute tolerance on a re-computed regression figure (the default `[check] tolerance` that a
/// study writes into its `best.toml`).
pub const REGRESSION: f64 = 1e-9;
