//! Two colours in squares over UV space.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `color0` | rgb | 0.4 | squares where floor(u s) + floor(v s) is even |
//! | `color1` | rgb | 0.2 | the others |
//! | `scale` | float | 10 | s: squares per unit of u and v |

use super::{BuiltinTexture, TextureContext};
use crate::math::{Rgb, Vec2};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;

#[derive(Clone, Copy, Debug)]
pub struct Checkerboard {
    pub a: Rgb,
    pub b: Rgb,
    pub scale: f32,
}

impl BuiltinTexture for Checkerboard {
    const NAME: &'static str = "checkerboard";
    const DOC: &'static str = "two colours in squares over UV space";

    fn params() -> Vec<ParamSpec> {
        vec![
            param("color0", ParamKind::Rgb, ParamValue::Float(0.4), "first colour"),
            param("color1", ParamKind::Rgb, ParamValue::Float(0.2), "second colour"),
            param("scale", ParamKind::Float, ParamValue::Float(10.0), "squares per unit of u and v"),
        ]
    }

    fn cases() -> Vec<Case> {
        vec![Case::new("defaults", Default::default()), Case::with("scale=1e6", &[("scale", ParamValue::Float(1e6))])]
    }

    fn build(p: &CheckedParams, _: &TextureContext) -> Result<Checkerboard> {
        Ok(Checkerboard { a: p.rgb("color0"), b: p.rgb("color1"), scale: p.float("scale") as f32 })
    }

    #[inline]
    fn eval(&self, uv: Vec2) -> Rgb {
        let (i, j) = ((uv.x * self.scale).floor() as i64, (uv.y * self.scale).floor() as i64);
        if (i + j).rem_euclid(2) == 0 {
            self.a
        } else {
            self.b
        }
    }

    fn max_value(&self) -> Rgb {
        Rgb::new(self.a.r().max(self.b.r()), self.a.g().max(self.b.g()), self.a.b().max(self.b.b()))
    }

    /// Zero: the squares are flat (the steps have no derivative), so a
    /// checkerboard bump map bends nothing.
    fn scalar_gradient(&self, _: Vec2) -> Vec2 {
        Vec2::ZERO
    }
}
