//! Primary-sample-space Metropolis light transport, the `mlt` plugin's
//! integrator `mlt` (Kelemen et al. 2002), over the BDPT plugin's sampler
//! of paths, multiplexed over path lengths and strategies (Hachisuka et
//! al. 2014). Build it with `cargo build --release -p mlt`, load it with
//! `--plugin mlt`, pick it with `--integrator mlt`.
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `max_depth` | int | -1 | as `path`'s and `bdpt`'s (-1: the scene's, else 5) |
//! | `mutations_per_pixel` | float | 1 | chain steps per pixel per sample per pixel of the pass |
//! | `large_step_probability` | float | 0.3 | probability of a fresh, independent sample |
//! | `sigma` | float | 0.01 | standard deviation of a small step per dimension |
//! | `bootstrap_samples` | int | 100000 | samples that estimate the image's brightness and pick the chains' starts |
//! | `chains` | int | 256 | Markov chains (about: each path length with light gets at least one) |
//! | `multiplex` | bool | true | one strategy per state, chains per path length (false: whole BDPT samples) |
//!
//! **Multiplexed (the default).** A chain explores the paths of one length
//! d (scattering events). Its state is the vector of the uniform numbers
//! one BDPT sample of that length draws, one of which picks a strategy
//! (s, t) of the d + 2 (one for d = 0) that make such paths
//! ([`STRATEGY_DIM`]); the state's contribution is that strategy alone,
//! with its MIS weight, times the number of strategies: at the camera
//! sample's film position for t >= 2, at the splat's for light tracing
//! (t = 1). Subpaths are traced only as far as the strategy joins them
//! and without Russian roulette, so a step costs one connection, not
//! BDPT's all. The target f is the contribution's luminance. Each length
//! has its own brightness b_d (the mean f of its bootstrap samples, then
//! of every large step too, refined pass by pass), its
//! own chains and its share of a pass's steps (both in proportion to
//! sqrt(b_d), `shares`), so lengths are stratified rather than left to
//! the chains' starts.
//!
//! **Whole samples** (`multiplex: false`, Kelemen et al.'s form). A state
//! is a whole BDPT sample: every dimension it draws, and its contribution
//! everything the sample adds to the film (the camera ray's estimate and
//! every light tracing splat), over one brightness b.
//!
//! **Steps.** A large step draws the vector afresh, a small one moves each
//! number by a symmetric deviate of standard deviation `sigma`
//! (`step_deviate`), wrapped; the proposal is accepted with
//! min(1, f(y)/f(x)). Both states deposit, weighted by their acceptance
//! (the expected-value form, Veach 1997 section 11.4): `(1 - a) b / f(x)`
//! for the current one and `a b / f(y)` for the proposal, scaled by the
//! pass's steps over its length's steps (1 without multiplexing). The
//! chains start at bootstrap samples picked in proportion to f (no
//! start-up bias).
//!
//! **Passes.** The first pass of a render (sample 0) bootstraps and starts
//! the chains seeded by (seed, chain); later passes continue them (the
//! integrator holds them, so one render at a time uses it). Chains sum a
//! pass's deposits in `LANES` film-sized images kept for the render
//! (chain k in lane k mod lanes, in chain order), merged in lane order,
//! so an image is the same on any thread count for the same passes. A
//! pass of `spp` takes `spp x mutations_per_pixel x pixels` steps; the
//! film divides the deposits by the steps taken (as it divides light
//! tracing's splats by its light paths). A multiplexed pass cancelled
//! part way deposits nothing (its lengths' shares would be uneven); the
//! chains keep the steps they took.

use crate::bdpt::{dimensions_for, Bdpt, Strategies, STRATEGY_DIM};
use caustic_plugin::film::{Film, SplatImage, Splats};
use caustic_plugin::integrator::{max_depth, max_depth_param, Integrator, IntegratorContext, PassContext, PassStats};
use caustic_plugin::math::{hash_u64, Pcg32, Ray};
use caustic_plugin::registries::Registries;
use caustic_plugin::registry::{param, Case, Entry, ParamKind, ParamValue};
use caustic_plugin::sampler::{layout, PrimarySampler, Sampler};
use caustic_plugin::scene::Scene;
use caustic_plugin::Plugin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

pub const MLT_NAME: &str = "mlt";

/// Dimensions held in the state vector; BDPT draws past them only for
/// paths longer than about 140 bounces (those get hashed values that a
/// large step renews).
const MAX_DIMS: u32 = 2048;

pub struct Mlt {
    pub bdpt: Bdpt,
    pub mutations_per_pixel: f32,
    pub large_step: f32,
    pub sigma: f32,
    pub bootstrap: u32,
    pub chains: u32,
    /// One strategy per state, chains per path length (Hachisuka et al.
    /// 2014); false: whole BDPT samples (Kelemen et al. 2002).
    pub multiplex: bool,
    /// The chains of the render in progress.
    state: Mutex<Option<Chains>>,
}

impl Mlt {
    /// Multiplexed MLT over `bdpt`'s paths; its Russian roulette is turned
    /// off (a state's length is fixed).
    pub fn new(bdpt: Bdpt, mutations_per_pixel: f32, large_step: f32, sigma: f32, bootstrap: u32, chains: u32) -> Mlt {
        let bdpt = Bdpt { rr_depth: u32::MAX, ..bdpt };
        Mlt::form(bdpt, mutations_per_pixel, large_step, sigma, bootstrap, chains, true)
    }

    /// Kelemen et al.'s form: a state is a whole BDPT sample (all its
    /// strategies, `bdpt`'s Russian roulette).
    pub fn whole_samples(
        bdpt: Bdpt,
        mutations_per_pixel: f32,
        large_step: f32,
        sigma: f32,
        bootstrap: u32,
        chains: u32,
    ) -> Mlt {
        Mlt::form(bdpt, mutations_per_pixel, large_step, sigma, bootstrap, chains, false)
    }

    fn form(
        bdpt: Bdpt,
        mutations_per_pixel: f32,
        large_step: f32,
        sigma: f32,
        bootstrap: u32,
        chains: u32,
        multiplex: bool,
    ) -> Mlt {
        // A chain's state is a sample with its light subpath (all of BDPT's
        // strategies, or the one a multiplexed state picked).
        let bdpt = Bdpt { light_paths: 1.0, ..bdpt };
        let state = Mutex::new(None);
        Mlt { bdpt, mutations_per_pixel, large_step, sigma, bootstrap, chains, multiplex, state }
    }
}

impl Default for Mlt {
    fn default() -> Self {
        Mlt::new(Bdpt::default(), 1.0, 0.3, 0.01, 100_000, 256)
    }
}

/// One state of a chain: its numbers, the seed of the dimensions past them,
/// and what it contributes.
struct State {
    /// The path length it samples (multiplexed), `None`: whole samples.
    depth: Option<u32>,
    values: Vec<f32>,
    seed: u64,
    splats: Splats,
    f: f32,
}

impl Mlt {
    /// The dimensions a state of `depth` holds.
    fn dims(&self, depth: Option<u32>) -> usize {
        let d = match depth {
            Some(d) => dimensions_for(d),
            None => self.bdpt.dimensions(),
        };
        d.min(MAX_DIMS) as usize
    }

    /// How many groups of chains there are: one per path length, or one
    /// for all.
    fn n_lengths(&self) -> u64 {
        if self.multiplex {
            self.bdpt.max_depth as u64 + 1
        } else {
            1
        }
    }

    /// The path length of bootstrap sample `i` (they take turns).
    fn length_of(&self, i: u64) -> Option<u32> {
        self.multiplex.then(|| (i % self.n_lengths()) as u32)
    }

    /// Evaluates the sample `st.values`: its contributions into
    /// `st.splats`, their luminance into `st.f`.
    fn eval(&self, scene: &Scene, st: &mut State, rays: &mut u64) {
        // The state's numbers move into the sampler and back (no copy).
        let mut sampler = Sampler::Primary(PrimarySampler::new(std::mem::take(&mut st.values), st.seed));
        let sampler = &mut sampler;
        st.splats.clear();
        let cam = &scene.camera;
        sampler.start_pixel_sample([0, 0], 0);
        let [u, v] = sampler.pixel_2d();
        let (x, y) = (u * cam.width as f32, v * cam.height as f32);
        let ray: Ray = if cam.aperture > 0.0 {
            sampler.set_dimension(layout::LENS);
            cam.generate_ray_lens(x, y, sampler.next_2d())
        } else {
            cam.generate_ray(x, y)
        };
        let (strategies, n) = match st.depth {
            None => (Strategies::All, 1),
            Some(0) => (Strategies::One(0, 2), 1),
            Some(d) => {
                let n = d + 2;
                sampler.set_dimension(STRATEGY_DIM);
                let s = ((sampler.next_1d() * n as f32) as u32).min(n - 1);
                (Strategies::One(s, n - s), n)
            }
        };
        let l = self.bdpt.sample(scene, ray, sampler, rays, &mut st.splats, strategies);
        st.splats.add([x, y], l);
        // Each of the n strategies is picked with probability 1/n.
        st.splats.scale(n as f32);
        st.f = st.splats.entries().iter().map(|(_, l)| l.luminance().max(0.0)).sum();
        if !st.f.is_finite() {
            st.f = 0.0;
        }
        if let Sampler::Primary(p) = std::mem::take(sampler) {
            st.values = p.values;
        }
    }

    fn fresh(&self, rng: &mut Pcg32, st: &mut State) {
        st.values.clear();
        st.values.extend((0..self.dims(st.depth)).map(|_| rng.next_f32()));
        st.seed = ((rng.next_u32() as u64) << 32) | rng.next_u32() as u64;
    }

    /// The bootstrap sample `i` of the pass keyed `key` (its numbers from
    /// its own stream, so a chain can make it again).
    fn bootstrap_state(&self, key: u64, i: u64, st: &mut State) {
        st.depth = self.length_of(i);
        let mut rng = Pcg32::new(hash_u64(key ^ hash_u64(i)), 7);
        self.fresh(&mut rng, st);
    }

    fn new_state(&self, scene: &Scene) -> State {
        let cam = &scene.camera;
        State {
            depth: None,
            values: Vec::new(),
            seed: 0,
            splats: Splats::new(cam.width, cam.height, cam.filter),
            f: 0.0,
        }
    }
}

/// A symmetric deviate of standard deviation 1: the triangular density on
/// (-sqrt 6, sqrt 6), the difference of two 16-bit uniforms from one draw
/// (a small step moves every number of a state; Box-Muller normals' log
/// and cosine took a tenth of a multiplexed step's time in a profile).
fn step_deviate(rng: &mut Pcg32) -> f32 {
    let r = rng.next_u32();
    let d = (r & 0xffff) as f32 - (r >> 16) as f32;
    d * (6.0f32.sqrt() / 65536.0)
}

/// The chains of one path length (or of all, without multiplexing).
struct Group {
    /// The targets of its independent samples so far (the bootstrap's and
    /// every large step's), summed, and their count: the brightness b is
    /// their mean, refined pass by pass.
    f_sum: f64,
    f_count: u64,
    /// Its chains' indices.
    chains: std::ops::Range<usize>,
}

impl Group {
    fn b(&self) -> f64 {
        if self.f_count == 0 {
            0.0
        } else {
            self.f_sum / self.f_count as f64
        }
    }
}

/// A chain: its state, its random stream, and what its large steps found
/// this pass (f summed, count).
struct Chain {
    x: State,
    rng: Pcg32,
    large: (f64, u64),
}

/// Deposits are summed per lane, a film-sized image a fixed set of chains
/// share (chain k in lane k mod lanes, in chain order), kept from pass to
/// pass: as many lanes as this, or chains if fewer.
const LANES: usize = 16;

/// What a render's chains carry from one pass to the next: the groups'
/// brightness, each chain, and the lanes' images.
struct Chains {
    width: u32,
    height: u32,
    groups: Vec<Group>,
    chains: Vec<Mutex<Chain>>,
    lanes: Vec<Mutex<SplatImage>>,
}

/// What each path length gets of the chains and of a pass's steps, from
/// its brightness: in proportion to sqrt(b_d). In proportion to b_d would
/// be Metropolis's own rule (time where the light is), but the directly
/// seen lamps of a scene (length 0) or its direct light then take most of
/// the steps while relative error is worst in the dim, longer lengths;
/// measured with `caustic bench` at 4 and 16 s, sqrt gave veach-mis 2.1x
/// and 2.9x lower relMSE, the Cornell box 7% and 6% lower, the caustic
/// scene 19% and 16% higher.
fn shares(bs: &[f64]) -> Vec<f64> {
    bs.iter().map(|b| b.max(0.0).sqrt()).collect()
}

/// `total` split into integers in proportion to `weights` (cumulative
/// rounding: the parts add up to `total`).
fn apportion(total: u64, weights: &[f64]) -> Vec<u64> {
    let sum: f64 = weights.iter().sum();
    let (mut acc, mut prev) = (0.0, 0u64);
    weights
        .iter()
        .map(|&w| {
            acc += w;
            let upto = if sum > 0.0 { ((total as f64 * acc / sum).round() as u64).min(total) } else { 0 };
            let part = upto.saturating_sub(prev);
            prev = prev.max(upto);
            part
        })
        .collect()
}

impl Mlt {
    /// The bootstrap: f of `bootstrap_samples` independent samples (in
    /// parallel chunks; sample i has path length i mod the lengths), each
    /// length's mean b_d, its chains in proportion to sqrt(b_d) (at least one),
    /// each starting at one of its bootstrap samples picked in proportion
    /// to f. `None` for a black image.
    fn start(&self, scene: &Scene, ctx: &PassContext, w: u32, h: u32, rays: &AtomicU64) -> Option<Chains> {
        let key = hash_u64(ctx.seed ^ 0x6d6c_7400);
        const CHUNK: u64 = 512;
        let n_len = self.n_lengths();
        let n_boot = (self.bootstrap.max(1) as u64).max(n_len);
        let chunks = n_boot.div_ceil(CHUNK) as usize;
        let fs: Vec<Mutex<Vec<f32>>> = (0..chunks).map(|_| Mutex::new(Vec::new())).collect();
        (ctx.parallel)(chunks, &|c| {
            let mut st = self.new_state(scene);
            let mut r = 0u64;
            let lo = c as u64 * CHUNK;
            let out: Vec<f32> = (lo..(lo + CHUNK).min(n_boot))
                .map(|i| {
                    self.bootstrap_state(key, i, &mut st);
                    self.eval(scene, &mut st, &mut r);
                    st.f
                })
                .collect();
            rays.fetch_add(r, Ordering::Relaxed);
            *fs[c].lock().unwrap_or_else(|e| e.into_inner()) = out;
        });
        let fs: Vec<f32> = fs.into_iter().flat_map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner())).collect();
        // Per length: its samples' running sums (for picking starts) and mean.
        let mut cdfs: Vec<Vec<(f64, u64)>> = vec![Vec::new(); n_len as usize];
        for (i, &f) in fs.iter().enumerate() {
            let cdf = &mut cdfs[i % n_len as usize];
            let acc = cdf.last().map_or(0.0, |&(a, _)| a) + f as f64;
            cdf.push((acc, i as u64));
        }
        let sums: Vec<f64> = cdfs.iter().map(|c| c.last().map_or(0.0, |&(a, _)| a)).collect();
        let bs: Vec<f64> = sums.iter().zip(&cdfs).map(|(s, c)| s / c.len().max(1) as f64).collect();
        if !(bs.iter().sum::<f64>() > 0.0) {
            return None;
        }
        let mut counts = apportion(self.chains.max(1) as u64, &shares(&bs));
        for (c, &b) in counts.iter_mut().zip(&bs) {
            *c = if b > 0.0 { (*c).max(1) } else { 0 };
        }
        let mut groups = Vec::new();
        let mut chains = Vec::new();
        for ((cdf, &f_sum), &count) in cdfs.iter().zip(&sums).zip(&counts) {
            let first = chains.len();
            for _ in 0..count {
                let k = chains.len() as u64;
                let mut rng = Pcg32::new(hash_u64(key ^ 0xc4a1_5eed ^ hash_u64(k)), 11);
                let total = cdf.last().map_or(0.0, |&(a, _)| a);
                let pick = rng.next_f32() as f64 * total;
                let j = cdf.partition_point(|&(a, _)| a <= pick).min(cdf.len() - 1);
                let mut x = self.new_state(scene);
                self.bootstrap_state(key, cdf[j].1, &mut x);
                let mut r = 0u64;
                self.eval(scene, &mut x, &mut r);
                rays.fetch_add(r, Ordering::Relaxed);
                chains.push(Mutex::new(Chain { x, rng, large: (0.0, 0) }));
            }
            groups.push(Group { f_sum, f_count: cdf.len() as u64, chains: first..chains.len() });
        }
        let cam = &scene.camera;
        let lanes = (0..chains.len().min(LANES)).map(|_| Mutex::new(SplatImage::new(w, h, cam.filter))).collect();
        Some(Chains { width: w, height: h, groups, chains, lanes })
    }
}

