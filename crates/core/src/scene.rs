//! The built scene the integrators trace against: the BVH, triangles with
//! their attributes, materials, lights and the camera. The scene layer
//! (`caustic-scene`) makes it from a description; nothing here knows a
//! scene format.
//!
//! Vertex positions live only in the BVH (its leaf groups): a hit's
//! triangle is read back from there ([`Bvh::triangle`]), in the order the
//! triangles were built in, which is the order of `prims`.

use crate::bxdf::{BxdfFlags, BxdfModel, Material};
use crate::camera::Camera;
use crate::geometry::{barycentric_point, Bvh, Hit};
use crate::light::{AreaLight, Light, SceneSphere};
use crate::light_sampler::{LightSampler, PowerLightSampler};
use crate::math::{Frame, Ray, Vec2, Vec3};
use crate::medium::Medium;
use crate::sampler::Sampler;
use crate::shading::{orient_normals, uv_derivatives, FrameRule, Shading};
use std::sync::Arc;

/// "No index": a triangle without normals, UVs, a light or a material.
pub const NONE: u32 = u32::MAX;

/// What a triangle is made of. Indices are `NONE` where absent.
#[derive(Clone, Copy, Debug)]
pub struct Prim {
    pub material: u32,
    pub light: u32,
    pub normals: u32,
    pub uvs: u32,
    /// Index in `Scene::interfaces` of the media on its two sides, `NONE`
    /// where the triangle's shape is no boundary between media.
    pub interface: u32,
}

/// The media on the two sides of a surface: indices in `Scene::media`,
/// `NONE` for vacuum. `exterior` is on the side the geometric normal
/// points to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MediumInterface {
    pub interior: u32,
    pub exterior: u32,
}

/// A ray's closest hit with the surface attributes shading needs.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    pub p: Vec3,
    /// Bound on the absolute error of `p` per axis: rays leaving the
    /// surface start past it (`math::offset_ray_origin`).
    pub p_err: Vec3,
    pub t: f32,
    /// Unit geometric normal, flipped to the side of the vertex normals
    /// where the mesh has them (they say which side is outside; some
    /// windings disagree), else the winding's.
    pub ng: Vec3,
    /// Unit interpolated shading normal (ng where the mesh has none).
    pub ns: Vec3,
    pub uv: Vec2,
    pub prim: u32,
    pub material: u32,
    pub light: u32,
    /// The triangle's `Prim::interface`.
    pub interface: u32,
}

impl SurfaceHit {
    /// The geometric and shading normals a BxDF here shades with, seen
    /// from `wo` ([`orient_normals`]).
    #[inline]
    pub fn oriented_normals(&self, wo: Vec3, transmission: bool) -> (Vec3, Vec3) {
        orient_normals(self.ng, self.ns, wo, transmission)
    }
}

#[derive(Clone, Debug, Default)]
pub struct SceneStats {
    pub triangles: usize,
    pub dropped_degenerate: usize,
    pub dropped_non_finite: usize,
    pub emissive_triangles: usize,
}

/// A built scene. The heavy parts (BVH with the positions, attributes) are shared:
/// a clone is cheap, and a reload that keeps the geometry shares them with
/// the scene it replaces.
#[derive(Clone)]
pub struct Scene {
    pub camera: Camera,
    pub max_depth: u32,
    pub spp: u32,
    pub seed: u64,
    /// What integrators draw from (its seed is set per pass).
    pub sampler: Sampler,
    /// Triangle i of the BVH is `prims[i]`.
    pub bvh: Arc<Bvh>,
    pub prims: Vec<Prim>,
    pub normals: Arc<[[Vec3; 3]]>,
    pub uvs: Arc<[[Vec2; 3]]>,
    pub materials: Vec<Material>,
    pub material_names: Vec<String>,
    /// How each material makes its shading frame (by material index, as
    /// `materials`): normal and bump maps, UV tangents ([`crate::shading`]).
    pub frame_rules: Vec<FrameRule>,
    /// Area lights first (a triangle's `Prim::light` indexes them), then
    /// the lights the scene names.
    pub lights: Vec<Light>,
    /// Next-event estimation's choice of light (the scene's
    /// `light_sampler`).
    pub light_sampler: LightSampler,
    /// The choice of a light path's first light, which has no shading
    /// point: by power, whatever `light_sampler` is.
    pub emission_sampler: PowerLightSampler,
    /// Indices in `lights` of the lights at infinity: rays that escape see
    /// them.
    pub infinite_lights: Vec<u32>,
    pub sphere: SceneSphere,
    /// Participating media, by the indices interfaces and the camera use.
    pub media: Vec<Medium>,
    pub medium_names: Vec<String>,
    pub interfaces: Vec<MediumInterface>,
    /// The medium the camera sits in (`NONE`: vacuum).
    pub camera_medium: u32,
    /// Whether any triangle has the `null` material: shadow rays then
    /// pass through such surfaces ([`Scene::occluded_toward`]).
    pub null_surfaces: bool,
    pub stats: SceneStats,
    /// Where this scene's zero is in the world: every position here (the
    /// BVH's vertices, hit points, lights, the camera) is in render space,
    /// the world translated by `-origin`, which the scene layer picks so
    /// that the translation rounds nothing and a scene far from the world's
    /// origin keeps small coordinates (`caustic_scene::build`).
    pub origin: Vec3,
}

