//! The principled BSDF as Mitsuba 3 defines it (`src/bsdfs/principled.cpp`,
//! `principledhelpers.h`; after Burley 2012 and 2015): a diffuse base with
//! retro-reflection, fake subsurface and sheen, a GGX specular lobe that
//! blends a dielectric and a (Schlick) metal, a GGX transmission lobe, and
//! a GTR1 clearcoat.
//!
//! | field | Mitsuba 3 | type | default | meaning |
//! |---|---|---|---|---|
//! | `base_color` | `base_color` | rgb or texture | 0.5 | colour of the diffuse base, the metal's F0, the tints |
//! | `roughness` | `roughness` | float or texture | 0.5 | α = max(0.001, roughness²) of the main lobes |
//! | `anisotropic` | `anisotropic` | float or texture | 0 | aspect = √(1 - 0.9 a): αx = max(0.001, r²/aspect), αy = max(0.001, r² aspect) |
//! | `metallic` | `metallic` | float or texture | 0 | blend towards the metal (Schlick F with F0 = base_color) |
//! | `spec_trans` | `spec_trans` | float or texture | 0 | share of the dielectric that transmits |
//! | `eta` | `eta` or `specular` | float | from `specular` | relative IOR: [`principled_eta`] |
//! | (`specular`) | `specular` | float | 0.5 | F0 = 0.08 specular, so eta = 2/(1 - √(0.08 s)) - 1 (1.5 at 0.5); exclusive with `eta` |
//! | `spec_tint` | `spec_tint` | float or texture | 0 | share of the dielectric reflection tinted towards base_color |
//! | `sheen` | `sheen` | float or texture | 0 | sheen lobe weight |
//! | `sheen_tint` | `sheen_tint` | float or texture | 0 | tint of the sheen towards base_color |
//! | `flatness` | `flatness` | float or texture | 0 | blend of the diffuse towards the Hanrahan–Krueger-like fake subsurface |
//! | `clearcoat` | `clearcoat` | float or texture | 0 | clearcoat weight (the lobe carries 1/4 of it) |
//! | `clearcoat_gloss` | `clearcoat_gloss` | float or texture | 0 | clearcoat α = lerp(0.1, 0.001, gloss) |
//! | `subsurface` | (ours) | float or texture | 0 | share of the diffuse base that is a random walk: a GGX window into an interior medium (below) |
//! | `subsurface_color`, `subsurface_radius`, `subsurface_anisotropy` | (ours) | rgb, rgb, float | base_color, 0.1, 0 | the walk's medium, by [`subsurface_medium`] |
//! | `diffuse_sampling_rate` | `diffuse_reflectance_sampling_rate` | float | 1 | sampling weight of the cosine lobe |
//! | `specular_sampling_rate` | `main_specular_sampling_rate` | float | 1 | sampling weight of the main lobes |
//! | `clearcoat_sampling_rate` | `clearcoat_sampling_rate` | float | 1 | sampling weight of the clearcoat (the docs say 0, the code reads 1) |
//!
//! Notation: F_d(θ) = exact dielectric Fresnel, S(c) = (1 - c)⁵, Schlick(F0, c) =
//! F0 + (1 - F0) S(c') with c' = |c| if the path's relative IOR > 1 else
//! cos θt (Mitsuba's `calc_schlick`), lum = Mitsuba's luminance
//! (0.212671, 0.715160, 0.072169), tint = base_color / lum (1 if lum = 0).
//! With brdf = (1 - metallic)(1 - spec_trans)(1 - subsurface) and bsdf =
//! (1 - metallic)(spec_trans + (1 - spec_trans) subsurface) (Mitsuba's for
//! subsurface = 0),
//! wh the (generalised) half vector flipped to z > 0, D and G1·G1 the
//! GGX distribution with separable masking, for wo above the surface
//! (`front`) and wi:
//!
//! - **specular reflection** F_p D G / (4 |cos θo cos θi|), with
//!   F_p = (1 - m)(1 - spec_tint) F_d + m Schlick(base_color) +
//!   (1 - m) spec_tint Schlick(tint F0(eta)); seen from inside only the
//!   dielectric part remains, F_p = bsdf F_d;
//! - **transmission** ((1 - m) spec_trans √base_color + (1 - m)(1 -
//!   spec_trans) subsurface) · Walter's BTDF with F_d (see
//!   roughdielectric.rs), /etap² in radiance mode; the subsurface share is
//!   white (its medium gives the colour);
//! - **a walk's exit**: with a subsurface medium, seen from inside the
//!   boundary is a lossless GGX dielectric (F_d reflection, white 1 - F_d
//!   transmission) whatever the share at that point, so light that entered
//!   leaves and the look mixes linearly in `subsurface`; not reciprocal
//!   with the entry below a share of 1 (volpath traces from the camera);
//! - **clearcoat** (front only) 0.25 clearcoat · Schlick(0.04) D_gtr1 G_cc,
//!   G_cc the separable GGX masking with α = 0.25; note that the lobe has
//!   no 1/(4 cos θo cos θi) (as in Burley's reference code), Mitsuba's
//!   definition kept here;
//! - **diffuse** (front only) brdf · base_color/π · lerp(f_d + f_r, f_ss, flatness),
//!   f_d = (1 - S(cos θo)/2)(1 - S(cos θi)/2), Rr = 2 roughness cos² θd,
//!   f_r = Rr (Fo + Fi + Fo Fi (Rr - 1)), f_ss the fake subsurface;
//! - **sheen** (front only) sheen (1 - m) S(cos θd) lerp(1, tint, sheen_tint).
//!
//! Sampling (Mitsuba's): lobe probabilities ∝ diffuse brdf·rate_d,
//! clearcoat 0.25·clearcoat·rate_c, specular reflection
//! rate_s (1 - bsdf (1 - F_d(wo·m))), transmission rate_s bsdf (1 - F_d(wo·m)),
//! with m the visible normal drawn for the main lobes; from inside only
//! reflection (F_d) and transmission (1 - F_d). Their sum is independent
//! of m on the front side, which is what makes `pdf` (which evaluates
//! F_d at the half vector of (wo, wi)) the exact density of `sample_f`.
//!
//! **Lobe culling.** [`PrincipledBxdf::as_conductor`] gives the
//! equivalent [`RoughConductorBxdf`] of a pure metal (metallic = 1, no
//! clearcoat), for the material to build instead. [`PrincipledBxdf::new`] resolves the per-hit
//! parameters into [`PrincipledLobes`]: a lobe whose weight is zero at this
//! hit (metallic = 1: no diffuse, sheen, transmission; spec_trans = 0: no
//! transmission; clearcoat = 0, sheen = 0, flatness = 0, spec_tint = 0,
//! metallic = 0) costs nothing in `f`, `pdf` or `sample_f`. The result is
//! the same as evaluating the zero lobe, so this is Mitsuba's `m_has_*`
//! flags, decided per hit instead of per material.
//!
//! Where this differs from Mitsuba 3: (1) seen from inside, a BSDF
//! without transmission has pdf 0 (Mitsuba returns a nonzero pdf next to
//! f = 0 and a failed sample); (2) sheen is evaluated whenever its own
//! mask holds, as Mitsuba's vectorised (LLVM/CUDA) variants do; its
//! `scalar_*` variants skip sheen when the diffuse weight is 0
//! (spec_trans = 1, metallic < 1); (3) f32 rounding.

