//! MIS weights of all strategies of a path in O(1) per connection: the
//! recursive quantities of Georgiev, "Implementing Vertex Connection and
//! Merging" (2012, tech. rep. sections 4-5), without the merging terms.
//!
//! For a path x_0 (on the light) ... x_k (the lens), strategy s has the
//! density `p_s = prod_{i<s} P->(x_i) * prod_{s<=i<k} P<-(x_i)`: each
//! vertex per unit area as the light side (`P->`) or the camera side
//! (`P<-`) made it (the lens point is made alike by all strategies and
//! cancels). The weight of s is `p_s^b / sum_i p_i^b` over the strategies
//! that can make the path. Each subpath carries two numbers that hold its
//! half of that sum divided by its own density, so a connection adds them
//! up with the one or two densities only it knows:
//!
//! - `d_vcm`: the strategy that would connect at this vertex's
//!   predecessor on the subpath (for a light subpath at its first vertex:
//!   the light sample, s = 1), relative to this one;
//! - `d_vc`: all the strategies further back.
//!
//! Delta vertices: a delta BSDF cannot end a connection, so `d_vcm` goes to
//! 0 there and its forward and reverse pdfs (equal) cancel; a light that is
//! a delta in position cannot be hit (`d_vc` = 0), one at infinity has no
//! distance to its first vertex. Densities are per unit area with geometric
//! normals' cosines; the camera's per unit area of the whole image plane.
//!
//! **Two light choices.** The light sample (s = 1) picks its light with
//! the scene's light sampler at the vertex it lights (a light BVH weighs
//! the lights by where that vertex is), the light subpath with the
//! emission sampler (by power): x_0's density differs between s = 1 and
//! s >= 2 by the ratio of the two probabilities, which the light subpath
//! takes in at its first vertex ([`Heuristic::light_choice`]) and the light
//! sample in its emission ratio.
//!
//! **Light paths per camera sample.** A sample may trace its light subpath
//! only with probability `n_l` (`light_paths`, in (0, 1]); every strategy
//! that uses the light subpath (s >= 2, light tracing among them) then has
//! density `n_l p_s`, the light sample (s = 1) and emission hits (s = 0)
//! keep `p_s`. Only the ratios that cross from s <= 1 to s >= 2 change:
//! the light subpath's start (its two numbers hold the s = 0 and s = 1
//! terms) is divided by `n_l`, and the camera side's share at s = 0 and
//! s = 1 (all s >= 2 terms but the light sample's) is multiplied by it.

/// The power of the heuristic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Heuristic {
    Balance,
    Power,
}

/// What a subpath carries for MIS.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MisState {
    pub d_vcm: f32,
    pub d_vc: f32,
}

/// How an emission was made (densities as `LightModel::sample_le` gives them).
#[derive(Clone, Copy, Debug)]
pub struct Emission {
    /// Probability of choosing the light.
    pub pmf: f32,
    /// Area density of the point (1 for a delta in position; the disc's
    /// for a light at infinity).
    pub pdf_pos: f32,
    /// Solid-angle density of the direction (1 for a delta in direction).
    pub pdf_dir: f32,
    /// |cos| of the direction with the light's normal (1 for point lights
    /// and lights at infinity).
    pub cos: f32,
    /// A delta in position or direction: camera paths cannot hit it.
    pub delta: bool,
    pub infinite: bool,
}

impl Heuristic {
    #[inline]
    pub fn m(self, x: f32) -> f32 {
        match self {
            Heuristic::Balance => x,
            Heuristic::Power => x * x,
        }
    }

    /// A light subpath leaving the light, traced for a fraction
    /// `light_paths` of the camera samples.
    pub fn light_start(self, e: &Emission, light_paths: f32) -> MisState {
        let emission_pdf = e.pmf * e.pdf_pos * e.pdf_dir;
        // The light sample's density of x_0 over the emission's density of
        // x_0 and the direction: per area of x_1 once `arrive` converts.
        let d_vcm = if e.infinite { 1.0 / e.pdf_pos } else { 1.0 / e.pdf_dir };
        let d_vc = if e.delta { 0.0 } else { e.cos / emission_pdf };
        MisState { d_vcm: self.m(d_vcm / light_paths), d_vc: self.m(d_vc / light_paths) }
    }

