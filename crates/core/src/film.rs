//! The film: per-pixel sums of radiance samples with a box filter (each
//! sample counts for the pixel it falls in, weight 1), as Mitsuba's `box`.
//!
//! **Sums are exact.** Each sample's value is rounded once (toward zero)
//! to a multiple of [`QUANTUM`] (2^-56) and summed as a 128-bit integer ([`Fixed`]), so a
//! pixel's sum does not depend on the order its samples were added in:
//! tiles merged in any order, sample ranges rendered apart (`--shard`,
//! `--resume`) and partial films added together ([`Film::add`]) give the
//! same sums bit for bit as one render of all the samples. The rounding
//! is less than 2^-56 per sample, far below what an f32 image resolves; a
//! sample's magnitude is clamped to [`MAX_SAMPLE`] (2^56), which leaves
//! room for 2^15 such samples in a pixel before the sum would wrap (sums
//! wrap rather than trap, so even then the result is order-independent).
//!
//! **Splats** (light tracing, BDPT's t = 1 strategies) are kept apart from
//! the per-pixel samples: a light path may add to any pixel, so its
//! contributions are not averaged over the pixel's own sample count but
//! over the light paths traced for the whole film. The image is
//! `sum / count + splat * (width * height) / light_paths`: a splat's
//! estimate is per light path, and a pass of `spp` samples per pixel that
//! traces one light path per sample adds `width * height * spp` paths (an
//! integrator that traces one only with probability p counts every chance
//! and divides its splats by p, as `bdpt` does).
//! Splats are collected per tile ([`Splats`]) and merged after the pass,
//! bands of rows in parallel; the sums are integers, whose order does not
//! matter, so the image is the same bit for bit on any thread count, and
//! a cancelled pass counts only the light paths of the tiles it finished.

use crate::camera::PixelFilter;
use crate::math::Rgb;
use std::ops::Range;
use std::sync::Mutex;

/// Bands of film rows [`Film::merge_splat_lists`] adds to in parallel
/// (each band's task adds the splats whose footprint reaches its rows,
/// to the rows it holds).
pub const SPLAT_BANDS: u32 = 8;

/// A sum of sample values in units of [`QUANTUM`].
pub type Fixed = i128;
/// An RGB sum of [`Fixed`] values.
pub type Fixed3 = [Fixed; 3];

/// log2 of the film's fixed-point unit.
pub const QUANTUM_BITS: i32 = 56;
/// The unit sums count in: 2^-56.
pub const QUANTUM: f64 = 1.0 / (1u64 << QUANTUM_BITS) as f64;
/// The largest sample magnitude the film adds; larger ones are clamped.
pub const MAX_SAMPLE: f64 = (1u64 << QUANTUM_BITS) as f64;

/// `v` in film units: a multiple of [`QUANTUM`], rounded toward zero
/// (exact for every |v| >= 2^-33, whose scaled value is a whole number),
/// clamped to +-[`MAX_SAMPLE`]. The scaled value is below 2^112, which an
/// i128 holds; the common case, |v| < 128, converts in one instruction.
#[inline]
pub fn to_fixed(v: f64) -> Fixed {
    const SCALE: f64 = (1u64 << QUANTUM_BITS) as f64;
    let x = v * SCALE;
    if x.abs() < 9.2e18 {
        x as i64 as Fixed
    } else {
        (v.clamp(-MAX_SAMPLE, MAX_SAMPLE) * SCALE) as Fixed
    }
}

/// A film sum as a float (the nearest f64).
#[inline]
pub fn from_fixed(s: Fixed) -> f64 {
    s as f64 * QUANTUM
}

#[inline]
fn add_rgb(d: &mut Fixed3, l: Rgb) {
    for (d, v) in d.iter_mut().zip(l.0) {
        *d = d.wrapping_add(to_fixed(v as f64));
    }
}

#[inline]
fn add_fixed(d: &mut Fixed3, s: &Fixed3) {
    for (d, s) in d.iter_mut().zip(s) {
        *d = d.wrapping_add(*s);
    }
}

#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    sum: Vec<Fixed3>,
    count: Vec<u32>,
    /// Sums of splats (empty until the first one).
    splat: Vec<Fixed3>,
    /// Light paths traced for the splats, over the whole film.
    light_paths: u64,
}

/// Contributions to any film position, made while rendering one tile (or
/// one Markov chain): raster positions ((0, 0) the top-left corner) and
/// values as they were added. Merged into the film, a contribution is
/// spread over the pixels the camera's filter gives it weight in, with the
/// weight the filter gives a camera sample there, so that splats and camera
/// samples estimate the same filtered image.
#[derive(Clone, Debug)]
pub struct Splats {
    width: u32,
    height: u32,
    filter: PixelFilter,
    list: Vec<([f32; 2], Rgb)>,
    /// Light paths (or chain steps) these splats came from.
    pub light_paths: u64,
}