use super::fresnel::ConductorFresnel;
use super::fresnel::{schlick_f0, schlick_weight};
use super::gtr1::Gtr1;
use super::microfacet::{reflect, refract_about, Masking, MicrofacetDistribution, MicrofacetKind};
use super::subsurface::subsurface_medium;
use super::RoughConductorBxdf;
use super::{BsdfSample, BuiltinMaterial, BxdfFlags, BxdfModel, TransportMode};
use crate::context::BuildContext;
use crate::math::{warp, Rgb, Vec2, Vec3, INV_PI};
use crate::medium::Homogeneous;
use crate::registry::{param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue};
use crate::texture::TexParam;
use crate::Result;

/// The per-hit parameters (the table above), `eta` already resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrincipledParams {
    pub base_color: Rgb,
    pub roughness: f32,
    pub anisotropic: f32,
    pub metallic: f32,
    pub spec_trans: f32,
    pub eta: f32,
    pub spec_tint: f32,
    pub sheen: f32,
    pub sheen_tint: f32,
    pub flatness: f32,
    pub clearcoat: f32,
    pub clearcoat_gloss: f32,
    /// Share of the diffuse base that enters the interior medium instead
    /// (the random walk of `subsurface`).
    pub subsurface: f32,
    /// Whether the material has that interior medium: from inside, the
    /// walk leaves through a lossless dielectric boundary, whatever the
    /// share at the exit.
    pub subsurface_walk: bool,
    pub diffuse_sampling_rate: f32,
    pub specular_sampling_rate: f32,
    pub clearcoat_sampling_rate: f32,
}

impl Default for PrincipledParams {
    /// Mitsuba 3's defaults (eta from specular = 0.5).
    fn default() -> Self {
        PrincipledParams {
            base_color: Rgb::splat(0.5),
            roughness: 0.5,
            anisotropic: 0.0,
            metallic: 0.0,
            spec_trans: 0.0,
            eta: principled_eta(None, None, false),
            spec_tint: 0.0,
            sheen: 0.0,
            sheen_tint: 0.0,
            flatness: 0.0,
            clearcoat: 0.0,
            clearcoat_gloss: 0.0,
            subsurface: 0.0,
            subsurface_walk: false,
            diffuse_sampling_rate: 1.0,
            specular_sampling_rate: 1.0,
            clearcoat_sampling_rate: 1.0,
        }
    }
}

/// Mitsuba 3's resolution of the relative IOR, per material: `eta` if
/// given (1 becomes 1.001 when the material has a `spec_trans` parameter),
/// else from `specular` (default 0.5; 0 becomes 1e-3 with `spec_trans`),
/// eta = 2 / (1 - √(0.08 specular)) - 1. `has_spec_trans` is whether the
/// scene gives `spec_trans` at all (a texture, or a nonzero float).
pub fn principled_eta(eta: Option<f32>, specular: Option<f32>, has_spec_trans: bool) -> f32 {
    match eta {
        Some(e) if has_spec_trans && e == 1.0 => 1.001,
        Some(e) => e,
        None => {
            let mut s = specular.unwrap_or(0.5);
            if has_spec_trans && s == 0.0 {
                s = 1e-3;
            }
            2.0 / (1.0 - (0.08 * s).sqrt()) - 1.0
        }
    }
}

/// The GGX distribution of the main lobes: α = roughness², stretched by
/// `anisotropic`, floored at 0.001.
#[inline]
pub fn principled_distribution(roughness: f32, anisotropic: f32) -> MicrofacetDistribution {
    let r2 = roughness * roughness;
    let aspect = (1.0 - 0.9 * anisotropic).sqrt();
    MicrofacetDistribution::new(MicrofacetKind::Ggx, (r2 / aspect).max(0.001), (r2 * aspect).max(0.001))
}

/// Which lobes have a nonzero weight at this hit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PrincipledLobes {
    pub diffuse: bool,
    pub flatness: bool,
    pub sheen: bool,
    pub clearcoat: bool,
    pub transmission: bool,
    pub metal: bool,
    pub spec_tint: bool,
    /// The boundary seen from inside a subsurface walk: a lossless
    /// dielectric (reflection F_d, white transmission 1 - F_d).
    pub walk_exit: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct PrincipledBxdf {
    pub params: PrincipledParams,
    pub lobes: PrincipledLobes,
    /// GGX of the main lobes.
    pub distribution: MicrofacetDistribution,
    clearcoat_distribution: Gtr1,
    /// (1 - metallic)(1 - spec_trans)(1 - subsurface) and (1 - metallic)
    /// (spec_trans + (1 - spec_trans) subsurface): the diffuse and the
    /// dielectric window's weights.
    #[allow(dead_code)] // kept beside bsdf for the record; diffuse_colour folds it in
    brdf: f32,
    bsdf: f32,
    /// base_color / lum, or 1 where lum = 0.
    tint: Rgb,
    /// The transmission's weight and colour: √base_color for spec_trans's
    /// share, white for subsurface's (the medium gives the colour).
    trans_colour: Rgb,
    /// base_color · brdf / π.
    diffuse_colour: Rgb,
    /// Front-side probabilities of the diffuse and clearcoat lobes, and the
    /// main lobes' share (all normalised by their constant sum).
    front_diffuse: f32,
    front_clearcoat: f32,
    front_main: f32,
    /// Whether the dielectric Fresnel term's value matters (transmission,
    /// or a dielectric share in the reflection).
    needs_dielectric_fresnel: bool,
    /// Evaluate reflection's Fresnel terms at wo·wh exactly as Mitsuba
    /// does (only the regression test, whose wo is not a unit vector, needs
    /// it; see `eval`).
    incident_cosine: bool,
}

