//! `caustic plugins`: every registered name with its doc and parameters,
//! and the plugin folders searched.

use anyhow::Result;
use std::path::PathBuf;

pub fn run(extra: &[PathBuf]) -> Result<i32> {
    for d in caustic::plugin::search_paths() {
        println!("plugin folder: {}", d.display());
    }
    let r = super::registries(extra)?;
    let print = |kind: &str, entries: Vec<(&str, &str, &str, Vec<&caustic::registry::ParamSpec>)>| {
        println!("{kind}:");
        for (name, doc, origin, params) in entries {
            println!("  {name:<14} {doc}{}", if origin == "built-in" { String::new() } else { format!(" [{origin}]") });
            for p in params {
                let default = p.default.as_ref().map_or("required".to_string(), |d| format!("default {d}"));
                let allowed = match (p.range, p.choices) {
                    (Some((lo, hi)), _) => format!(" [{}, {}]", number(lo), number(hi)),
                    (None, c) if !c.is_empty() => format!(" ({})", c.join(" | ")),
                    _ => String::new(),
                };
                println!("      {:<16} {:<16} {:<22} {}{allowed}", p.name, p.kind.name(), default, p.doc);
            }
        }
    };
    macro_rules! list {
        ($reg:expr) => {
            $reg.entries().map(|(n, e)| (n, e.doc, e.origin.as_str(), e.params.iter().collect())).collect()
        };
    }
    print("bxdfs", list!(r.bxdfs));
    // Not a registry entry: what every material takes besides its BxDF's own.
    let frame = caustic::shading::frame_params();
    print(
        "every material (built-in or plugin) also takes",
        vec![("(shading frame)", "normal or bump map bending the shading normal", "built-in", frame.iter().collect())],
    );
    print("textures", list!(r.textures));
    print("lights", list!(r.lights));
    print("integrators", list!(r.integrators));
    print("samplers", list!(r.samplers));
    print("light samplers", list!(r.light_samplers));
    print("media", list!(r.media));
    Ok(0)
}
/// Short: 1e20 rather than twenty digits.
fn number(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}
