//! Participating media: what fills the space between surfaces (fog, smoke,
//! milk, the inside of a subsurface object). A medium gives, per point, an
//! absorption and a scattering coefficient per RGB channel (per unit of
//! scene length) and a [`Phase`] function; `volpath` traces through them.
//!
//! Media are named in the scene (`media:` in RON, `<medium>` in Mitsuba
//! XML) and made through the [`MediumRegistry`]; shapes name the medium on
//! each side of their surface (`interior` / `exterior`, Mitsuba's and
//! pbrt's convention: exterior is the side the geometric normal points to),
//! and the camera may sit in one.
//!
//! | name | parameters | medium |
//! |---|---|---|
//! | `homogeneous` | `sigma_a` + `sigma_s`, or `sigma_t` + `albedo`; `scale`; `radiance`; `phase`, `g` | constant coefficients everywhere |
//! | `grid` | a density grid file, its box; `sigma_t`, `albedo` or an albedo grid; `scale`; `radiance`; `phase`, `g` | [`GridMedium`] |
//!
//! **Emission.** A medium with a `radiance` emits `sigma_a · radiance`
//! per unit length (pbrt-v4's `Le`): an optically thick absorber of it
//! glows with that radiance, one of albedo 1 not at all.
//!
//! **Tracking.** An integrator reaches a medium's coefficients only
//! through [`Medium::sample_t_maj`], which walks a ray through majorant
//! segments (a bound `sigma_maj >= sigma_t` per channel on each) and
//! calls back at tentative collisions drawn with the hero channel's
//! majorant: delta tracking with null scattering (Novák et al. 2014,
//! Miller et al. 2019, as pbrt-v4's `SampleT_maj`). A homogeneous medium is
//! one segment whose majorant is `sigma_t` itself, so it never makes a
//! null collision; where the transmittance is known in closed form
//! ([`Medium::transmittance`]) shadow rays use it instead of an estimator.
//!
//! The [`conformance`] suite checks every registered medium: its phase
//! function (chi-square, normalisation, reciprocity, sample consistency)
//! and its transmittance estimators (free flight and ratio tracking against
//! the closed form, or quadrature of the density).

pub mod conformance;
mod grid;
mod phase;

pub use grid::{box_to_unit, DensityGrid, GridMedium};
pub use phase::{henyey_greenstein, Phase, PhaseSample};

use crate::error::{Error, ErrorKind, Result};
use crate::math::{Pcg32, Ray, Rgb, Vec3};
use crate::registry::{builtin, param, Case, CheckedParams, ParamKind, ParamSpec, ParamValue, Registry};

pub type MediumRegistry = Registry<Medium, MediumContext>;

/// Reads density grids for the `grid` medium (the scene layer's reads
/// files; the conformance suite's makes them up).
pub trait VolumeLoader: Send + Sync {
    /// The grid in `path` (absolute), with every channel the file has, and
    /// the box a `.vol` file gives; `resolution` is what a `.raw` file
    /// needs.
    fn load(&self, path: &std::path::Path, resolution: [usize; 3]) -> Result<(DensityGrid, Option<(Vec3, Vec3)>)>;
}

/// What medium factories get: a way to read density grids.
#[derive(Clone)]
pub struct MediumContext {
    pub volumes: std::sync::Arc<dyn VolumeLoader>,
}

/// A medium (built-ins only: the enum dispatches statically). A scene
/// holds a few, so the grid's size is kept inline rather than boxed (no
/// pointer chase per density lookup).
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Medium {
    Homogeneous(Homogeneous),
    Grid(GridMedium),
}

/// Constant coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homogeneous {
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    /// Emitted radiance (emission `sigma_a * radiance` per unit length).
    pub radiance: Rgb,
    pub phase: Phase,
}

/// A medium's coefficients at one point.
#[derive(Clone, Copy, Debug)]
pub struct MediumPoint {
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    /// Emitted radiance: the point emits `sigma_a * le` per unit length.
    pub le: Rgb,
}

