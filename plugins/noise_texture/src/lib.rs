//! A procedural texture as a caustic plugin: texture `noise`, fractal value
//! noise over UV space blending two colours.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `color0`, `color1` | rgb | 0.1, 0.9 | the colours at noise 0 and 1 |
//! | `scale` | float in [1e-3, 1e3] | 8 | noise cells per unit of u and v |
//! | `octaves` | int in [1, 8] | 4 | octaves summed, each at twice the frequency and half the amplitude |
//! | `seed` | int in [0, 1e6] | 0 | which noise |
//!
//! The noise is a smoothstep-interpolated lattice of hashed values in
//! [0, 1], so every value lies between the two colours and `max_value` is
//! their per-channel maximum. Load it with `--plugin noise_texture` and
//! name it in a scene: `textures: [(name: "marble", type: "noise",
//! params: {"scale": 4.0})]`.

use caustic_plugin::math::{hash_u64, Rgb, Vec2};
use caustic_plugin::registries::Registries;
use caustic_plugin::registry::{param, Case, ParamKind, ParamValue};
use caustic_plugin::texture::{texture_entry, PluginTexture};
use caustic_plugin::Plugin;

pub struct Noise {
    a: Rgb,
    b: Rgb,
    scale: f32,
    octaves: u32,
    seed: u64,
}

impl Noise {
    /// The lattice value at integer point (i, j) of octave `o`, in [0, 1).
    fn lattice(&self, i: i64, j: i64, o: u32) -> f32 {
        let h = hash_u64(self.seed ^ hash_u64(((i as u64) << 32) ^ (j as u64 & 0xffff_ffff) ^ ((o as u64) << 58)));
        (h >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Noise in [0, 1]: the octaves' weighted mean.
    fn value(&self, uv: Vec2) -> f32 {
        let (mut sum, mut weight, mut amp, mut freq) = (0.0, 0.0, 1.0, self.scale);
        for o in 0..self.octaves {
            // Wrapped per octave so huge UVs keep their fractional bits.
            let period = 1u64 << 20;
            let x = (uv.x * freq).rem_euclid(period as f32);
            let y = (uv.y * freq).rem_euclid(period as f32);
            let (x0, y0) = (x.floor(), y.floor());
            let (fx, fy) = (x - x0, y - y0);
            let s = |t: f32| t * t * (3.0 - 2.0 * t);
            let (sx, sy) = (s(fx), s(fy));
            let (i, j) = (x0 as i64, y0 as i64);
            let v00 = self.lattice(i, j, o);
            let v10 = self.lattice(i + 1, j, o);
            let v01 = self.lattice(i, j + 1, o);
            let v11 = self.lattice(i + 1, j + 1, o);
            let v = (v00 * (1.0 - sx) + v10 * sx) * (1.0 - sy) + (v01 * (1.0 - sx) + v11 * sx) * sy;
            sum += amp * v;
            weight += amp;
            amp *= 0.5;
            freq *= 2.0;
        }
        (sum / weight).clamp(0.0, 1.0)
    }
}

impl PluginTexture for Noise {
    fn eval(&self, uv: Vec2) -> Rgb {
        if !uv.is_finite() {
            return self.a;
        }
        let t = self.value(uv);
        self.a * (1.0 - t) + self.b * t
    }

    fn max_value(&self) -> Rgb {
        Rgb::new(self.a.r().max(self.b.r()), self.a.g().max(self.b.g()), self.a.b().max(self.b.b()))
    }
}

/// Registers texture `noise`.
pub struct NoiseTexturePlugin;

impl Plugin for NoiseTexturePlugin {
    fn name(&self) -> &str {
        "noise_texture"
    }

    fn build(&self, r: &mut Registries) -> caustic_plugin::Result<()> {
        let params = vec![
            param("color0", ParamKind::Rgb, ParamValue::Float(0.1), "colour at noise 0").range(0.0, 1e6),
            param("color1", ParamKind::Rgb, ParamValue::Float(0.9), "colour at noise 1").range(0.0, 1e6),
            param("scale", ParamKind::Float, ParamValue::Float(8.0), "noise cells per unit of u and v")
                .range(1e-3, 1e3),
            param("octaves", ParamKind::Int, ParamValue::Int(4), "octaves summed").range(1.0, 8.0),
            param("seed", ParamKind::Int, ParamValue::Int(0), "which noise").range(0.0, 1e6),
        ];
        let mut cases = Case::standard(&params);
        cases.push(Case::with(
            "coloured, fine",
            &[("color1", ParamValue::Rgb([1.0, 0.3, 0.05])), ("scale", ParamValue::Float(100.0))],
        ));
        let entry = texture_entry("fractal value noise blending two colours", params, |p, _| {
            Ok(Noise {
                a: p.rgb("color0"),
                b: p.rgb("color1"),
                scale: p.float("scale") as f32,
                octaves: p.int("octaves") as u32,
                seed: p.int("seed") as u64,
            })
        });
        r.textures.register("noise", entry.with_cases(cases))
    }
}

caustic_plugin::export_plugin!(NoiseTexturePlugin);