impl Splats {
    pub fn new(width: u32, height: u32, filter: PixelFilter) -> Splats {
        Splats { width, height, filter, list: Vec::new(), light_paths: 0 }
    }

    /// Adds `l` (a light path's estimate, not yet divided by the number of
    /// paths) at raster position `raster`. Black, non-finite and off-film
    /// contributions are dropped.
    pub fn add(&mut self, raster: [f32; 2], l: Rgb) {
        if counts(self.width, self.height, raster, l) {
            self.list.push((raster, l));
        }
    }

    /// What was added, in order.
    pub fn entries(&self) -> &[([f32; 2], Rgb)] {
        &self.list
    }

    /// Forgets the contributions (and keeps their memory).
    pub fn clear(&mut self) {
        self.list.clear();
    }

    /// Multiplies every contribution by `k`.
    pub fn scale(&mut self, k: f32) {
        for (_, l) in &mut self.list {
            *l *= k;
        }
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty() && self.light_paths == 0
    }
}

/// Splats summed in place, for a source of far more of them than a list
/// should hold (a Markov chain): a film-sized sum, allocated at the first
/// one, spread by the filter as it is added.
#[derive(Clone, Debug)]
pub struct SplatImage {
    width: u32,
    height: u32,
    filter: PixelFilter,
    sum: Vec<Fixed3>,
    /// Light paths (or chain steps) these splats came from.
    pub light_paths: u64,
}

impl SplatImage {
    pub fn new(width: u32, height: u32, filter: PixelFilter) -> SplatImage {
        SplatImage { width, height, filter, sum: Vec::new(), light_paths: 0 }
    }

    /// Forgets the sums and the count (and keeps the memory).
    pub fn clear(&mut self) {
        self.sum.iter_mut().for_each(|v| *v = [0; 3]);
        self.light_paths = 0;
    }

    /// As [`Splats::add`].
    pub fn add(&mut self, raster: [f32; 2], l: Rgb) {
        if !counts(self.width, self.height, raster, l) {
            return;
        }
        if self.sum.is_empty() {
            self.sum = vec![[0; 3]; (self.width * self.height) as usize];
        }
        let sum = &mut self.sum;
        spread(self.filter, self.width, self.height, raster, 0..self.height, |i, wgt| {
            add_weighted(&mut sum[i], l, wgt)
        });
    }
}

/// A splat that adds something: on the film, finite and not black.
#[inline]
fn counts(width: u32, height: u32, raster: [f32; 2], l: Rgb) -> bool {
    let on_film = (0.0..width as f32).contains(&raster[0]) && (0.0..height as f32).contains(&raster[1]);
    on_film && l.is_finite() && !l.is_black()
}

/// `d += l * wgt`, the product in f32 (as a camera sample's value is).
#[inline]
fn add_weighted(d: &mut Fixed3, l: Rgb, wgt: f32) {
    add_rgb(d, Rgb(l.0.map(|v| v * wgt)));
}

/// The first and last pixel row (or column) `filter` may give a sample at
/// raster coordinate `y` weight in: pixel p sees the sample at offset y - p
/// from its corner. The box gives weight to p = floor(y) alone (y - p is
/// exact, in [0, 1)); the others are bounded by their radius about the
/// pixel's centre, p + 0.5.
#[inline]
fn footprint_rows(filter: PixelFilter, y: f32) -> (i64, i64) {
    if filter == PixelFilter::Box {
        let p = y.floor() as i64;
        return (p, p);
    }
    let r = filter.radius();
    ((y - 0.5 - r).floor() as i64, (y - 0.5 + r).floor() as i64 + 1)
}

/// Each pixel of film rows `rows` that `filter` gives a sample at `raster`
/// weight in, with that weight.
fn spread(
    filter: PixelFilter,
    width: u32,
    height: u32,
    raster: [f32; 2],
    rows: Range<u32>,
    mut f: impl FnMut(usize, f32),
) {
    let w = width as i64;
    let (row0, row1) = (rows.start as i64, rows.end.min(height) as i64);
    let (x0, x1) = footprint_rows(filter, raster[0]);
    let (y0, y1) = footprint_rows(filter, raster[1]);
    for py in y0.max(row0)..=y1.min(row1 - 1) {
        for px in x0.max(0)..=x1.min(w - 1) {
            let wgt = filter.density(raster[0] - px as f32, raster[1] - py as f32);
            if wgt > 0.0 {
                f((py * w + px) as usize, wgt);
            }
        }
    }
}

/// A rectangle of the film, rendered by one task and merged afterwards.
#[derive(Clone, Debug)]
pub struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub w: u32,
    pub h: u32,
    sum: Vec<Fixed3>,
    count: Vec<u32>,
}