    /// A camera subpath: `pdf_dir` the camera's solid-angle density of the
    /// ray; `light_tracing` whether the t = 1 strategies exist.
    pub fn camera_start(self, pdf_dir: f32, light_tracing: bool) -> MisState {
        let d_vcm = if light_tracing && pdf_dir > 0.0 { self.m(1.0 / pdf_dir) } else { 0.0 };
        MisState { d_vcm, d_vc: 0.0 }
    }

    /// At the light subpath's first vertex: `ratio` the light sampler's
    /// probability of choosing the subpath's light from there over the
    /// emission sampler's (the s = 1 term of the sums).
    pub fn light_choice(self, st: &mut MisState, ratio: f32) {
        st.d_vcm *= self.m(ratio);
    }

    /// The subpath reached a vertex over `dist` at |cos| `cos` with its
    /// geometric normal; `from_infinity`: the first vertex after a light at
    /// infinity (its density is per solid angle, no distance).
    pub fn arrive(self, st: &mut MisState, cos: f32, dist: f32, from_infinity: bool) {
        if !from_infinity {
            st.d_vcm *= self.m(dist * dist);
        }
        st.d_vcm /= self.m(cos);
        st.d_vc /= self.m(cos);
    }

    /// The subpath leaves a vertex: `cos_out` |cos| of the new direction
    /// with the geometric normal, `fwd` the pdf of sampling it, `rev` the
    /// pdf of the opposite sampling (from the new direction back).
    pub fn scatter(self, st: &mut MisState, cos_out: f32, fwd: f32, rev: f32, delta: bool) {
        if delta {
            st.d_vcm = 0.0;
            st.d_vc *= self.m(cos_out);
        } else {
            st.d_vc = self.m(cos_out / fwd) * (st.d_vc * self.m(rev) + st.d_vcm);
            st.d_vcm = self.m(1.0 / fwd);
        }
    }

    /// s = 0, the camera subpath hit the light: the other strategies' share,
    /// with `direct` the light sample's density of the point (per area; per
    /// solid angle at infinity), with the light sampler's probability at
    /// the previous vertex, and `emission` the light subpath's
    /// (`pmf * pdf_pos * pdf_dir`) times the light paths per camera sample.
    pub fn emitted(self, cam: &MisState, direct: f32, emission: f32) -> f32 {
        self.m(direct) * cam.d_vcm + self.m(emission) * cam.d_vc
    }

    /// s = 1, a light sample at a camera vertex: `bsdf` the BSDF's
    /// solid-angle pdf of the direction (0 for a delta light), `direct` the
    /// light sample's solid-angle pdf (with the pmf), `emission_ratio` the
    /// emission's density of the light point and the camera vertex (per
    /// unit area) over the light sample's density of the light point
    /// (finite lights: `pdf_dir cos / dist^2`; at infinity: `pdf_pos cos`;
    /// each times the emission's light choice over the light sample's) times
    /// the light paths per camera sample, `rev` the camera vertex's pdf from the light's
    /// direction back along the camera subpath.
    pub fn light_sample(self, cam: &MisState, bsdf: f32, direct: f32, emission_ratio: f32, rev: f32) -> f32 {
        self.m(bsdf / direct) + self.m(emission_ratio) * (cam.d_vcm + cam.d_vc * self.m(rev))
    }

    /// s >= 2, t >= 2: `camera_pdf_a` the camera vertex's pdf of making the
    /// light vertex, per area there; `light_pdf_a` the reverse;
    /// `camera_rev` / `light_rev` each end's pdf from the connection back
    /// along its own subpath.
    pub fn connect(
        self,
        cam: &MisState,
        light: &MisState,
        camera_pdf_a: f32,
        light_pdf_a: f32,
        camera_rev: f32,
        light_rev: f32,
    ) -> f32 {
        self.m(camera_pdf_a) * (light.d_vcm + light.d_vc * self.m(light_rev))
            + self.m(light_pdf_a) * (cam.d_vcm + cam.d_vc * self.m(camera_rev))
    }

