//! The texture conformance suite: what every registered texture must do,
//! at every case its entry declares.
//!
//! | check | property |
//! |---|---|
//! | `finite` | finite, non-negative values at ordinary and hostile uvs (NaN, ±inf, ±1e30) |
//! | `bounded` | `eval <= max_value` per channel |
//!
//! The suite gives factories an in-memory image for any file name, so an
//! image texture is tested without files.

use super::{Encoding, ImageLoader, ImageTexture, TexParam, TextureContext, TextureRegistry};
use crate::error::Location;
use crate::math::{Pcg32, Rgb, Vec2};
use crate::registry::Conformance;
use crate::Result;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Serves an 8x8 checker of two colours for any path.
struct ConformanceImages;

impl ImageLoader for ConformanceImages {
    fn load(&self, path: &Path, _: Encoding) -> Result<Arc<ImageTexture>> {
        let texels =
            (0..64).map(|i| if (i / 8 + i % 8) % 2 == 0 { Rgb::new(0.9, 0.5, 0.1) } else { Rgb::new(0.05, 0.2, 1.0) });
        Ok(Arc::new(ImageTexture::from_texels(8, 8, texels.collect(), path.to_path_buf())))
    }
}

/// The context the suite builds textures with.
pub fn context() -> TextureContext {
    TextureContext { base_dir: PathBuf::new(), images: Arc::new(ConformanceImages) }
}

/// Runs the suite on entry `name` of `registry`; returns one line per
/// failure (empty: it passed), or why it could not run (no cases).
pub fn check_entry(registry: &TextureRegistry, name: &str) -> Vec<String> {
    let Some(entry) = registry.get(name) else { return vec![format!("texture '{name}' is not registered")] };
    let cases = match &entry.conformance {
        Conformance::Exempt(_) => return Vec::new(),
        Conformance::Cases(c) if c.is_empty() => {
            return vec![format!("texture '{name}' declares no conformance case: give its entry `with_cases`")]
        }
        Conformance::Cases(c) => c,
    };
    let ctx = context();
    let mut failures = Vec::new();
    for case in cases {
        let what = format!("texture '{name}' [{}]", case.label);
        match registry.create(name, &case.params, &ctx, &Location::default()) {
            Ok(t) => failures.extend(check(&t).into_iter().map(|f| format!("{what}: {f}"))),
            Err(e) => failures.push(format!("{what}: cannot be made: {e}")),
        }
    }
    failures
}

/// The checks on one texture.
pub fn check(t: &TexParam) -> Vec<String> {
    let max = t.max_value();
    let mut failures = Vec::new();
    if !(max.is_finite() && max.0.iter().all(|&c| c >= 0.0)) {
        failures.push(format!("max_value {:?} is not finite and non-negative", max.0));
    }
    let mut rng = Pcg32::new(7, 3);
    let hostile = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, 0.0, 1.0, -0.0];
    let uvs = (0..4096)
        .map(|_| Vec2::new(rng.next_f32() * 20.0 - 10.0, rng.next_f32() * 20.0 - 10.0))
        .chain(hostile.iter().flat_map(|&u| hostile.iter().map(move |&v| Vec2::new(u, v))));
    for uv in uvs {
        let v = t.eval(uv);
        if !(v.is_finite() && v.0.iter().all(|&c| c >= 0.0)) {
            failures.push(format!("finite: eval({uv}) = {:?}", v.0));
            break;
        }
        if v.0.iter().zip(max.0).any(|(&c, m)| c > m * (1.0 + 1e-5) + 1e-6) {
            failures.push(format!("bounded: eval({uv}) = {:?} exceeds max_value {:?}", v.0, max.0));
            break;
        }
    }
    failures
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registries::Registries;

    #[test]
    fn every_registered_texture_passes() {
        let r = Registries::with_builtins();
        let failures: Vec<String> = r.textures.names().flat_map(|n| check_entry(&r.textures, n)).collect();
        assert!(failures.is_empty(), "{}", failures.join("\n"));
        assert!(r.textures.names().count() >= 3);
    }

    #[test]
    fn a_texture_without_cases_fails_and_a_wrong_one_is_caught() {
        use crate::registry::{Entry, ParamSpec};
        let mut r = TextureRegistry::new("texture");
        let caseless: Entry<TexParam, TextureContext> =
            Entry::new("", Vec::<ParamSpec>::new(), |_, _| Ok(TexParam::constant(Rgb::WHITE)));
        r.register("caseless", caseless).unwrap();
        assert_eq!(
            check_entry(&r, "caseless"),
            ["texture 'caseless' declares no conformance case: give its entry `with_cases`"]
        );
        // A negative constant breaks `finite`.
        assert!(check(&TexParam::constant(Rgb::new(0.5, -0.1, 0.0))).iter().any(|f| f.contains("finite")));
    }
}