/// Mitsuba's luminance weights (slightly different from Rec. 709's rounding).
fn mitsuba_luminance(c: Rgb) -> f32 {
    c.r() * 0.212671 + c.g() * 0.715160 + c.b() * 0.072169
}

/// Mitsuba's `fresnel()`: the exact dielectric term, equal to
/// [`super::fresnel::fresnel_dielectric`] for |cos_i| ≤ 1 but not clamped,
/// so that Mitsuba's regression values (computed with an unnormalised
/// direction) are reproduced; 0 for eta = 1, 1 at cos_i = 0.
#[inline]
fn dielectric_fresnel(cos_i: f32, eta: f32) -> f32 {
    if eta == 1.0 {
        return 0.0;
    }
    let c = cos_i.abs();
    if c == 0.0 {
        return 1.0;
    }
    let eta_it = if cos_i >= 0.0 { eta } else { 1.0 / eta };
    let cos_t = (1.0 - (1.0 - cos_i * cos_i) / (eta_it * eta_it)).max(0.0).sqrt();
    let a_s = (c - eta_it * cos_t) / (c + eta_it * cos_t);
    let a_p = (cos_t - eta_it * c) / (cos_t + eta_it * c);
    0.5 * (a_s * a_s + a_p * a_p)
}

/// Mitsuba's `calc_schlick`: Schlick with the cosine on the optically
/// thinner side (cos θt when the path goes into the thinner medium).
#[inline]
fn schlick(f0: Rgb, cos_i: f32, eta: f32) -> Rgb {
    let eta_it = if cos_i >= 0.0 { eta } else { 1.0 / eta };
    let w = if eta_it > 1.0 {
        schlick_weight(cos_i.abs())
    } else {
        let cos_t2 = 1.0 - (1.0 - cos_i * cos_i) / (eta_it * eta_it);
        schlick_weight(cos_t2.max(0.0).sqrt())
    };
    f0.map(|f| w + f * (1.0 - w))
}

/// Mitsuba's `smith_ggx1` for the clearcoat: isotropic GGX masking with
/// its own α, 1 at normal incidence, 0 for a facet seen from behind.
#[inline]
fn clearcoat_g1(v: Vec3, wm: Vec3, alpha: f32) -> f32 {
    if v.dot(wm) * v.z <= 0.0 {
        return 0.0;
    }
    if v.z == 1.0 {
        return 1.0;
    }
    let cos2 = v.z * v.z;
    let tan2 = (1.0 - cos2) / cos2;
    2.0 / (1.0 + (1.0 + alpha * alpha * tan2).sqrt())
}

/// Both directions see the facet wm from the side wo is on (`reflection`)
/// or from opposite sides (refraction): Mitsuba's `mac_mic_compatibility`.
#[inline]
fn compatible(wm: Vec3, wo: Vec3, wi: Vec3, front: bool, reflection: bool) -> bool {
    let m = if front { wm } else { -wm };
    wo.dot(m) > 0.0 && if reflection { wi.dot(m) > 0.0 } else { wi.dot(m) < 0.0 }
}

/// Lobe selection probabilities (diffuse, clearcoat, transmission,
/// reflection) given the dielectric Fresnel term at the main lobes' facet.
#[derive(Default)]
struct LobeProbabilities {
    diffuse: f32,
    clearcoat: f32,
    transmission: f32,
    reflection: f32,
}

impl PrincipledBxdf {
    pub fn new(params: PrincipledParams) -> Self {
        let p = params;
        let base = (1.0 - p.metallic) * (1.0 - p.spec_trans);
        let walk = base * p.subsurface;
        let brdf = base - walk;
        let glass = (1.0 - p.metallic) * p.spec_trans;
        let bsdf = glass + walk;
        let sqrt_base = p.base_color.map(|c| c.max(0.0).sqrt());
        let lobes = PrincipledLobes {
            diffuse: brdf > 0.0,
            flatness: brdf > 0.0 && p.flatness != 0.0,
            sheen: p.sheen > 0.0 && p.metallic < 1.0,
            clearcoat: p.clearcoat > 0.0,
            transmission: bsdf > 0.0,
            metal: p.metallic != 0.0,
            spec_tint: p.spec_tint != 0.0,
            walk_exit: p.subsurface_walk,
        };
        let distribution = principled_distribution(p.roughness, p.anisotropic);
        let lum = mitsuba_luminance(p.base_color);
        let tint = if lum > 0.0 { p.base_color / lum } else { Rgb::WHITE };
        let (pd, pc, pm) = (
            brdf * p.diffuse_sampling_rate,
            if lobes.clearcoat { 0.25 * p.clearcoat * p.clearcoat_sampling_rate } else { 0.0 },
            p.specular_sampling_rate,
        );
        let total = pd + pc + pm;
        let scale = if total > 0.0 { 1.0 / total } else { 0.0 };
        PrincipledBxdf {
            front_diffuse: pd * scale,
            front_clearcoat: pc * scale,
            front_main: pm * scale,
            needs_dielectric_fresnel: lobes.transmission
                || lobes.walk_exit
                || (1.0 - p.metallic) * (1.0 - p.spec_tint) != 0.0,
            params,
            lobes,
            distribution,
            clearcoat_distribution: Gtr1 { alpha: 0.1 + (0.001 - 0.1) * p.clearcoat_gloss },
            brdf,
            bsdf,
            tint,
            trans_colour: sqrt_base * glass + Rgb::splat(walk),
            diffuse_colour: p.base_color * (brdf * INV_PI),
            incident_cosine: false,
        }
    }

    /// The cheapest equivalent model, when there is one: a pure metal
    /// (metallic = 1, no clearcoat) is a one-sided GGX conductor with
    /// Schlick's Fresnel F0 = base_color and separable masking, so the
    /// material can build a [`RoughConductorBxdf`] instead (same f and pdf
    /// up to f32 rounding; `principled_metal_is_a_rough_conductor` checks).
    pub fn as_conductor(&self) -> Option<RoughConductorBxdf> {
        let p = &self.params;
        (p.metallic == 1.0 && !self.lobes.clearcoat && p.eta != 1.0).then_some(RoughConductorBxdf {
            distribution: self.distribution,
            fresnel: ConductorFresnel::Schlick { f0: p.base_color, eta: p.eta },
            specular_reflectance: Rgb::WHITE,
            masking: Masking::Separable,
            multiple_scattering: None,
        })
    }

