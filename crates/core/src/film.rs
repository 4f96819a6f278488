//! The film: per-pixel sums of radiance samples with a box filter (each
//! sample counts for the pixel it falls in, weight 1), as Mitsuba's `box`.
//! Sums are f64 so that long renders do not lose small contributions.

use crate::math::Rgb;

#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    sum: Vec<[f64; 3]>,
    count: Vec<u32>,
}

/// A rectangle of the film, rendered by one task and merged afterwards.
#[derive(Clone, Debug)]
pub struct Tile {
    pub x0: u32,
    pub y0: u32,
    pub w: u32,
    pub h: u32,
    sum: Vec<[f64; 3]>,
    count: Vec<u32>,
}

impl Tile {
    pub fn new(x0: u32, y0: u32, w: u32, h: u32) -> Tile {
        let n = (w * h) as usize;
        Tile { x0, y0, w, h, sum: vec![[0.0; 3]; n], count: vec![0; n] }
    }

    /// Adds one finite sample to pixel (x, y) in film coordinates.
    #[inline]
    pub fn add_sample(&mut self, x: u32, y: u32, l: Rgb) {
        let i = ((y - self.y0) * self.w + (x - self.x0)) as usize;
        let s = &mut self.sum[i];
        s[0] += l.0[0] as f64;
        s[1] += l.0[1] as f64;
        s[2] += l.0[2] as f64;
        self.count[i] += 1;
    }
}

impl Film {
    pub fn new(width: u32, height: u32) -> Film {
        let n = (width * height) as usize;
        Film { width, height, sum: vec![[0.0; 3]; n], count: vec![0; n] }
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
                let (s, d) = (&t.sum[ti], &mut self.sum[fi]);
                d[0] += s[0];
                d[1] += s[1];
                d[2] += s[2];
                self.count[fi] += t.count[ti];
            }
        }
    }

    /// Adds one sample directly (for integrators that splat).
    pub fn add_sample(&mut self, x: u32, y: u32, l: Rgb) {
        let i = (y * self.width + x) as usize;
        for c in 0..3 {
            self.sum[i][c] += l.0[c] as f64;
        }
        self.count[i] += 1;
    }

    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        let i = (y * self.width + x) as usize;
        let n = self.count[i].max(1) as f64;
        let s = self.sum[i];
        Rgb([(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32])
    }

    /// The mean image, row by row from the top.
    pub fn image(&self) -> Vec<Rgb> {
        (0..self.height).flat_map(|y| (0..self.width).map(move |x| (x, y))).map(|(x, y)| self.pixel(x, y)).collect()
    }

    pub fn clear(&mut self) {
        self.sum.iter_mut().for_each(|s| *s = [0.0; 3]);
        self.count.iter_mut().for_each(|c| *c = 0);
    }
}
