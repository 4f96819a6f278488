//! The shading frame at a hit: the BxDF's local z (the shading normal) and
//! x (the tangent), which `Scene::shade` makes for every integrator.
//!
//! By default the frame is the interpolated normal with a fixed tangent
//! ([`Frame::from_z`]): an isotropic BxDF does not see the tangent. A
//! material's [`FrameRule`] changes that:
//!
//! - **UV tangents**: an anisotropic BxDF (`alpha_u` ≠ `alpha_v`,
//!   principled `anisotropic`) and every perturbed material take x along
//!   ∂p/∂u, the direction in which the mesh's u grows, made orthogonal to
//!   the shading normal (Mitsuba 3's and pbrt-v4's convention). A triangle
//!   without UVs, or with degenerate ones, keeps the fixed tangent.
//! - **Normal maps** (Mitsuba's `normalmap`): the texture's colour c is a
//!   normal 2c − 1 in the frame (∂p/∂u, n × ∂p/∂u, n) of the interpolated
//!   normal n; x then follows ∂p/∂u again. The texture is data: read it
//!   with `raw: true`.
//! - **Bump maps** (Mitsuba's `bumpmap`): the surface displaced by
//!   `scale`·h along its normal, h the texture's first channel; with g the
//!   gradient of `scale`·h in uv, ∂p/∂u' = ∂p/∂u + n (g_u − n·∂p/∂u) (and
//!   the same in v), n' = ∂p/∂u' × ∂p/∂v' on the geometric normal's side,
//!   x along ∂p/∂u' (Mitsuba 3's formula). Image textures give the exact
//!   derivative of their bilinear interpolation.
//!
//! The perturbed normal then faces the viewer as the interpolated one does
//! ([`orient_normals`]): where it would face away from a viewer the
//! surface faces, the geometric normal shades.
//!
//! `Scene::shade` applies the material's rule at a hit; this module knows
//! no scene.

use crate::bxdf::{Bxdf, BxdfFlags};
use crate::context::BuildContext;
use crate::error::{Error, ErrorKind, Location, Result};
use crate::math::{Frame, Vec2, Vec3};
use crate::registry::{param, CheckedParams, ParamKind, ParamSpec, ParamValue, Params};
use crate::texture::TexParam;

/// The parameters every material takes besides its BxDF's own, built-in
/// or plugin: they make its [`Perturbation`] ([`perturbation`]).
pub fn frame_params() -> Vec<ParamSpec> {
    vec![
        param(
            "normal_map",
            ParamKind::Spectrum,
            ParamValue::Rgb([0.5, 0.5, 1.0]),
            "tangent-space normal map: 2 rgb - 1 in (dp/du, n x dp/du, n); an image with raw: true",
        ),
        param(
            "bump_map",
            ParamKind::FloatTexture,
            ParamValue::Float(0.0),
            "height field (first channel) displacing the surface by bump_scale * h along its normal",
        ),
        param("bump_scale", ParamKind::Float, ParamValue::Float(1.0), "scene units of a height of 1"),
    ]
}

/// Moves the [`frame_params`] out of a material's parameters: returns
/// them, and leaves the BxDF's own.
pub fn take_frame_params(params: &mut Params) -> Params {
    let mut out = Params::new();
    for spec in frame_params() {
        let loc = params.locations.0.remove(spec.name);
        if let Some(v) = params.remove(spec.name) {
            out.set(spec.name, v, loc);
        }
    }
    out
}

/// The perturbation [`take_frame_params`]' parameters ask for; `at` is the
/// material's location. A normal map and a bump map together, or a
/// `bump_scale` without a bump map, are errors.
pub fn perturbation(params: &Params, ctx: &BuildContext, at: &Location) -> Result<Perturbation> {
    let specs = frame_params();
    let p = CheckedParams::check(params, &specs, "a material", at)?;
    match (p.is_given("normal_map"), p.is_given("bump_map")) {
        (true, true) => Err(Error::new(ErrorKind::BadValue, "give normal_map or bump_map, not both").or_at(at.clone())),
        (true, false) => Ok(Perturbation::NormalMap(ctx.tex_param(&p, "normal_map")?)),
        (false, true) => {
            Ok(Perturbation::BumpMap { height: ctx.tex_param(&p, "bump_map")?, scale: p.float("bump_scale") as f32 })
        }
        (false, false) if p.is_given("bump_scale") => {
            Err(Error::new(ErrorKind::Missing, "bump_scale without bump_map").or_at(at.clone()))
        }
        (false, false) => Ok(Perturbation::None),
    }
}

/// How a material bends its shading normal.
#[derive(Clone, Debug, Default)]
pub enum Perturbation {
    #[default]
    None,
    /// A tangent-space normal map.
    NormalMap(TexParam),
    /// A height field and the world-space length of a height of 1.
    BumpMap { height: TexParam, scale: f32 },
}

/// How a material's shading frame is made (the module docs).
#[derive(Clone, Debug, Default)]
pub struct FrameRule {
    pub perturbation: Perturbation,
    /// The tangent follows the mesh's UVs.
    pub uv_tangent: bool,
}

