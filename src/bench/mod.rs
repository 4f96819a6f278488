//! Measuring accuracy: image error metrics (and, later, the time-vs-error
//! harness).

pub mod metrics;