impl Tile {
    pub fn new(x0: u32, y0: u32, w: u32, h: u32) -> Tile {
        let n = (w * h) as usize;
        Tile { x0, y0, w, h, sum: vec![[0; 3]; n], count: vec![0; n] }
    }

    /// Adds one finite sample to pixel (x, y) in film coordinates.
    #[inline]
    pub fn add_sample(&mut self, x: u32, y: u32, l: Rgb) {
        let i = ((y - self.y0) * self.w + (x - self.x0)) as usize;
        add_rgb(&mut self.sum[i], l);
        self.count[i] += 1;
    }
}

impl Film {
    pub fn new(width: u32, height: u32) -> Film {
        let n = (width * height) as usize;
        Film { width, height, sum: vec![[0; 3]; n], count: vec![0; n], splat: Vec::new(), light_paths: 0 }
    }

    /// Adds many tiles' splats, [`SPLAT_BANDS`] bands of film rows in
    /// parallel (`parallel(n, f)` calls `f(0..n)`, as
    /// [`PassContext::parallel`](crate::integrator::PassContext) does): the
    /// same sums as adding each splat in turn, since the sums are integers
    /// and their order does not matter. Done in turn on one thread while
    /// the others waited, the merge after a BDPT pass on cornell-box-cg21
    /// was 2.8% of the render's CPU time. Each splat is first listed under
    /// the bands its filter footprint reaches (one or two), so a band's
    /// task reads only its own: with every task reading every splat, the
    /// merge was 8% of a BDPT render of cornell-box-walls.
    pub fn merge_splat_lists(&mut self, lists: &[Splats], parallel: impl FnOnce(usize, &(dyn Fn(usize) + Sync))) {
        if lists.iter().all(|s| s.is_empty()) {
            return;
        }
        self.light_paths += lists.iter().map(|s| s.light_paths).sum::<u64>();
        self.splats_allocated();
        if lists.iter().all(|s| s.list.is_empty()) {
            return;
        }
        let width = self.width as usize;
        let band_rows = self.height.div_ceil(SPLAT_BANDS).max(1);
        let bands: Vec<Mutex<&mut [Fixed3]>> =
            self.splat.chunks_mut(width * band_rows as usize).map(Mutex::new).collect();
        // Each splat (with its list's index) under every band whose rows its
        // footprint reaches: a copy, so that each band's task reads its
        // splats in sequence.
        let mut per_band: Vec<Vec<(u32, [f32; 2], Rgb)>> = vec![Vec::new(); bands.len()];
        for (li, s) in lists.iter().enumerate() {
            let last = s.height.min(self.height) as i64 - 1;
            for &(raster, l) in &s.list {
                let (y0, y1) = footprint_rows(s.filter, raster[1]);
                let (y0, y1) = (y0.max(0), y1.min(last));
                if y0 > y1 {
                    continue;
                }
                for band in y0 / band_rows as i64..=y1 / band_rows as i64 {
                    per_band[band as usize].push((li as u32, raster, l));
                }
            }
        }
        parallel(bands.len(), &|b| {
            let mut band = bands[b].lock().unwrap_or_else(|e| e.into_inner());
            let row0 = b as u32 * band_rows;
            let rows = row0..row0 + (band.len() / width) as u32;
            let first = row0 as usize * width;
            for &(li, raster, l) in &per_band[b] {
                let s = &lists[li as usize];
                spread(s.filter, s.width, s.height, raster, rows.clone(), |i, wgt| {
                    add_weighted(&mut band[i - first], l, wgt)
                });
            }
        });
    }

    /// Adds a chain's summed splats.
    pub fn merge_splat_image(&mut self, s: &SplatImage) {
        if !s.sum.is_empty() {
            self.splats_allocated();
        }
        for (d, v) in self.splat.iter_mut().zip(&s.sum) {
            add_fixed(d, v);
        }
        self.light_paths += s.light_paths;
    }

    fn splats_allocated(&mut self) {
        if self.splat.is_empty() {
            self.splat = vec![[0; 3]; (self.width * self.height) as usize];
        }
    }

    /// Light paths traced for splats so far.
    pub fn light_paths(&self) -> u64 {
        self.light_paths
    }

    /// Square tiles of `size` pixels covering the film, in scanline order.
    pub fn tiles(&self, size: u32) -> Vec<Tile> {
        let mut v = Vec::new();
        for y0 in (0..self.height).step_by(size as usize) {
            for x0 in (0..self.width).step_by(size as usize) {
                v.push(Tile::new(x0, y0, size.min(self.width - x0), size.min(self.height - y0)));
            }
        }
        v
    }

    pub fn merge(&mut self, t: &Tile) {
        for y in 0..t.h {
            for x in 0..t.w {
                let ti = (y * t.w + x) as usize;
                let fi = ((t.y0 + y) * self.width + t.x0 + x) as usize;
                add_fixed(&mut self.sum[fi], &t.sum[ti]);
                self.count[fi] += t.count[ti];
            }
        }
    }