impl Integrator for Mlt {
    /// A pass of `spp` runs `spp x mutations_per_pixel x pixels` steps, shared
    /// among the path lengths in proportion to sqrt(brightness). The first
    /// pass of a render (`first_sample` 0) bootstraps and starts the
    /// chains; later ones continue them.
    fn render_pass(&self, scene: &Scene, film: &mut Film, ctx: &PassContext) -> PassStats {
        let (w, h) = (film.width, film.height);
        let cam = &scene.camera;
        let steps = ((w as f64 * h as f64) * ctx.spp as f64 * self.mutations_per_pixel as f64).round().max(1.0) as u64;
        let rays = AtomicU64::new(0);
        let mut guard = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let stale = guard.as_ref().is_none_or(|c| c.width != w || c.height != h);
        if ctx.first_sample == 0 || stale {
            *guard = self.start(scene, ctx, w, h, &rays);
        }
        let mut stats = PassStats { samples: steps, ..Default::default() };
        let Some(chains) = guard.as_mut() else {
            // A black image: the steps count, nothing to deposit.
            let mut none = SplatImage::new(w, h, cam.filter);
            none.light_paths = steps;
            film.merge_splat_image(&none);
            stats.rays = rays.into_inner();
            return stats;
        };
        // Each chain's steps and the weight b_d N / N_d of its deposits.
        let bs: Vec<f64> = chains.groups.iter().map(Group::b).collect();
        let mut plan = vec![(0u64, 0.0f64); chains.chains.len()];
        for ((g, &b), &n_g) in chains.groups.iter().zip(&bs).zip(&apportion(steps, &shares(&bs))) {
            let c = g.chains.len() as u64;
            for (j, k) in g.chains.clone().enumerate() {
                let n = n_g / c + u64::from((j as u64) < n_g % c);
                plan[k] = (n, if n_g > 0 { b * steps as f64 / n_g as f64 } else { 0.0 });
            }
        }
        let n_lanes = chains.lanes.len();
        let (all, lanes) = (&chains.chains, &chains.lanes);
        (ctx.parallel)(n_lanes, &|lane| {
            let mut img = lanes[lane].lock().unwrap_or_else(|e| e.into_inner());
            img.clear();
            let mut r = 0u64;
            let mut y = self.new_state(scene);
            for k in (lane..all.len()).step_by(n_lanes) {
                let (n, b) = plan[k];
                let mut chain = all[k].lock().unwrap_or_else(|e| e.into_inner());
                let Chain { x, rng, large } = &mut *chain;
                *large = (0.0, 0);
                y.depth = x.depth;
                let mut done = 0u64;
                for step in 0..n {
                    if step % 1024 == 0 && ctx.cancel.load(Ordering::Relaxed) {
                        break;
                    }
                    let is_large = rng.next_f32() < self.large_step;
                    if is_large {
                        self.fresh(rng, &mut y);
                    } else {
                        y.values.clear();
                        y.values.extend(x.values.iter().map(|&v| {
                            let m = v + self.sigma * step_deviate(rng);
                            m - m.floor()
                        }));
                        y.seed = x.seed;
                    }
                    self.eval(scene, &mut y, &mut r);
                    if is_large {
                        large.0 += y.f as f64;
                        large.1 += 1;
                    }
                    let a = if x.f > 0.0 { (y.f / x.f).min(1.0) } else { 1.0 };
                    if x.f > 0.0 && a < 1.0 {
                        let wx = ((1.0 - a) as f64 * b / x.f as f64) as f32;
                        for &(p, l) in x.splats.entries() {
                            img.add(p, l * wx);
                        }
                    }
                    if y.f > 0.0 && a > 0.0 {
                        let wy = (a as f64 * b / y.f as f64) as f32;
                        for &(p, l) in y.splats.entries() {
                            img.add(p, l * wy);
                        }
                    }
                    if rng.next_f32() < a {
                        std::mem::swap(x, &mut y);
                    }
                    done += 1;
                }
                img.light_paths += done;
                (ctx.progress)(done);
            }
            rays.fetch_add(r, Ordering::Relaxed);
        });
        // The large steps refine each length's brightness for the next pass.
        for g in &mut chains.groups {
            for k in g.chains.clone() {
                let c = chains.chains[k].get_mut().unwrap_or_else(|e| e.into_inner());
                g.f_sum += c.large.0;
                g.f_count += c.large.1;
            }
        }
        let lanes: Vec<&SplatImage> =
            chains.lanes.iter_mut().map(|m| &*m.get_mut().unwrap_or_else(|e| e.into_inner())).collect();
        let taken: u64 = lanes.iter().map(|i| i.light_paths).sum();
        stats.cancelled = taken < steps;
        stats.rays = rays.into_inner();
        if stats.cancelled && self.multiplex {
            // Lengths stopped at different points: their shares would not
            // weigh as planned, so the pass adds nothing.
            stats.samples = 0;
            return stats;
        }
        for img in lanes {
            film.merge_splat_image(img);
        }
        stats.samples = taken;
        stats
    }
}