impl Scene {
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// Every triangle's vertices (light triangles as moved off a surface
    /// they lie in), by primitive index; read from the BVH.
    pub fn triangles(&self) -> impl ExactSizeIterator<Item = [Vec3; 3]> + '_ {
        self.bvh.triangles()
    }

    /// The sampler and light sampler it renders with, for records
    /// (`sampler sobol, light sampler bvh`).
    pub fn sampling(&self) -> String {
        format!("sampler {}, light sampler {}", self.sampler.name(), self.light_sampler.name())
    }

    pub fn has_lights(&self) -> bool {
        !self.emission_sampler.is_empty()
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceHit> {
        self.trace(ray).map(|h| self.surface_at(h))
    }

    /// The closest hit's triangle, distance and barycentrics (what
    /// [`Scene::surface_at`] makes a surface of).
    #[inline]
    pub fn trace(&self, ray: &Ray) -> Option<Hit> {
        match self.far_start(ray) {
            None => self.bvh.intersect(ray),
            Some((near, t0)) => {
                let mut h = self.bvh.intersect(&near)?;
                h.t += t0;
                Some(h)
            }
        }
    }

    /// [`Scene::trace`] of each ray into `out`, the same answers bit for
    /// bit; coherent rays (a row of camera rays) are traced as packets.
    pub fn trace_packet(&self, rays: &[Ray], out: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), out.len());
        if rays.iter().any(|r| self.far_start(r).is_some()) {
            for (r, o) in rays.iter().zip(out) {
                *o = self.trace(r);
            }
        } else {
            self.bvh.intersect_many(rays, out);
        }
    }

    /// The surface at a hit of [`Scene::trace`].
    #[inline]
    pub fn surface_at(&self, h: Hit) -> SurfaceHit {
        let prim = self.prims[h.prim as usize];
        let v = self.bvh.triangle(h.prim);
        let b0 = 1.0 - h.b1 - h.b2;
        // Interpolating the vertices is more accurate than o + t d far
        // away, and its error has a tight bound (math::offset).
        let (p, p_err) = barycentric_point(&v, h.b1, h.b2);
        let mut ng = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        let mut ns = ng;
        if prim.normals != NONE {
            let n = &self.normals[prim.normals as usize];
            let interp = (n[0] * b0 + n[1] * h.b1 + n[2] * h.b2).normalize_or_zero();
            if interp != Vec3::ZERO {
                ns = interp;
                if ns.dot(ng) < 0.0 {
                    ng = -ng;
                }
            }
        }
        let uv = if prim.uvs != NONE {
            let t = &self.uvs[prim.uvs as usize];
            t[0] * b0 + t[1] * h.b1 + t[2] * h.b2
        } else {
            Vec2::ZERO
        };
        SurfaceHit {
            p,
            p_err,
            t: h.t,
            ng,
            ns,
            uv,
            prim: h.prim,
            material: prim.material,
            light: prim.light,
            interface: prim.interface,
        }
    }

    /// The BxDF at `hit` and the frame it shades in, seen from `wo`
    /// (pointing back along the arriving ray): the material's
    /// [`FrameRule`] applied ([`crate::shading`]).
    #[inline(always)]
    pub fn shade(&self, hit: &SurfaceHit, wo: Vec3) -> Shading<'_> {
        // The BxDF (160 bytes, `principled`'s size) is made in its place in
        // the result, and callers bind it by `ref`: made first and moved
        // in, or moved out, it was a memcpy call on every hit (1.3% of
        // the path tracer's time on cornell-box-cg21).
        let mut s = Shading {
            bxdf: self.materials[hit.material as usize].bxdf(hit.uv),
            flags: BxdfFlags::default(),
            ng: hit.ng,
            frame: Frame { x: Vec3::X, y: Vec3::Y, z: Vec3::Z },
        };
        s.flags = s.bxdf.flags();
        let rule = &self.frame_rules[hit.material as usize];
        (s.ng, s.frame) = if rule.is_plain() {
            let (ng, ns) = hit.oriented_normals(wo, s.flags.transmission);
            (ng, Frame::from_z(ns))
        } else {
            let derivatives = self.uv_derivatives(hit.prim);
            rule.frame(hit.ng, hit.ns, hit.uv, derivatives, wo, s.flags.transmission)
        };
        s
    }

    /// ∂p/∂u and ∂p/∂v of triangle `prim` from its UVs, `None` without
    /// UVs or where they are degenerate.
    pub fn uv_derivatives(&self, prim: u32) -> Option<(Vec3, Vec3)> {
        let uvs = self.prims[prim as usize].uvs;
        if uvs == NONE {
            return None;
        }
        uv_derivatives(&self.bvh.triangle(prim), &self.uvs[uvs as usize])
    }

    /// A ray from farther than 16 scene radii (a camera 1e6 away from a
    /// unit scene) is started again 2 radii before its closest approach
    /// to the scene's centre, where nothing can be (the scene's sphere
    /// bounds it): along the same line, but with the small t whose f32
    /// resolution orders surfaces a hundredth of a unit apart (at t = 1e6
    /// an f32 t resolves 0.06, so the front and back faces of a thin object
    /// would trade places). The new origin is computed in f64. Returns the
    /// ray and the t it starts at.
    #[inline]
    fn far_start(&self, ray: &Ray) -> Option<(Ray, f32)> {
        const FAR: f32 = 16.0;
        let r = self.sphere.radius;
        if (ray.o - self.sphere.center).length_squared() <= (FAR * r) * (FAR * r) {
            return None;
        }
        let (o, d, c) = (ray.o.as_dvec3(), ray.d.as_dvec3(), self.sphere.center.as_dvec3());
        let dd = d.length_squared();
        if !(dd > 0.0) {
            return None;
        }
        let t0 = (c - o).dot(d) / dd - 2.0 * r as f64 / dd.sqrt();
        if !(t0 > 0.0) || t0 >= ray.t_max as f64 {
            return None;
        }
        let near = Ray { o: (o + d * t0).as_vec3(), d: ray.d, t_max: (ray.t_max as f64 - t0) as f32 };
        Some((near, t0 as f32))
    }

    /// The material seen through each pixel's centre (`NONE` where the
    /// camera ray escapes), row by row: regions for per-material error
    /// tables.
    pub fn materials_at_pixel_centres(&self) -> Vec<u32> {
        let (w, h) = (self.camera.width, self.camera.height);
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| {
                let ray = self.camera.generate_ray(x as f32 + 0.5, y as f32 + 0.5);
                self.intersect(&ray).map_or(NONE, |h| h.material)
            })
            .collect()
    }

    /// Index of the material called `name`.
    pub fn material_id(&self, name: &str) -> Option<u32> {
        self.material_names.iter().position(|n| n == name).map(|i| i as u32)
    }

    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.bvh.occluded(ray)
    }

    /// Whether a shadow ray toward a point on `light` is blocked by
    /// anything but the light's own triangle. Surfaces of the `null`
    /// material do not block (they are boundaries between media, which
    /// only `volpath` sees).
    #[inline]
    pub fn occluded_toward(&self, ray: &Ray, light: &Light) -> bool {
        if self.null_surfaces {
            return self.occluded_past_null(ray, light);
        }
        match light {
            Light::Area(AreaLight { prim: Some(p), .. }) => self.bvh.occluded_except(ray, *p),
            _ => self.bvh.occluded(ray),
        }
    }

    /// [`Scene::occluded_toward`] walking through null surfaces.
    fn occluded_past_null(&self, ray: &Ray, light: &Light) -> bool {
        let own = match light {
            Light::Area(AreaLight { prim: Some(p), .. }) => *p,
            _ => NONE,
        };
        let mut r = *ray;
        // A bound on the walk: a ray crosses a closed boundary twice.
        for _ in 0..256 {
            let Some(h) = self.intersect(&r) else { return false };
            if h.prim == own {
                return false;
            }
            if !self.is_null(&h) {
                return true;
            }
            let Some(next) = self.continue_ray(&r, &h) else { return false };
            r = next;
        }
        true
    }

    /// Whether the hit surface is a `null` boundary.
    #[inline]
    pub fn is_null(&self, hit: &SurfaceHit) -> bool {
        self.materials.get(hit.material as usize).is_some_and(|m| m.is_null())
    }

    /// `ray` continued past `hit` in the same direction, over what is left
    /// of its extent (`None` when nothing is).
    #[inline]
    pub fn continue_ray(&self, ray: &Ray, hit: &SurfaceHit) -> Option<Ray> {
        let n = if hit.ng.dot(ray.d) > 0.0 { hit.ng } else { -hit.ng };
        let o = crate::math::offset_ray_origin(hit.p, hit.p_err, n);
        let t_max = if ray.t_max.is_finite() { ray.t_max - (o - ray.o).dot(ray.d) } else { f32::INFINITY };
        (t_max > 0.0).then_some(Ray { o, d: ray.d, t_max })
    }

    /// The medium a ray leaving `hit` in direction `w` is in, having been
    /// in `current`: the interface's side `w` points to, or `current`
    /// where the surface is no boundary.
    #[inline]
    pub fn medium_after(&self, hit: &SurfaceHit, current: u32, w: Vec3) -> u32 {
        match self.interfaces.get(hit.interface as usize) {
            None => current,
            Some(i) if hit.ng.dot(w) > 0.0 => i.exterior,
            Some(i) => i.interior,
        }
    }

    /// Whether the scene has participating media.
    pub fn has_media(&self) -> bool {
        !self.media.is_empty()
    }
}
