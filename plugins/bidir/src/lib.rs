//! caustic's bidirectional integrators, exported by two plugin crates:
//! `plugins/bdpt` (integrator `bdpt`, bidirectional path tracing, Veach
//! 1997 chapter 10) and `plugins/mlt` (integrator `mlt`, Metropolis light
//! transport over BDPT samples, [`mlt`]). Build one with
//! `cargo build --release -p bdpt`, load it with `--plugin bdpt` and pick it
//! with `--integrator bdpt` (or `integrator: (type: "bdpt")` in a scene).
//! Each plugin library exports one entry; this crate has none, so both,
//! and the tests, link its code.
//!
//! `bdpt`'s parameters:
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `max_depth` | int | -1 | scattering events per path, as `path`'s (-1: the scene's render setting, else 5) |
//! | `rr_depth` | int | 3 | scattering events of a subpath before Russian roulette may end it |
//! | `mis` | string | `power` | `balance` or `power` heuristic over all strategies of a path length |
//! | `light_tracing` | bool | true | the t = 1 strategies: light subpath vertices connected to the camera and splatted |
//! | `light_paths` | float | 0.25 | light subpaths per camera sample, in (0, 1]: the probability that a sample traces one (for the s >= 2 and t = 1 strategies) |
//! | `debug_strategies` | string | "" | only these strategies, as `s,t` pairs separated by `;` (e.g. `1,2;2,2`); empty: all |
//! | `debug_unweighted` | bool | false | with `debug_strategies`: each strategy alone, without its MIS weight |
//!
//! Strategies are numbered as Veach and pbrt number them: `s` light
//! subpath vertices (the first on the light) and `t` camera subpath
//! vertices (the first the lens point) make a path of `s + t - 2`
//! scattering events. The MIS weights are computed in O(1) per connection
//! by the recursive quantities of Georgiev's "Implementing Vertex
//! Connection and Merging" (2012), restricted to connections
//! ([`bdpt`] and [`mis`] have the details).

pub mod bdpt;
mod bdpt_plugin;
pub mod mis;
pub mod mlt;

pub use bdpt::Bdpt;
pub use bdpt_plugin::{BdptPlugin, NAME};
pub use mis::Heuristic;
pub use mlt::{Mlt, MltPlugin};
