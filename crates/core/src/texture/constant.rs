//! One value everywhere. Every material parameter given as a number or an
//! rgb triple is this texture, and costs no lookup at shading time.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `value` | rgb | 0.5 | the colour |

use super::{BuiltinTexture, TextureContext};
use crate::math::{Rgb, Vec2};
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::Result;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantTexture(pub Rgb);

impl BuiltinTexture for ConstantTexture {
    const NAME: &'static str = "constant";
    const DOC: &'static str = "one colour everywhere";

    fn params() -> Vec<ParamSpec> {
        vec![param("value", ParamKind::Rgb, ParamValue::Float(0.5), "the colour")]
    }

    fn cases() -> Vec<Case> {
        vec![Case::new("defaults", Default::default()), Case::with("value=(1, 0, 0.25)", &[("value", ParamValue::Rgb([1.0, 0.0, 0.25]))])]
    }

    fn build(p: &CheckedParams, _: &TextureContext) -> Result<ConstantTexture> {
        Ok(ConstantTexture(p.rgb("value")))
    }

    #[inline]
    fn eval(&self, _: Vec2) -> Rgb {
        self.0
    }

    fn max_value(&self) -> Rgb {
        self.0
    }

    fn scalar_gradient(&self, _: Vec2) -> Vec2 {
        Vec2::ZERO
    }
}