/// `-ln(1 - u) / a`: an exponential distance of rate `a`.
#[inline]
pub fn sample_exponential(u: f32, a: f32) -> f32 {
    -(1.0 - u).ln() / a
}

/// `exp(-d * sigma)` per channel; 0 where `d` is infinite and sigma > 0,
/// 1 where sigma is 0.
#[inline]
pub fn beer_lambert(sigma: Rgb, d: f32) -> Rgb {
    sigma.map(|s| if s == 0.0 { 1.0 } else { (-s * d).exp() })
}

impl Medium {
    pub fn phase(&self) -> Phase {
        match self {
            Medium::Homogeneous(h) => h.phase,
            Medium::Grid(g) => g.phase,
        }
    }

    /// Moves the medium by `by` (into render space, `Scene::origin`).
    pub fn translate(&mut self, by: Vec3) {
        if let Medium::Grid(g) = self {
            g.translate(by);
        }
    }

    /// Whether the coefficients are the same everywhere.
    pub fn is_homogeneous(&self) -> bool {
        matches!(self, Medium::Homogeneous(_))
    }

    /// Whether it emits anywhere.
    pub fn is_emissive(&self) -> bool {
        match self {
            Medium::Homogeneous(h) => !h.radiance.is_black() && !h.sigma_a.is_black(),
            Medium::Grid(g) => !g.radiance.is_black() && !g.sigma_t.is_black(),
        }
    }

    /// The coefficients at `p`.
    #[inline]
    pub fn at(&self, _p: Vec3) -> MediumPoint {
        match self {
            Medium::Homogeneous(h) => MediumPoint { sigma_a: h.sigma_a, sigma_s: h.sigma_s, le: h.radiance },
            Medium::Grid(g) => g.at(_p),
        }
    }

    /// The transmittance along `ray` (unit direction) over `[0, t)` where
    /// it has a closed form (a homogeneous medium: Beer–Lambert), else
    /// `None` (estimate it by [`Medium::sample_t_maj`]).
    #[inline]
    pub fn transmittance(&self, _ray: &Ray, t: f32) -> Option<Rgb> {
        match self {
            Medium::Homogeneous(h) => Some(beer_lambert(h.sigma_a + h.sigma_s, t)),
            Medium::Grid(_) => None,
        }
    }

    /// The optical depth along `ray` over `[0, t)` per channel (exact for
    /// homogeneous media; what the conformance suite checks estimators
    /// against).
    pub fn optical_depth(&self, _ray: &Ray, t: f32) -> Rgb {
        match self {
            Medium::Homogeneous(h) => (h.sigma_a + h.sigma_s) * t,
            Medium::Grid(g) => g.optical_depth(_ray, t),
        }
    }

    /// Walks `ray` (unit direction) from 0 to `t_max` through the medium's
    /// majorant segments, drawing tentative collisions with channel
    /// `hero`'s majorant. At each, `callback(p, coefficients, sigma_maj,
    /// T_maj, rng)` is called, `T_maj` being the majorant transmittance
    /// since the previous collision (or the start); it returns whether to
    /// go on.
    /// Returns the majorant transmittance from the last collision to
    /// `t_max`, or white if the callback stopped the walk (pbrt-v4's
    /// `SampleT_maj`). `u` is the first collision's number; later ones come
    /// from `rng`.
    #[inline]
    pub fn sample_t_maj(
        &self,
        ray: &Ray,
        t_max: f32,
        hero: usize,
        mut u: f32,
        rng: &mut Pcg32,
        mut callback: impl FnMut(Vec3, MediumPoint, Rgb, Rgb, &mut Pcg32) -> bool,
    ) -> Rgb {
        let mut t_maj = Rgb::WHITE;
        let mut stopped = false;
        // One majorant segment: returns whether to go on.
        let mut segment = |t0: f32, t1: f32, sigma_maj: Rgb| -> bool {
            let rate = sigma_maj.0[hero];
            if rate == 0.0 {
                t_maj *= beer_lambert(sigma_maj, t1 - t0);
                return true;
            }
            let mut t_min = t0;
            loop {
                let t = t_min + sample_exponential(u, rate);
                u = rng.next_f32();
                if t < t1 {
                    t_maj *= beer_lambert(sigma_maj, t - t_min);
                    let p = ray.at(t);
                    if !callback(p, self.at(p), sigma_maj, t_maj, rng) {
                        stopped = true;
                        return false;
                    }
                    t_maj = Rgb::WHITE;
                    t_min = t;
                } else {
                    t_maj *= beer_lambert(sigma_maj, t1 - t_min);
                    return true;
                }
            }
        };
        match self {
            Medium::Homogeneous(h) => {
                segment(0.0, t_max, h.sigma_a + h.sigma_s);
            }
            Medium::Grid(g) => g.for_each_segment(ray, t_max, segment),
        }
        if stopped {
            Rgb::WHITE
        } else {
            t_maj
        }
    }
}