    /// Every lobe evaluated, zero weights included: on the front side the
    /// same values as the culled BxDF (a zero lobe adds zero), for
    /// measuring what culling saves (benches/principled.rs).
    pub fn with_all_lobes(mut self) -> Self {
        self.needs_dielectric_fresnel = true;
        self.lobes = PrincipledLobes {
            diffuse: true,
            flatness: true,
            sheen: true,
            clearcoat: true,
            transmission: true,
            metal: true,
            spec_tint: true,
            walk_exit: self.lobes.walk_exit,
        };
        self
    }

    /// Whether anything is seen from inside (below the surface): the
    /// transmission lobe, or a walk's exit.
    #[inline]
    fn seen_from_inside(&self) -> bool {
        self.lobes.transmission || self.lobes.walk_exit
    }

    /// Mitsuba's `principled_fresnel` for the main reflection lobe.
    #[inline]
    fn reflection_fresnel(&self, f_dielectric: f32, cos_om: f32, front: bool) -> Rgb {
        let p = &self.params;
        if !front {
            return Rgb::splat(if self.lobes.walk_exit { f_dielectric } else { self.bsdf * f_dielectric });
        }
        let mut f = Rgb::splat((1.0 - p.metallic) * (1.0 - p.spec_tint) * f_dielectric);
        if self.lobes.metal {
            f += schlick(p.base_color, cos_om, p.eta) * p.metallic;
        }
        if self.lobes.spec_tint {
            let eta_it = if cos_om >= 0.0 { p.eta } else { 1.0 / p.eta };
            f += schlick(self.tint * schlick_f0(eta_it), cos_om, p.eta) * ((1.0 - p.metallic) * p.spec_tint);
        }
        f
    }

    /// Lobe probabilities given the dielectric Fresnel term at the main
    /// lobes' facet. On the front side the main lobes' share is constant
    /// (reflection and transmission split it by F), so only the split
    /// depends on F; from inside it is F against 1 - F.
    #[inline]
    fn probabilities(&self, f_dielectric: f32, front: bool) -> LobeProbabilities {
        if front {
            let main = self.front_main;
            let t = if self.lobes.transmission { main * self.bsdf * (1.0 - f_dielectric) } else { 0.0 };
            LobeProbabilities { diffuse: self.front_diffuse, clearcoat: self.front_clearcoat, transmission: t, reflection: main - t }
        } else {
            LobeProbabilities { diffuse: 0.0, clearcoat: 0.0, transmission: 1.0 - f_dielectric, reflection: f_dielectric }
        }
    }

    /// The (generalised) half vector of (wo, wi), flipped to z ≥ 0, with
    /// the relative IOR along the path.
    #[inline]
    fn half_vector(&self, wo: Vec3, wi: Vec3, reflection: bool) -> (Vec3, f32) {
        let eta_path = if wo.z > 0.0 { self.params.eta } else { 1.0 / self.params.eta };
        let wh = (wo + wi * if reflection { 1.0 } else { eta_path }).normalize_or_zero();
        (if wh.z < 0.0 { -wh } else { wh }, eta_path)
    }

    /// f (when `F`) and pdf (when `PDF`) in one pass: they share the half
    /// vector, D, Λ(wo) and the dielectric Fresnel term, and each skips
    /// what only the other needs (`f` the probabilities, `pdf` the Fresnel
    /// blends, Λ(wi) and the diffuse terms).
    #[inline]
    fn eval<const F: bool, const PDF: bool>(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Rgb, f32) {
        let (cos_o, cos_i) = (wo.z, wi.z);
        let front = cos_o > 0.0;
        if cos_o == 0.0 || cos_i == 0.0 || (!front && !self.seen_from_inside()) {
            return (Rgb::BLACK, 0.0);
        }
        let reflection = cos_o * cos_i > 0.0;
        let transmits = self.lobes.transmission || (!front && self.lobes.walk_exit);
        if !reflection && !transmits {
            return (Rgb::BLACK, 0.0);
        }
        let p = &self.params;
        let (wh, eta_path) = self.half_vector(wo, wi, reflection);
        if wh == Vec3::ZERO {
            return (Rgb::BLACK, 0.0);
        }
        let d = &self.distribution;
        let (dot_o, dot_i) = (wo.dot(wh), wi.dot(wh));
        // The Fresnel terms' cosine: Mitsuba's wo·wh, or for reflection the
        // symmetric (wo·wh + wi·wh)/2, the same number for unit vectors but
        // reciprocal in f32 (near the critical angle F is steep enough for
        // the rounding of wo·wh vs wi·wh to show).
        let cos_f = if reflection && !self.incident_cosine { 0.5 * (dot_o + dot_i) } else { dot_o };
        // F_d matters to f when there is a dielectric share or transmission,
        // to the pdf only with transmission; otherwise it only gates the
        // lobe (F_d > 0 for every eta ≠ 1).
        let needed = (F && self.needs_dielectric_fresnel) || (PDF && self.seen_from_inside());
        let f_dielectric = if needed {
            dielectric_fresnel(cos_f, p.eta)
        } else if p.eta == 1.0 {
            0.0
        } else {
            1.0
        };
        let compatible_here = compatible(wh, wo, wi, front, reflection);
        let mut f = Rgb::BLACK;
        let mut pdf = 0.0;
        // The main lobes: D, Λ(wo) (G1 and the visible-normal density),
        // and Λ(wi) for f. Inside `compatible_here` Mitsuba's G1 side
        // checks all pass, so G1 = 1 / (1 + Λ).
        let (dm, lambda_o) = if compatible_here { (d.d(wh), d.lambda(wo)) } else { (0.0, 0.0) };
        let g = |lambda_o: f32| if F { 1.0 / ((1.0 + lambda_o) * (1.0 + d.lambda(wi))) } else { 0.0 };
        // D_wo(wh) without its 1 / |cos θo|, which joins the Jacobians.
        let main_pdf = if PDF && compatible_here { dm * dot_o.abs() / (1.0 + lambda_o) } else { 0.0 };
        let probs = if PDF { self.probabilities(f_dielectric, front) } else { LobeProbabilities::default() };
        if reflection {
            // The reflection Jacobian 1 / (4 |wi·wh|), with D_wo's 1 / |cos θo|.
            let jacobian = if PDF { 0.25 / (dot_i * cos_o).abs() } else { 0.0 };
            if compatible_here {
                if F && f_dielectric > 0.0 {
                    f += self.reflection_fresnel(f_dielectric, cos_f, front) * (dm * g(lambda_o) / (4.0 * (cos_o * cos_i).abs()));
                }
                if PDF {
                    pdf += probs.reflection * main_pdf * jacobian;
                }
            }
            if front {
                if self.lobes.clearcoat && compatible_here {
                    let cc = &self.clearcoat_distribution;
                    if F {
                        let fcc = schlick(Rgb::splat(0.04), cos_f, p.eta).r();
                        let gcc = clearcoat_g1(wo, wh, 0.25) * clearcoat_g1(wi, wh, 0.25);
                        f += Rgb::splat(0.25 * p.clearcoat * fcc * cc.d(wh) * gcc);
                    }
                    if PDF {
                        pdf += probs.clearcoat * cc.pdf(wh) * jacobian * cos_o.abs();
                    }
                }
                if self.lobes.diffuse {
                    if F {
                        f += self.diffuse_colour * self.diffuse(cos_o, cos_i, wh.dot(wi));
                    }
                    pdf += probs.diffuse * warp::cosine_hemisphere_pdf(cos_i);
                }
                if F && self.lobes.sheen {
                    let c_sheen = if p.sheen_tint != 0.0 { self.tint.map(|t| 1.0 + (t - 1.0) * p.sheen_tint) } else { Rgb::WHITE };
                    f += c_sheen * (p.sheen * (1.0 - p.metallic) * schlick_weight(wh.dot(wi).abs()));
                }
            }
        } else if compatible_here {
            let denom = {
                let x = dot_o + eta_path * dot_i;
                x * x
            };
            if denom > 0.0 {
                if F && f_dielectric < 1.0 {
                    let scale = if mode == TransportMode::Radiance { 1.0 / (eta_path * eta_path) } else { 1.0 };
                    let value = scale * (1.0 - f_dielectric) * dm * g(lambda_o) * eta_path * eta_path * dot_o * dot_i
                        / (cos_o * cos_i * denom);
                    let colour = if !front && self.lobes.walk_exit { Rgb::WHITE } else { self.trans_colour };
                    f += colour * value.abs();
                }
                if PDF {
                    pdf += probs.transmission * main_pdf * (eta_path * eta_path * dot_i / (cos_o * denom)).abs();
                }
            }
        }
        (f, pdf)
    }