    /// Adds one sample directly (for integrators that splat).
    pub fn add_sample(&mut self, x: u32, y: u32, l: Rgb) {
        let i = (y * self.width + x) as usize;
        add_rgb(&mut self.sum[i], l);
        self.count[i] += 1;
    }

    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        let i = (y * self.width + x) as usize;
        let n = self.count[i].max(1) as f64;
        let mut v = self.sum[i].map(|s| from_fixed(s) / n);
        if self.light_paths > 0 && !self.splat.is_empty() {
            let scale = (self.width as f64 * self.height as f64) / self.light_paths as f64;
            for (v, s) in v.iter_mut().zip(self.splat[i]) {
                *v += from_fixed(s) * scale;
            }
        }
        Rgb(v.map(|c| c as f32))
    }

    /// The mean image, row by row from the top.
    pub fn image(&self) -> Vec<Rgb> {
        (0..self.height).flat_map(|y| (0..self.width).map(move |x| (x, y))).map(|(x, y)| self.pixel(x, y)).collect()
    }

    /// Each pixel's sum of samples, row by row from the top.
    pub fn sums(&self) -> &[Fixed3] {
        &self.sum
    }

    /// Each pixel's number of samples.
    pub fn counts(&self) -> &[u32] {
        &self.count
    }

    /// Each pixel's sum of splats; empty if nothing splatted.
    pub fn splat_sums(&self) -> &[Fixed3] {
        &self.splat
    }

    /// A film from what [`Film::sums`], [`Film::counts`], [`Film::splat_sums`]
    /// and [`Film::light_paths`] gave (a partial render read back); `None`
    /// if a part is not `width * height` long (the splats may be empty).
    pub fn from_parts(
        width: u32,
        height: u32,
        sum: Vec<Fixed3>,
        count: Vec<u32>,
        splat: Vec<Fixed3>,
        light_paths: u64,
    ) -> Option<Film> {
        let n = width as usize * height as usize;
        (sum.len() == n && count.len() == n && (splat.is_empty() || splat.len() == n)).then_some(Film {
            width,
            height,
            sum,
            count,
            splat,
            light_paths,
        })
    }

    /// Adds another film of the same size: its samples, splats and light
    /// paths, exactly (the sums are integers), so films of disjoint sample
    /// sets add up to the film of their union in any order.
    pub fn add(&mut self, o: &Film) {
        assert_eq!((self.width, self.height), (o.width, o.height), "films of different sizes");
        for (d, s) in self.sum.iter_mut().zip(&o.sum) {
            add_fixed(d, s);
        }
        for (d, c) in self.count.iter_mut().zip(&o.count) {
            *d += c;
        }
        if !o.splat.is_empty() {
            self.splats_allocated();
            for (d, s) in self.splat.iter_mut().zip(&o.splat) {
                add_fixed(d, s);
            }
        }
        self.light_paths += o.light_paths;
    }

    pub fn clear(&mut self) {
        self.sum.iter_mut().for_each(|s| *s = [0; 3]);
        self.count.iter_mut().for_each(|c| *c = 0);
        self.splat = Vec::new();
        self.light_paths = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Splats merged in parallel bands, the tasks run in any order, sum to
    /// what adding them one by one over the whole film gives, bit for bit;
    /// a film whose height is not a multiple of the band count and splats
    /// on the bands' edges included.
    #[test]
    fn banded_splat_merge_equals_adding_in_turn() {
        for filter in [PixelFilter::Gaussian { stddev: 0.5 }, PixelFilter::Tent { radius: 1.5 }, PixelFilter::Box] {
            let (w, h) = (37, 29);
            let mut lists = [Splats::new(w, h, filter), Splats::new(w, h, filter), Splats::new(w, h, filter)];
            let mut whole = SplatImage::new(w, h, filter);
            let mut state = 12345u64;
            let mut next = || {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (state >> 40) as f32 / (1u64 << 24) as f32
            };
            for k in 0..600 {
                let y = if k % 5 == 0 { (k % 8) as f32 * 4.0 } else { next() * h as f32 };
                let raster = [next() * w as f32, y];
                let l = Rgb::new(next(), next() * 3.0, next() * 1e-3);
                lists[k % 3].add(raster, l);
                whole.add(raster, l);
            }
            for (i, s) in lists.iter_mut().enumerate() {
                s.light_paths = 10 + i as u64;
            }
            let mut film = Film::new(w, h);
            film.merge_splat_lists(&lists, |n, f| (0..n).rev().for_each(f));
            assert_eq!(film.splat_sums(), &whole.sum[..], "{filter:?}");
            assert_eq!(film.light_paths(), 33);
        }
    }
}