const PHASES: [&str; 2] = ["isotropic", "hg"];

fn radiance_param() -> ParamSpec {
    param(
        "radiance",
        ParamKind::Rgb,
        ParamValue::Float(0.0),
        "emitted radiance: the medium emits sigma_a * radiance per unit length",
    )
    .range(0.0, 1e6)
}

fn phase_params() -> [ParamSpec; 2] {
    [
        param(
            "phase",
            ParamKind::String,
            ParamValue::String("isotropic".into()),
            "phase function: isotropic or hg (Henyey–Greenstein)",
        )
        .choices(&PHASES),
        param("g", ParamKind::Float, ParamValue::Float(0.0), "hg's mean cosine: > 0 scatters forward, < 0 back")
            .range(-0.999, 0.999),
    ]
}

/// The phase function the parameters name.
pub fn build_phase(p: &CheckedParams) -> Phase {
    match p.string("phase") {
        "hg" => Phase::HenyeyGreenstein { g: p.float("g") as f32 },
        _ => Phase::Isotropic,
    }
}

impl Homogeneous {
    const DOC: &'static str =
        "constant coefficients: sigma_a + sigma_s, or sigma_t + albedo, times scale (per scene unit, per RGB channel)";

    fn params() -> Vec<ParamSpec> {
        let mut v = vec![
            param("sigma_a", ParamKind::Rgb, ParamValue::Float(0.0), "absorption coefficient (with sigma_s)")
                .range(0.0, 1e6),
            param("sigma_s", ParamKind::Rgb, ParamValue::Float(0.0), "scattering coefficient (with sigma_a)")
                .range(0.0, 1e6),
            param(
                "sigma_t",
                ParamKind::Rgb,
                ParamValue::Float(1.0),
                "extinction coefficient (with albedo; the default)",
            )
            .range(0.0, 1e6),
            param("albedo", ParamKind::Rgb, ParamValue::Float(0.75), "single-scattering albedo sigma_s / sigma_t")
                .range(0.0, 1.0),
            param(
                "scale",
                ParamKind::Float,
                ParamValue::Float(1.0),
                "factor on the coefficients (scene units to the data's)",
            )
            .range(0.0, 1e6),
            radiance_param(),
        ];
        v.extend(phase_params());
        v
    }

    fn build(p: &CheckedParams) -> Result<Homogeneous> {
        let by_parts = p.is_given("sigma_a") || p.is_given("sigma_s");
        if by_parts && (p.is_given("sigma_t") || p.is_given("albedo")) {
            return Err(Error::new(
                ErrorKind::BadValue,
                "homogeneous medium: give sigma_a and sigma_s, or sigma_t and albedo, not both",
            ));
        }
        let scale = p.float("scale") as f32;
        let (sigma_a, sigma_s) = if by_parts {
            (p.rgb("sigma_a"), p.rgb("sigma_s"))
        } else {
            let (t, a) = (p.rgb("sigma_t"), p.rgb("albedo"));
            (t * (Rgb::WHITE - a), t * a)
        };
        Ok(Homogeneous {
            sigma_a: sigma_a * scale,
            sigma_s: sigma_s * scale,
            radiance: p.rgb("radiance"),
            phase: build_phase(p),
        })
    }

