//! The `mlt` plugin: exports [`bidir::MltPlugin`] (integrator `mlt`,
//! primary-sample-space Metropolis light transport over BDPT samples; the
//! code and its docs are in `plugins/bidir`). Build it with
//! `cargo build --release -p mlt` and load it with `--plugin mlt`.

caustic_plugin::export_plugin!(bidir::MltPlugin);