    /// Diffuse, retro-reflection and fake subsurface, without base/π.
    #[inline]
    fn diffuse(&self, cos_o: f32, cos_i: f32, cos_d: f32) -> f32 {
        let p = &self.params;
        let (fo, fi) = (schlick_weight(cos_i.abs()), schlick_weight(cos_o.abs()));
        let f_diff = (1.0 - 0.5 * fi) * (1.0 - 0.5 * fo);
        let rr = 2.0 * p.roughness * cos_d * cos_d;
        let f_retro = rr * (fo + fi + fo * fi * (rr - 1.0));
        if !self.lobes.flatness {
            return f_diff + f_retro;
        }
        let fss90 = 0.5 * rr;
        let fss = (1.0 + (fss90 - 1.0) * fo) * (1.0 + (fss90 - 1.0) * fi);
        let f_ss = 1.25 * (fss * (1.0 / (cos_i.abs() + cos_o.abs()) - 0.5) + 0.5);
        let base = f_diff + f_retro;
        base + (f_ss - base) * p.flatness
    }
}

impl BxdfModel for PrincipledBxdf {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        self.eval::<true, false>(wo, wi, mode).0
    }

    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        let cos_o = wo.z;
        let front = cos_o > 0.0;
        if cos_o == 0.0 || !wo.is_finite() || (!front && !self.seen_from_inside()) {
            return None;
        }
        let p = &self.params;
        // The facet of the main lobes is drawn whatever the lobe: its
        // Fresnel term splits reflection from transmission.
        let m = self.distribution.sample_visible(wo, u);
        // Only transmission's share depends on F_d (see `probabilities`).
        let f_dielectric = if self.seen_from_inside() { dielectric_fresnel(wo.dot(m), p.eta) } else { 0.0 };
        let probs = self.probabilities(f_dielectric, front);
        let (wi, eta, reflection) = if uc < probs.diffuse {
            (warp::cosine_hemisphere(u[0], u[1]), 1.0, true)
        } else if uc < probs.diffuse + probs.clearcoat {
            // GTR1 draws all facets, not the visible ones: one facing
            // away from wo reflects nothing (Mitsuba rejects it too).
            let mc = self.clearcoat_distribution.sample(u);
            if !(wo.dot(mc) > 0.0) {
                return None;
            }
            (reflect(wo, mc), 1.0, true)
        } else if uc < probs.diffuse + probs.clearcoat + probs.transmission {
            let (wi, etap) = refract_about(wo, m, p.eta)?;
            (wi, etap, false)
        } else {
            (reflect(wo, m), 1.0, true)
        };
        if reflection != (wi.z * cos_o > 0.0) || wi.z == 0.0 {
            return None;
        }
        let (f, pdf) = self.eval::<true, true>(wo, wi, mode);
        (pdf > 0.0 && pdf.is_finite()).then_some(BsdfSample { wi, f, pdf, delta: false, eta })
    }

    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        self.eval::<false, true>(wo, wi, mode).1
    }

    fn flags(&self) -> BxdfFlags {
        BxdfFlags { reflection: true, transmission: self.seen_from_inside(), specular_only: false }
    }
}


// ---------------------------------------------------------------------------
// The material