    fn cases() -> Vec<Case> {
        let mut cases = Case::standard(&Self::params());
        // The ends of sigma_a / sigma_s alone leave the other at 0; add
        // chromatic and forward/back-scattering cases.
        cases.push(Case::with(
            "chromatic",
            &[("sigma_a", ParamValue::Rgb([0.5, 0.0, 0.1])), ("sigma_s", ParamValue::Rgb([2.0, 0.1, 0.0]))],
        ));
        cases.push(Case::with(
            "emissive",
            &[("sigma_t", ParamValue::Rgb([2.0, 0.5, 1.0])), ("radiance", ParamValue::Rgb([3.0, 1.0, 0.0]))],
        ));
        for g in [0.9, -0.7, 0.0005] {
            cases.push(Case::with(
                format!("hg g={g}"),
                &[("phase", ParamValue::String("hg".into())), ("g", ParamValue::Float(g))],
            ));
        }
        cases
    }
}

const GRID_DOC: &str =
    "a density on a 3D grid (Mitsuba .vol or raw float32) over a box, trilinear, scaling sigma_t; albedo constant or a grid";

fn grid_params() -> Vec<ParamSpec> {
    use crate::registry::required;
    let mut v = vec![
        required(
            "filename",
            ParamKind::String,
            "the density grid: a Mitsuba .vol file, or .raw float32 (x fastest) with resolution",
        ),
        param("resolution", ParamKind::Vector, ParamValue::Rgb([0.0; 3]), "voxels along x, y, z of a .raw file"),
        param(
            "min",
            ParamKind::Vector,
            ParamValue::Rgb([0.0; 3]),
            "the box's low corner (default: the .vol file's box, else 0)",
        ),
        param(
            "max",
            ParamKind::Vector,
            ParamValue::Rgb([1.0; 3]),
            "the box's high corner (default: the .vol file's box, else 1)",
        ),
        param(
            "rotate_axis",
            ParamKind::Vector,
            ParamValue::Rgb([0.0, 1.0, 0.0]),
            "the axis the box turns about (through its centre)",
        ),
        param("rotate_degrees", ParamKind::Float, ParamValue::Float(0.0), "the box's rotation about rotate_axis")
            .range(-360.0, 360.0),
        param("sigma_t", ParamKind::Rgb, ParamValue::Float(1.0), "extinction per unit of density").range(0.0, 1e6),
        param("albedo", ParamKind::Rgb, ParamValue::Float(0.75), "single-scattering albedo").range(0.0, 1.0),
        param(
            "albedo_filename",
            ParamKind::String,
            ParamValue::String(String::new()),
            "a grid of albedos (1 or 3 channels, in [0, 1]) over the same box, in place of albedo",
        ),
        param("scale", ParamKind::Float, ParamValue::Float(1.0), "factor on the density").range(0.0, 1e6),
        radiance_param(),
    ];
    v.extend(phase_params());
    v
}