impl FrameRule {
    /// The rule for a material: UV tangents when the BxDF is anisotropic
    /// or the normal is perturbed.
    pub fn new(perturbation: Perturbation, anisotropic: bool) -> FrameRule {
        let uv_tangent = anisotropic || !matches!(perturbation, Perturbation::None);
        FrameRule { perturbation, uv_tangent }
    }

    /// Whether the frame is the default one (no UV reads, no lookups);
    /// otherwise making it reads the hit's UVs.
    #[inline]
    pub fn is_plain(&self) -> bool {
        !self.uv_tangent
    }

    /// The geometric normal and the shading frame at a hit whose normals
    /// are `ng` and `ns` (unoriented, as `SurfaceHit` has them) and whose
    /// triangle's ∂p/∂u, ∂p/∂v are `derivatives` (`None`: no usable UVs),
    /// seen from `wo`. For a rule that is not [plain](Self::is_plain).
    pub fn frame(
        &self,
        ng: Vec3,
        ns: Vec3,
        uv: Vec2,
        derivatives: Option<(Vec3, Vec3)>,
        wo: Vec3,
        transmission: bool,
    ) -> (Vec3, Frame) {
        let fixed = Frame::from_z(ns);
        let (dpdu, dpdv) = derivatives.unwrap_or((fixed.x, fixed.y));
        let (n, tangent) = match &self.perturbation {
            Perturbation::None => (ns, dpdu),
            Perturbation::NormalMap(map) => {
                let c = map.eval(uv);
                let local = Vec3::new(2.0 * c.0[0] - 1.0, 2.0 * c.0[1] - 1.0, 2.0 * c.0[2] - 1.0);
                let n = Frame::from_z_x(ns, dpdu).to_world(local).normalize_or_zero();
                (if n.is_finite() && n != Vec3::ZERO { n } else { ns }, dpdu)
            }
            Perturbation::BumpMap { height, scale } => {
                let g = height.scalar_gradient(uv) * *scale;
                let du = dpdu + ns * (g.x - ns.dot(dpdu));
                let dv = dpdv + ns * (g.y - ns.dot(dpdv));
                let n = du.cross(dv).normalize_or_zero();
                if n.is_finite() && n != Vec3::ZERO {
                    (if n.dot(ng) < 0.0 { -n } else { n }, du)
                } else {
                    (ns, dpdu)
                }
            }
        };
        let (ng, n) = orient_normals(ng, n, wo, transmission);
        (ng, Frame::from_z_x(n, tangent))
    }
}

/// What a BxDF at a hit needs: the model with its parameters resolved,
/// its lobes, and the normals it shades with, seen from `wo`.
#[derive(Clone, Copy, Debug)]
pub struct Shading<'a> {
    pub bxdf: Bxdf<'a>,
    pub flags: BxdfFlags,
    /// The geometric normal, on the side `orient_normals` chose.
    pub ng: Vec3,
    /// z: the shading normal.
    pub frame: Frame,
}

/// The geometric and shading normals a BxDF shades with, seen from `wo`
/// (pointing back along the ray that arrived). Opaque surfaces face the
/// viewer (the course renderer flipped the normal toward the incoming
/// ray); refractive ones keep their outside, so that wo below the horizon
/// means the ray is inside. A shading normal (interpolated or perturbed)
/// can face away from a viewer the surface faces (silhouettes of coarse
/// meshes): an opaque BxDF would see wo below its horizon and reflect
/// nothing, a visible energy loss in a white furnace, so the geometric
/// normal shades there.
#[inline]
pub fn orient_normals(ng: Vec3, ns: Vec3, wo: Vec3, transmission: bool) -> (Vec3, Vec3) {
    let (ng, ns) = if !transmission && ng.dot(wo) < 0.0 { (-ng, -ns) } else { (ng, ns) };
    let ns = if !transmission && ns.dot(wo) <= 0.0 { ng } else { ns };
    (ng, ns)
}

/// ∂p/∂u and ∂p/∂v of a triangle with positions `p` and texture
/// coordinates `t` (pbrt's), `None` where the UVs are degenerate.
pub fn uv_derivatives(p: &[Vec3; 3], t: &[Vec2; 3]) -> Option<(Vec3, Vec3)> {
    let (duv02, duv12) = (t[0] - t[2], t[1] - t[2]);
    let (dp02, dp12) = (p[0] - p[2], p[1] - p[2]);
    let det = duv02.x * duv12.y - duv02.y * duv12.x;
    let dpdu = (dp02 * duv12.y - dp12 * duv02.y) / det;
    let dpdv = (dp12 * duv02.x - dp02 * duv12.x) / det;
    // A determinant too small for the positions' scale gives non-finite
    // or huge derivatives: no usable parameterisation.
    let ok = det.abs() > 1e-12 && dpdu.is_finite() && dpdv.is_finite() && dpdu.cross(dpdv).length_squared() > 0.0;
    ok.then_some((dpdu, dpdv))
}