/// The float-or-texture parameters in [0, 1], with their defaults, in the
/// order of [`PrincipledMaterial::scalars`].
const SCALARS: [(&str, f64, &str); 11] = [
    ("roughness", 0.5, "perceptual roughness: alpha = roughness^2"),
    ("anisotropic", 0.0, "stretches the main lobes along the tangent"),
    ("metallic", 0.0, "blend towards a metal with F0 = base_color"),
    ("spec_trans", 0.0, "share of the dielectric that transmits"),
    ("spec_tint", 0.0, "tints the dielectric reflection towards base_color"),
    ("sheen", 0.0, "sheen lobe weight"),
    ("sheen_tint", 0.0, "tints the sheen towards base_color"),
    ("flatness", 0.0, "blend of the diffuse towards fake subsurface"),
    ("clearcoat", 0.0, "clearcoat weight"),
    ("clearcoat_gloss", 0.0, "clearcoat alpha = lerp(0.1, 0.001, gloss)"),
    ("specular", 0.5, "F0 = 0.08 specular, so eta = 2/(1 - sqrt(0.08 specular)) - 1 (instead of eta)"),
];

/// The sampling rates (Mitsuba 3's names in the table above differ).
const RATES: [(&str, &str); 3] = [
    ("diffuse_sampling_rate", "sampling weight of the diffuse lobe"),
    ("specular_sampling_rate", "sampling weight of the main lobes"),
    ("clearcoat_sampling_rate", "sampling weight of the clearcoat"),
];

/// What a scene gives a `principled`: every parameter a constant or a
/// texture, `eta` resolved once.
#[derive(Clone, Debug)]
pub struct PrincipledMaterial {
    pub base_color: TexParam,
    /// [`SCALARS`] but `specular`, which only sets `eta` (boxed: it is
    /// most of the material's size, and materials sit in one `Vec`).
    scalars: Box<[TexParam; 10]>,
    eta: f32,
    rates: [f32; 3],
    /// metallic = 1 and clearcoat = 0 everywhere: built as the rough
    /// conductor it equals (no diffuse, sheen, transmission or coat).
    metal_only: bool,
    /// The share of the diffuse base that is a random walk, and the
    /// interior medium that walk goes through (`None`: no walk anywhere).
    subsurface: TexParam,
    walk: Option<Homogeneous>,
    /// The BxDF itself when no parameter is a texture: made once, copied
    /// per hit.
    constant: Option<PrincipledHit>,
}

/// A principled BSDF at one hit, or the rough conductor a pure metal is.
#[derive(Clone, Copy, Debug)]
pub enum PrincipledHit {
    Full(PrincipledBxdf),
    Metal(RoughConductorBxdf),
}

impl BxdfModel for PrincipledHit {
    #[inline]
    fn f(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        match self {
            PrincipledHit::Full(b) => b.f(wo, wi, mode),
            PrincipledHit::Metal(b) => b.f(wo, wi, mode),
        }
    }
    #[inline]
    fn sample_f(&self, wo: Vec3, uc: f32, u: [f32; 2], mode: TransportMode) -> Option<BsdfSample> {
        match self {
            PrincipledHit::Full(b) => b.sample_f(wo, uc, u, mode),
            PrincipledHit::Metal(b) => b.sample_f(wo, uc, u, mode),
        }
    }
    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        match self {
            PrincipledHit::Full(b) => b.pdf(wo, wi, mode),
            PrincipledHit::Metal(b) => b.pdf(wo, wi, mode),
        }
    }
    #[inline]
    fn flags(&self) -> BxdfFlags {
        match self {
            PrincipledHit::Full(b) => b.flags(),
            PrincipledHit::Metal(b) => b.flags(),
        }
    }
}

impl PrincipledMaterial {
    #[inline]
    fn scalar(&self, i: usize, uv: Vec2) -> f32 {
        self.scalars[i].eval_scalar(uv)
    }

    /// The homogeneous medium inside, when `subsurface` is not 0: the
    /// scene build puts it inside every triangle of the material.
    pub fn interior_medium(&self) -> Option<Homogeneous> {
        self.walk
    }
}

impl BuiltinMaterial for PrincipledMaterial {
    const NAME: &'static str = "principled";
    const DOC: &'static str = "Mitsuba 3's principled BSDF (Burley 2015): metal/roughness with sheen, clearcoat, transmission";
    type Bxdf<'a> = PrincipledHit;

