//! caustic-bench: measuring accuracy and speed. Image error metrics, the
//! comparison behind `caustic compare`, the time-vs-error harness behind
//! `caustic bench`, the numerical-stability suite behind `caustic stress`,
//! and the inputs of the ray-kernel benchmark.
//!
//! | module | what |
//! |---|---|
//! | [`memory`] | a process's resident memory from /proc |
//! | [`metrics`] | relMSE, RMSE, MAE, block averages |
//! | [`flip`] | mean LDR-FLIP (NVIDIA's reference implementation), and how HDR renders are displayed for it |
//! | [`size`] | refusing mismatched sizes, box-downsampling an integer multiple |
//! | [`compare`] | every metric in one call, as `compare` prints it |
//! | [`error_image`] | false-colour error PNGs (FLIP or relative squared error, magma ramp) |
//! | [`variant`] | the integrators a bench compares, by name |
//! | [`harness`] | runs the spp or time ladders of every scene and variant |
//! | [`settings`], [`progress`] | what a run is asked to do, and what it reports while running |
//! | [`reference`] | given or rendered-and-cached references |
//! | [`row`], [`report`] | the measured rungs, `bench.csv`, plots, the equal-time table |
//! | [`equal_time`] | which variant has the lowest error after T seconds |
//! | [`plot`] | log-log error-against-time figures, PNG and SVG |
//! | [`raybench`] | meshes and ray sets of the ray-kernel benchmark (`cargo bench --bench rays`) and the BVH tests |
//! | [`stress`] | scale invariance, light leaks, furnaces, hostile input, strategy agreement |
//! | [`fuzz`] | mutation fuzzing of every reader (`caustic fuzz`) |
//! | [`storm`] | a storm of valid and broken saves under a live session (`caustic storm`) |

pub mod compare;
pub mod equal_time;
pub mod error_image;
pub mod flip;
pub mod fuzz;
pub mod harness;
pub mod memory;
pub mod metrics;
pub mod plot;
pub mod progress;
pub mod raybench;
pub mod reference;
pub mod report;
pub mod row;
pub mod settings;
pub mod size;
pub mod storm;
pub mod stress;
pub mod variant;
