//! Measuring accuracy and speed: image error metrics, the comparison
//! behind `caustic compare`, and the time-vs-error harness behind
//! `caustic bench`.
//!
//! | module | what |
//! |---|---|
//! | [`metrics`] | relMSE, RMSE, MAE, block averages |
//! | [`flip`] | mean LDR-FLIP (NVIDIA's reference implementation), and how HDR renders are displayed for it |
//! | [`size`] | refusing mismatched sizes, box-downsampling an integer multiple |
//! | [`compare`] | every metric in one call, as `compare` prints it |
//! | [`error_image`] | false-colour error PNGs (FLIP or relative squared error, magma ramp) |
//! | [`variant`] | the integrators a bench compares, by name |
//! | [`harness`] | spp and time ladders, the cached reference, CSV, plots |
//! | [`equal_time`] | which variant has the lowest error after T seconds |
//! | [`plot`] | log-log error-against-time figures, PNG and SVG |

pub mod compare;
pub mod equal_time;
pub mod error_image;
pub mod flip;
pub mod harness;
pub mod metrics;
pub mod plot;
pub mod size;
pub mod variant;