fn build_grid(p: &CheckedParams, ctx: &MediumContext) -> Result<GridMedium> {
    let r = p.vector("resolution");
    let res = [r.x, r.y, r.z].map(|x| x.max(0.0) as usize);
    let path = std::path::Path::new(p.string("filename"));
    let (grid, bounds) = ctx.volumes.load(path, res)?;
    let (mut min, mut max) = bounds.unwrap_or((Vec3::ZERO, Vec3::ONE));
    if p.is_given("min") || p.is_given("max") {
        (min, max) = (p.vector("min"), p.vector("max"));
    }
    if !(max.cmpgt(min).all()) {
        return Err(Error::new(ErrorKind::BadValue, format!("grid medium: the box {min} .. {max} is empty")));
    }
    let degrees = p.float("rotate_degrees") as f32;
    let axis = p.vector("rotate_axis");
    let rotation = if degrees == 0.0 {
        glam::Quat::IDENTITY
    } else if axis.length_squared() > 0.0 && axis.is_finite() {
        glam::Quat::from_axis_angle(axis.normalize(), degrees.to_radians())
    } else {
        return Err(Error::new(ErrorKind::BadValue, "grid medium: rotate_axis must be a non-zero vector"));
    };
    let scale = p.float("scale") as f32;
    let mut m = GridMedium::new(
        grid,
        box_to_unit(min, max, rotation),
        p.rgb("sigma_t") * scale,
        p.rgb("albedo"),
        build_phase(p),
    );
    m.radiance = p.rgb("radiance");
    let albedo_file = p.string("albedo_filename");
    if !albedo_file.is_empty() {
        if p.is_given("albedo") {
            return Err(Error::new(ErrorKind::BadValue, "grid medium: give albedo or albedo_filename, not both"));
        }
        let (albedo, _) = ctx.volumes.load(std::path::Path::new(albedo_file), res)?;
        let top = albedo.max_value();
        if top > 1.0 {
            return Err(Error::new(
                ErrorKind::BadValue,
                format!("grid medium: the albedo grid {albedo_file} has a value {top} > 1 (albedos are in [0, 1])"),
            ));
        }
        m.albedo_grid = Some(albedo);
    }
    Ok(m)
}

/// The grid's cases: every range end and choice with the suite's grid, and
/// a chromatic one in a box of its own.
fn grid_cases() -> Vec<Case> {
    let f = ("filename", ParamValue::String(conformance::GRID.into()));
    let mut cases = vec![Case::with("defaults", std::slice::from_ref(&f))];
    for (k, v, label) in [
        ("sigma_t", ParamValue::Float(0.0), "sigma_t=0"),
        ("sigma_t", ParamValue::Float(1e6), "sigma_t=1000000"),
        ("albedo", ParamValue::Float(0.0), "albedo=0"),
        ("albedo", ParamValue::Float(1.0), "albedo=1"),
        ("scale", ParamValue::Float(0.0), "scale=0"),
        ("scale", ParamValue::Float(1e6), "scale=1000000"),
        ("g", ParamValue::Float(-0.999), "g=-0.999"),
        ("g", ParamValue::Float(0.999), "g=0.999"),
        ("phase", ParamValue::String("isotropic".into()), "phase=isotropic"),
        ("phase", ParamValue::String("hg".into()), "phase=hg"),
    ] {
        cases.push(Case::with(label, &[f.clone(), (k, v)]));
    }
    cases.push(Case::with(
        "chromatic, in a box",
        &[
            f.clone(),
            ("sigma_t", ParamValue::Rgb([3.0, 0.5, 8.0])),
            ("min", ParamValue::Rgb([-1.0, 0.0, -2.0])),
            ("max", ParamValue::Rgb([1.0, 0.5, 2.0])),
        ],
    ));
    cases.push(Case::with(
        "rotated, with an albedo grid, emissive",
        &[
            f,
            ("rotate_axis", ParamValue::Rgb([1.0, 1.0, 0.0])),
            ("rotate_degrees", ParamValue::Float(35.0)),
            ("albedo_filename", ParamValue::String(conformance::ALBEDO_GRID.into())),
            ("radiance", ParamValue::Float(2.0)),
        ],
    ));
    cases
}

/// Registers the built-in media.
pub fn register_builtins(r: &mut MediumRegistry) -> Result<()> {
    r.register(
        "homogeneous",
        builtin(Homogeneous::DOC, Homogeneous::params(), |p, _: &MediumContext| {
            Homogeneous::build(p).map(Medium::Homogeneous)
        })
        .with_cases(Homogeneous::cases()),
    )?;
    r.register(
        "grid",
        builtin(GRID_DOC, grid_params(), |p, ctx: &MediumContext| build_grid(p, ctx).map(Medium::Grid))
            .with_cases(grid_cases()),
    )
}