    /// t = 1, a light vertex seen by the camera: `camera_pdf_a` the
    /// camera's density of the vertex per unit area, `rev` the vertex's pdf
    /// from the camera's direction back along the light subpath.
    pub fn to_camera(self, light: &MisState, camera_pdf_a: f32, rev: f32) -> f32 {
        self.m(camera_pdf_a) * (light.d_vcm + light.d_vc * self.m(rev))
    }
}

/// `1 / (1 + others)`: a strategy's weight from the others' share.
#[inline]
pub fn weight(others: f32) -> f32 {
    1.0 / (1.0 + others)
}

#[cfg(test)]
mod tests {
    //! The recursive weights against Veach's definition on random paths:
    //! every length from 1 to 8 segments, delta vertices anywhere between
    //! the ends, area and point lights, both heuristics, light tracing on
    //! and off, one light path per camera sample and fewer, the light
    //! sample's light choice other than the emission's. The explicit
    //! weights are computed from the products of per-vertex densities; the
    //! recursive ones by walking each strategy's two subpaths through the
    //! functions the integrator calls.
    use super::*;
    use caustic_plugin::math::{Pcg32, Vec3, INV_PI};

    struct Path {
        x: Vec<Vec3>,
        n: Vec<Vec3>,
        /// Interior vertex i is a delta BSDF.
        delta: Vec<bool>,
        point_light: bool,
        /// The emission's probability of the light.
        pmf: f32,
        /// The light sample's at x_1 (another light sampler's).
        pmf_direct: f32,
        light_area: f32,
        /// The camera's solid-angle density toward x_{k-1}.
        cam_pdf: f32,
    }

    impl Path {
        fn k(&self) -> usize {
            self.x.len() - 1
        }
        fn dir(&self, a: usize, b: usize) -> Vec3 {
            (self.x[b] - self.x[a]).normalize()
        }
        fn d2(&self, a: usize, b: usize) -> f32 {
            (self.x[b] - self.x[a]).length_squared()
        }
        fn cos(&self, at: usize, toward: usize) -> f32 {
            self.n[at].dot(self.dir(at, toward)).abs()
        }
        /// The BSDF pdf at interior vertex i of going to `to` having come
        /// from `from`: a lobe around the normal, not symmetric in its
        /// arguments (so forward and reverse differ), 1 for a delta.
        fn pdf(&self, i: usize, from: usize, to: usize) -> f32 {
            if self.delta[i] {
                return 1.0;
            }
            let (ci, co) = (self.cos(i, to), self.cos(i, from));
            (0.2 + ci) * (0.5 + co) * INV_PI
        }
        /// The light's direction pdf toward x_1.
        fn light_dir_pdf(&self) -> f32 {
            if self.point_light {
                0.25 * INV_PI
            } else {
                self.cos(0, 1) * INV_PI
            }
        }
        fn light_pos_pdf(&self) -> f32 {
            if self.point_light {
                1.0
            } else {
                1.0 / self.light_area
            }
        }
        /// Density of x_i made by the light side.
        fn fwd(&self, i: usize) -> f32 {
            match i {
                0 => self.pmf * self.light_pos_pdf(),
                1 => self.light_dir_pdf() * self.cos(1, 0) / self.d2(0, 1),
                _ => self.pdf(i - 1, i - 2, i) * self.cos(i, i - 1) / self.d2(i - 1, i),
            }
        }
        /// Density of x_i made by the camera side.
        fn rev(&self, i: usize) -> f32 {
            let k = self.k();
            if i == k - 1 {
                self.cam_pdf * self.cos(i, k) / self.d2(i, k)
            } else {
                self.pdf(i + 1, i + 2, i) * self.cos(i, i + 1) / self.d2(i, i + 1)
            }
        }
        fn valid(&self, s: usize, light_tracing: bool) -> bool {
            let k = self.k();
            let t = k + 1 - s;
            if t == 1 && (!light_tracing || s == 1) {
                return false;
            }
            if s == 0 {
                return !self.point_light;
            }
            let end_ok = |i: usize| i == 0 || i == k || !self.delta[i];
            end_ok(s - 1) && end_ok(s)
        }
        /// `n_l` light paths per camera sample: the strategies that use
        /// the light subpath (s >= 2) are that much less likely.
        fn explicit(&self, h: Heuristic, light_tracing: bool, n_l: f32) -> Vec<Option<f64>> {
            let k = self.k();
            let p: Vec<f64> = (0..=k)
                .map(|s| {
                    let light: f64 = (0..s).map(|i| self.fwd(i) as f64).product();
                    let cam: f64 = (s..k).map(|i| self.rev(i) as f64).product();
                    // s = 1 chose the light with the light sampler.
                    let choice = if s == 1 { (self.pmf_direct / self.pmf) as f64 } else { 1.0 };
                    light * cam * choice * if s >= 2 { n_l as f64 } else { 1.0 }
                })
                .collect();
            let pw = |x: f64| if h == Heuristic::Power { x * x } else { x };
            let total: f64 = (0..=k).filter(|&s| self.valid(s, light_tracing)).map(|s| pw(p[s])).sum();
            (0..=k).map(|s| self.valid(s, light_tracing).then(|| pw(p[s]) / total)).collect()
        }