    fn params() -> Vec<ParamSpec> {
        let mut specs = vec![param("base_color", ParamKind::Spectrum, ParamValue::Float(0.5), "base colour").range(0.0, 1.0)];
        for (name, default, doc) in SCALARS {
            let kind = if name == "specular" { ParamKind::Float } else { ParamKind::FloatTexture };
            specs.push(param(name, kind, ParamValue::Float(default), doc).range(0.0, 1.0));
        }
        specs.push(param("eta", ParamKind::Float, ParamValue::Float(1.5), "relative IOR (instead of specular)").range(0.25, 4.0));
        for (name, doc) in RATES {
            specs.push(param(name, ParamKind::Float, ParamValue::Float(1.0), doc).range(0.0, 1e3));
        }
        specs.extend([
            param(
                "subsurface",
                ParamKind::FloatTexture,
                ParamValue::Float(0.0),
                "share of the diffuse base that is a random walk in an interior medium (volpath)",
            )
            .range(0.0, 1.0),
            param("subsurface_color", ParamKind::Rgb, ParamValue::Float(0.8), "the walk's surface colour (default: base_color)")
                .range(0.0, 1.0),
            param("subsurface_radius", ParamKind::Rgb, ParamValue::Float(0.1), "the walk's mean free path per channel (scene units)")
                .range(1e-6, 1e6),
            param("subsurface_anisotropy", ParamKind::Float, ParamValue::Float(0.0), "the walk's Henyey-Greenstein mean cosine")
                .range(-0.999, 0.999),
        ]);
        specs
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        let v = |x: f64| ParamValue::Float(x);
        let with = |label: &str, values: &[(&str, ParamValue)]| Case::with(label, values);
        cases.extend([
            with("metal r=0.3 coloured", &[("metallic", v(1.0)), ("roughness", v(0.3)), ("base_color", ParamValue::Rgb([0.9, 0.6, 0.3]))]),
            with("glass r=0.2", &[("spec_trans", v(1.0)), ("roughness", v(0.2)), ("base_color", v(1.0)), ("eta", v(1.5))]),
            with("glass r=0.5 eta=1.01", &[("spec_trans", v(1.0)), ("roughness", v(0.5)), ("eta", v(1.01))]),
            // Mitsuba's own chi-square settings (test_principled.py).
            with(
                "mitsuba test02",
                &[("roughness", v(0.6)), ("metallic", v(0.2)), ("anisotropic", v(0.4)), ("clearcoat", v(0.8)), ("spec_trans", v(0.7)), ("eta", v(1.3296))],
            ),
            with(
                "mitsuba test04 eta=0.5",
                &[("roughness", v(0.8)), ("metallic", v(0.2)), ("clearcoat", v(1.0)), ("spec_trans", v(0.5)), ("eta", v(0.5))],
            ),
            with(
                "mitsuba test05 all lobes",
                &[
                    ("metallic", v(0.3)),
                    ("spec_tint", v(0.6)),
                    ("specular", v(0.4)),
                    ("anisotropic", v(0.3)),
                    ("clearcoat", v(0.3)),
                    ("clearcoat_gloss", v(0.5)),
                    ("sheen", v(0.9)),
                    ("sheen_tint", v(0.9)),
                    ("spec_trans", v(0.5)),
                    ("flatness", v(0.5)),
                ],
            ),
            with("subsurface=0.6", &[("subsurface", v(0.6)), ("roughness", v(0.3)), ("base_color", ParamValue::Rgb([0.9, 0.5, 0.3]))]),
            with("subsurface=0.5 spec_trans=0.4 metallic=0.2", &[("subsurface", v(0.5)), ("spec_trans", v(0.4)), ("metallic", v(0.2))]),
            with("sampling rates", &[("clearcoat", v(0.5)), ("diffuse_sampling_rate", v(0.2)), ("specular_sampling_rate", v(3.0)), ("clearcoat_sampling_rate", v(0.5))]),
        ]);
        // Burley's diffuse and the sheen are not coupled to the specular
        // lobe (Mitsuba's definition): these reflect more than they
        // receive at grazing incidence. The bounds are the measured
        // albedos with a margin, so a model gaining more still fails.
        for c in &mut cases {
            c.max_albedo = match c.label.as_str() {
                "base_color=1" => 1.25,
                "roughness=1" => 1.3,
                "roughness=0" => 1.25,
                // eta < 1 without transmission: the dielectric reflection is
                // total beyond 14°, on top of an undiminished diffuse base.
                "eta=0.25" => 1.45,
                "sheen=1" => 1.3,
                "flatness=1" => 1.15,
                "spec_tint=1" => 1.1,
                _ => 1.0,
            };
            // α 0.001 (roughness 0, clearcoat gloss 1) is narrower at
            // grazing incidence than the quadrature resolves.
            if c.label == "roughness=0" || c.label == "clearcoat_gloss=1" {
                c.fit_at_grazing = false;
            }
        }
        cases
    }

    fn build(p: &CheckedParams, ctx: &BuildContext) -> Result<PrincipledMaterial> {
        if p.is_given("eta") && p.is_given("specular") {
            return Err(crate::error::Error::new(crate::error::ErrorKind::BadValue, "give eta or specular, not both"));
        }
        let mut scalars = Vec::with_capacity(10);
        for (name, _, _) in &SCALARS[..10] {
            scalars.push(ctx.tex_param(p, name)?);
        }
        let scalars: Box<[TexParam; 10]> = Box::new(scalars.try_into().expect("ten scalars"));
        let eta = principled_eta(
            p.is_given("eta").then(|| p.float("eta") as f32),
            Some(p.float("specular") as f32),
            p.is_given("spec_trans"),
        );
        let rates = RATES.map(|(name, _)| p.float(name) as f32);
        let is = |i: usize, x: f32| scalars[i].as_const().is_some_and(|c| c.0[0] == x);
        let metal_only = is(2, 1.0) && is(8, 0.0) && eta != 1.0;
        let base_color = ctx.tex_param(p, "base_color")?;
        let subsurface = ctx.tex_param(p, "subsurface")?;
        let walk = if subsurface.as_const().is_some_and(|c| c.0[0] == 0.0) || metal_only {
            None
        } else {
            // The medium is homogeneous: its colour is one constant.
            let color = match (p.is_given("subsurface_color"), base_color.as_const()) {
                (true, _) => p.rgb("subsurface_color"),
                (false, Some(c)) => c,
                (false, None) => {
                    return Err(crate::error::Error::new(
                        crate::error::ErrorKind::BadValue,
                        "principled: with subsurface and a textured base_color, give subsurface_color (the interior medium is homogeneous)",
                    ))
                }
            };
            Some(subsurface_medium(color, p.rgb("subsurface_radius"), p.float("subsurface_anisotropy") as f32))
        };
        let mut m = PrincipledMaterial { base_color, scalars, eta, rates, metal_only, subsurface, walk, constant: None };
        if !m.uses_uv() {
            m.constant = Some(m.resolve(Vec2::ZERO));
        }
        Ok(m)
    }

    #[inline]
    fn bxdf(&self, uv: Vec2) -> PrincipledHit {
        match self.constant {
            Some(b) => b,
            None => self.resolve(uv),
        }
    }

    fn uses_uv(&self) -> bool {
        !self.base_color.is_const() || !self.subsurface.is_const() || self.scalars.iter().any(|t| !t.is_const())
    }

    fn anisotropic(&self) -> bool {
        self.scalars[1].as_const().is_none_or(|c| c.0[0] != 0.0)
    }
}

