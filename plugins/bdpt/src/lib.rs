//! The `bdpt` plugin: exports [`bidir::BdptPlugin`] (integrator `bdpt`,
//! bidirectional path tracing; the code and its docs are in `plugins/bidir`,
//! shared with the `mlt` plugin). Build it with
//! `cargo build --release -p bdpt` and load it with `--plugin bdpt`.

caustic_plugin::export_plugin!(bidir::BdptPlugin);