        /// The light subpath of strategy s, up to x_{s-1}.
        fn light_walk(&self, h: Heuristic, s: usize, n_l: f32) -> MisState {
            let e = Emission {
                pmf: self.pmf,
                pdf_pos: self.light_pos_pdf(),
                pdf_dir: self.light_dir_pdf(),
                cos: if self.point_light { 1.0 } else { self.cos(0, 1) },
                delta: self.point_light,
                infinite: false,
            };
            let mut st = h.light_start(&e, n_l);
            for i in 1..s {
                h.arrive(&mut st, self.cos(i, i - 1), self.d2(i - 1, i).sqrt(), false);
                if i == 1 {
                    h.light_choice(&mut st, self.pmf_direct / self.pmf);
                }
                if i + 1 < s {
                    h.scatter(
                        &mut st,
                        self.cos(i, i + 1),
                        self.pdf(i, i - 1, i + 1),
                        self.pdf(i, i + 1, i - 1),
                        self.delta[i],
                    );
                }
            }
            st
        }

        /// The camera subpath of strategy s, up to x_s.
        fn camera_walk(&self, h: Heuristic, s: usize, light_tracing: bool) -> MisState {
            let k = self.k();
            let mut st = h.camera_start(self.cam_pdf, light_tracing);
            for i in (s..k).rev() {
                h.arrive(&mut st, self.cos(i, i + 1), self.d2(i, i + 1).sqrt(), false);
                if i > s {
                    h.scatter(
                        &mut st,
                        self.cos(i, i - 1),
                        self.pdf(i, i + 1, i - 1),
                        self.pdf(i, i - 1, i + 1),
                        self.delta[i],
                    );
                }
            }
            st
        }