pub struct MltPlugin;

impl Plugin for MltPlugin {
    fn name(&self) -> &str {
        MLT_NAME
    }

    fn build(&self, r: &mut Registries) -> caustic_plugin::Result<()> {
        let params = vec![
            max_depth_param(),
            param(
                "mutations_per_pixel",
                ParamKind::Float,
                ParamValue::Float(1.0),
                "chain steps per pixel for each sample per pixel",
            )
            .range(0.01, 1e4),
            param(
                "large_step_probability",
                ParamKind::Float,
                ParamValue::Float(0.3),
                "probability of an independent new sample",
            )
            .range(0.0, 1.0),
            param("sigma", ParamKind::Float, ParamValue::Float(0.01), "standard deviation of a small step")
                .range(1e-5, 1.0),
            param(
                "bootstrap_samples",
                ParamKind::Int,
                ParamValue::Int(100_000),
                "samples estimating the brightness and the chains' starts",
            )
            .range(1.0, 1e9),
            param(
                "chains",
                ParamKind::Int,
                ParamValue::Int(256),
                "Markov chains (about: each path length with light gets at least one)",
            )
            .range(1.0, 1e5),
            param(
                "multiplex",
                ParamKind::Bool,
                ParamValue::Bool(true),
                "one strategy per state, chains per path length (false: whole BDPT samples)",
            ),
        ];
        let cases = vec![
            Case::new("defaults", Default::default()),
            Case::with(
                "mostly small steps",
                &[("large_step_probability", ParamValue::Float(0.05)), ("sigma", ParamValue::Float(0.05))],
            ),
            Case::with("whole samples", &[("multiplex", ParamValue::Bool(false))]),
        ];
        let entry = Entry::new(
            "primary-sample-space Metropolis light transport (Kelemen et al. 2002) over BDPT samples, multiplexed over strategies (Hachisuka et al. 2014)",
            params,
            |p, ctx: &IntegratorContext| {
                let max_depth = max_depth(p, ctx);
                let make = if p.bool("multiplex") { Mlt::new } else { Mlt::whole_samples };
                let mlt = make(
                    Bdpt { max_depth, ..Default::default() },
                    p.float("mutations_per_pixel") as f32,
                    p.float("large_step_probability") as f32,
                    p.float("sigma") as f32,
                    p.int("bootstrap_samples").max(1) as u32,
                    p.int("chains").max(1) as u32,
                );
                Ok(Box::new(mlt) as Box<dyn Integrator>)
            },
        )
        .with_cases(cases);
        r.integrators.register(MLT_NAME, entry)
    }
}