impl PrincipledMaterial {
    /// The BxDF with every parameter read at `uv`.
    #[inline]
    fn resolve(&self, uv: Vec2) -> PrincipledHit {
        let base_color = self.base_color.eval(uv);
        let (roughness, anisotropic) = (self.scalar(0, uv), self.scalar(1, uv));
        if self.metal_only {
            return PrincipledHit::Metal(RoughConductorBxdf {
                distribution: principled_distribution(roughness, anisotropic),
                fresnel: ConductorFresnel::Schlick { f0: base_color, eta: self.eta },
                specular_reflectance: Rgb::WHITE,
                masking: Masking::Separable,
                multiple_scattering: None,
            });
        }
        PrincipledHit::Full(PrincipledBxdf::new(PrincipledParams {
            base_color,
            roughness,
            anisotropic,
            metallic: self.scalar(2, uv),
            spec_trans: self.scalar(3, uv),
            eta: self.eta,
            spec_tint: self.scalar(4, uv),
            sheen: self.scalar(5, uv),
            sheen_tint: self.scalar(6, uv),
            flatness: self.scalar(7, uv),
            clearcoat: self.scalar(8, uv),
            clearcoat_gloss: self.scalar(9, uv),
            subsurface: if self.walk.is_some() { self.subsurface.eval_scalar(uv) } else { 0.0 },
            subsurface_walk: self.walk.is_some(),
            diffuse_sampling_rate: self.rates[0],
            specular_sampling_rate: self.rates[1],
            clearcoat_sampling_rate: self.rates[2],
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mitsuba 3's own regression values (`src/bsdfs/tests/test_principled.py`,
    /// `test05_eval_pdf`, scalar_rgb): eval (f cos θi, red channel) and pdf
    /// for wo = (1, 0, 1) (sic: not normalised) and wi at θ = i/19 · 90°.
    #[test]
    fn matches_mitsuba_regression_values() {
        let pdf_true = [
            0.17007458209991455, 0.15398569405078888, 0.14061447978019714, 0.12924496829509735, 0.1193309798836708,
            0.1104581207036972, 0.10231398791074753, 0.09466464817523956, 0.08733665198087692, 0.08020336925983429,
            0.07317451387643814, 0.06618815660476685, 0.0592045858502388, 0.052201706916093826, 0.045171335339546204,
            0.03811638057231903, 0.031048627570271492, 0.02398696169257164, 0.016955917701125145, 0.009984553791582584,
        ];
        let eval_true = [
            0.06804995983839035, 0.06425636261701584, 0.060901228338479996, 0.057847555726766586, 0.05498623475432396,
            0.05223095044493675, 0.049513764679431915, 0.04678140580654144, 0.04399249702692032, 0.04111534729599953,
            0.03812596574425697, 0.03500543162226677, 0.031735487282276154, 0.02829158864915371, 0.024633212015032768,
            0.02069348469376564, 0.01637275144457817, 0.011544802226126194, 0.006091561634093523, 4.703659982886835e-18,
        ];
        let params = PrincipledParams {
            metallic: 0.3,
            spec_tint: 0.6,
            eta: principled_eta(None, Some(0.4), true),
            anisotropic: 0.3,
            clearcoat: 0.3,
            clearcoat_gloss: 0.5,
            sheen: 0.9,
            sheen_tint: 0.9,
            spec_trans: 0.5,
            flatness: 0.5,
            ..PrincipledParams::default()
        };
        let b = PrincipledBxdf { incident_cosine: true, ..PrincipledBxdf::new(params) };
        let wo = Vec3::new(1.0, 0.0, 1.0);
        let symmetric = PrincipledBxdf::new(params);
        let unit = wo.normalize();
        for i in 0..20 {
            // In f64, as Mitsuba's test does: cos(π/2) is then +6e-17, not -4e-8.
            let theta = i as f64 / 19.0 * std::f64::consts::FRAC_PI_2;
            let wi = Vec3::new(theta.sin() as f32, 0.0, theta.cos() as f32);
            let pdf = b.pdf(wo, wi, TransportMode::Radiance);
            let eval = b.f(wo, wi, TransportMode::Radiance).r() * wi.z;
            assert!((pdf - pdf_true[i] as f32).abs() <= 1e-7 + 2e-5 * pdf_true[i] as f32, "θ {i}: pdf {pdf} vs {}", pdf_true[i]);
            assert!((eval - eval_true[i] as f32).abs() <= 1e-7 + 2e-5 * eval_true[i] as f32, "θ {i}: eval {eval} vs {}", eval_true[i]);
            // For unit vectors the symmetric cosine is the same number.
            for mode in [TransportMode::Radiance, TransportMode::Importance] {
                let (a, c) = (b.eval::<true, true>(unit, wi, mode), symmetric.eval::<true, true>(unit, wi, mode));
                assert!((a.0.r() - c.0.r()).abs() <= 1e-5 * a.0.r() + 1e-9 && (a.1 - c.1).abs() <= 1e-5 * a.1 + 1e-9);
            }
        }
    }

    #[test]
    fn culled_lobes_are_the_zero_lobes() {
        // metallic = 1 leaves the metal lobe only; spec_trans = 0 no transmission.
        let metal = PrincipledBxdf::new(PrincipledParams { metallic: 1.0, sheen: 0.5, ..Default::default() });
        assert_eq!(metal.lobes, PrincipledLobes { metal: true, ..Default::default() });
        let plastic = PrincipledBxdf::new(PrincipledParams::default());
        assert_eq!(plastic.lobes, PrincipledLobes { diffuse: true, ..Default::default() });
        assert!(!plastic.flags().transmission);
    }

    #[test]
    fn principled_metal_is_a_rough_conductor() {
        let params = PrincipledParams { metallic: 1.0, roughness: 0.4, anisotropic: 0.5, base_color: Rgb::new(0.9, 0.6, 0.2), ..Default::default() };
        let b = PrincipledBxdf::new(params);
        let c = b.as_conductor().expect("metallic = 1 without clearcoat");
        let mut rng = crate::math::Pcg32::new(4, 4);
        for _ in 0..10_000 {
            let mut w = || {
                let v = crate::math::warp::uniform_sphere(rng.next_f32(), rng.next_f32());
                Vec3::new(v.x, v.y, v.z.abs().max(1e-3)).normalize()
            };
            let (wo, wi) = (w(), w());
            let m = TransportMode::Radiance;
            let (fb, fc) = (b.f(wo, wi, m), c.f(wo, wi, m));
            let (pb, pc) = (b.pdf(wo, wi, m), c.pdf(wo, wi, m));
            for k in 0..3 {
                assert!((fb.0[k] - fc.0[k]).abs() <= 1e-4 * fb.0[k].max(1e-6), "{fb:?} vs {fc:?}");
            }
            assert!((pb - pc).abs() <= 1e-4 * pb.max(1e-6), "{pb} vs {pc}");
        }
        assert!(PrincipledBxdf::new(PrincipledParams { clearcoat: 0.5, ..params }).as_conductor().is_none());
        assert!(PrincipledBxdf::new(PrincipledParams { metallic: 0.9, ..params }).as_conductor().is_none());
    }

    #[test]
    fn eta_resolution_follows_mitsuba() {
        assert!((principled_eta(None, None, false) - 1.5).abs() < 1e-5);
        assert_eq!(principled_eta(Some(1.0), None, true), 1.001);
        assert_eq!(principled_eta(Some(1.0), None, false), 1.0);
        assert!(principled_eta(None, Some(0.0), true) > 1.0);
    }
}