        fn recursive(&self, h: Heuristic, light_tracing: bool, n_l: f32) -> Vec<Option<f64>> {
            let k = self.k();
            (0..=k)
                .map(|s| {
                    if !self.valid(s, light_tracing) {
                        return None;
                    }
                    let t = k + 1 - s;
                    let others = if s == 0 {
                        if k == 1 {
                            0.0
                        } else {
                            let cam = self.camera_walk(h, 0, light_tracing);
                            let direct = self.pmf_direct * self.light_pos_pdf();
                            let emission = self.pmf * self.light_pos_pdf() * self.light_dir_pdf();
                            h.emitted(&cam, direct, emission * n_l)
                        }
                    } else if t == 1 {
                        let light = self.light_walk(h, s, n_l);
                        let camera_pdf_a = self.cam_pdf * self.cos(k - 1, k) / self.d2(k - 1, k);
                        h.to_camera(&light, camera_pdf_a, self.pdf(k - 1, k, k - 2))
                    } else if s == 1 {
                        let cam = self.camera_walk(h, 1, light_tracing);
                        let bsdf = if self.point_light { 0.0 } else { self.pdf(1, 2, 0) };
                        let direct = self.pmf_direct * self.light_pos_pdf() * self.d2(0, 1)
                            / if self.point_light { 1.0 } else { self.cos(0, 1) };
                        let ratio =
                            self.light_dir_pdf() * self.cos(1, 0) / self.d2(0, 1) * (self.pmf / self.pmf_direct) * n_l;
                        h.light_sample(&cam, bsdf, direct, ratio, self.pdf(1, 0, 2))
                    } else {
                        let (cam, light) = (self.camera_walk(h, s, light_tracing), self.light_walk(h, s, n_l));
                        let camera_pdf_a = self.pdf(s, s + 1, s - 1) * self.cos(s - 1, s) / self.d2(s - 1, s);
                        let light_pdf_a = self.pdf(s - 1, s - 2, s) * self.cos(s, s - 1) / self.d2(s - 1, s);
                        h.connect(
                            &cam,
                            &light,
                            camera_pdf_a,
                            light_pdf_a,
                            self.pdf(s, s - 1, s + 1),
                            self.pdf(s - 1, s, s - 2),
                        )
                    };
                    Some(weight(others) as f64)
                })
                .collect()
        }
    }

    fn random_path(rng: &mut Pcg32, k: usize) -> Path {
        let mut v = |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f32();
        let x: Vec<Vec3> = (0..=k).map(|_| Vec3::new(v(-1.0, 1.0), v(-1.0, 1.0), v(-1.0, 1.0))).collect();
        let mut n: Vec<Vec3> =
            (0..=k).map(|_| Vec3::new(v(-1.0, 1.0), v(-1.0, 1.0), v(-1.0, 1.0)).normalize()).collect();
        // The light faces x_1.
        if n[0].dot(x[1] - x[0]) < 0.0 {
            n[0] = -n[0];
        }
        let delta = (0..=k).map(|i| i > 0 && i < k && v(0.0, 1.0) < 0.35).collect();
        Path {
            x,
            n,
            delta,
            point_light: v(0.0, 1.0) < 0.3,
            pmf: v(0.1, 1.0),
            pmf_direct: v(0.05, 1.0),
            light_area: v(0.05, 2.0),
            cam_pdf: v(0.2, 5.0),
        }
    }

    #[test]
    fn recursive_weights_equal_veachs_and_sum_to_one() {
        let mut rng = Pcg32::new(17, 3);
        let mut checked = 0;
        for k in 1..=8 {
            for _ in 0..400 {
                let path = random_path(&mut rng, k);
                for h in [Heuristic::Balance, Heuristic::Power] {
                    for (light_tracing, n_l) in [(true, 1.0), (false, 1.0), (true, 0.3), (false, 0.05)] {
                        let want = path.explicit(h, light_tracing, n_l);
                        let got = path.recursive(h, light_tracing, n_l);
                        let sum: f64 = got.iter().flatten().sum();
                        let any = want.iter().any(Option::is_some);
                        if any {
                            assert!(
                                (sum - 1.0).abs() < 1e-3,
                                "k={k} {h:?} lt={light_tracing} n_l={n_l}: weights sum to {sum}: {got:?}"
                            );
                        }
                        for (s, (w, g)) in want.iter().zip(&got).enumerate() {
                            match (w, g) {
                                (Some(w), Some(g)) => {
                                    assert!(
                                        (w - g).abs() < 1e-3 * w.max(1e-3),
                                        "k={k} s={s} {h:?} lt={light_tracing} n_l={n_l} delta={:?} point={}: {g} vs {w}",
                                        path.delta,
                                        path.point_light
                                    );
                                    checked += 1;
                                }
                                (None, None) => {}
                                _ => panic!("k={k} s={s}: validity differs: {w:?} vs {g:?}"),
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 40_000, "{checked}");
    }
}
