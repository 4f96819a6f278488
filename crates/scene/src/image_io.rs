//! Writing and reading images: linear HDR EXR, tone-mapped sRGB PNG, PFM.
//! Every write goes to a temporary file in the destination's folder and is
//! renamed over the destination, so a reader never sees half a file.

use caustic_core::error::{Error, Result};
use caustic_core::math::Rgb;
use std::path::{Path, PathBuf};

/// A linear RGB image, rows from the top.
#[derive(Clone, Debug)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Rgb>,
}

impl RgbImage {
    pub fn get(&self, x: u32, y: u32) -> Rgb {
        self.pixels[(y * self.width + x) as usize]
    }
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Runs `write` on a temporary path, then renames it to `path`.
pub fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let tmp = temp_path(path);
    let r = write(&tmp).and_then(|_| std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e)));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

/// What an output EXR records in its `comments` attribute.
pub struct RenderRecord<'a> {
    pub spp: u32,
    pub target_spp: u32,
    pub interrupted: bool,
    pub seed: u64,
    /// The integrator's name and parameters as written.
    pub integrator: &'a str,
    /// The sampler and light sampler ([`caustic_core::scene::Scene::sampling`]); empty where
    /// `integrator` says it already (a merge's settings line).
    pub sampling: &'a str,
}

impl RenderRecord<'_> {
    /// The EXR's `comments` text.
    pub fn comment(&self) -> String {
        format!(
            "caustic {}: {} spp{} of {} requested, seed {}, integrator {}{}{}",
            env!("CARGO_PKG_VERSION"),
            self.spp,
            if self.interrupted { " (interrupted)" } else { "" },
            self.target_spp,
            self.seed,
            self.integrator,
            if self.sampling.is_empty() { "" } else { ", " },
            self.sampling
        )
    }
}

/// Linear float EXR. `comment` goes into the header's `comments` attribute
/// (spp reached, renderer).
pub fn write_exr(path: &Path, img: &RgbImage, comment: &str) -> Result<()> {
    use exr::prelude::*;
    write_atomic(path, |tmp| {
        let w = img.width as usize;
        let channels = SpecificChannels::rgb(|p: Vec2<usize>| {
            let c = img.pixels[p.1 * w + p.0];
            (c.0[0], c.0[1], c.0[2])
        });
        let mut attrs = LayerAttributes::named("");
        attrs.comments = Some(Text::from(comment));
        attrs.software_name = Some(Text::from("caustic"));
        let layer = Layer::new((img.width as usize, img.height as usize), attrs, Encoding::SMALL_LOSSLESS, channels);
        Image::from_layer(layer).write().to_file(tmp).map_err(|e| caustic_core::Error::image(path, e.to_string()))
    })
}

pub fn read_exr(path: &Path) -> Result<RgbImage> {
    use exr::prelude::*;
    crate::images::check_exr_header(path)?;
    let img = read_first_rgba_layer_from_file(
        path,
        |res, _| (res.width(), res.height(), vec![Rgb::BLACK; res.width() * res.height()]),
        |(w, _, px), p, (r, g, b, _a): (f32, f32, f32, f32)| px[p.1 * *w + p.0] = Rgb([r, g, b]),
    )
    .map_err(|e| caustic_core::Error::image(path, e.to_string()))?;
    let (w, h, pixels) = img.layer_data.channel_data.pixels;
    Ok(RgbImage { width: w as u32, height: h as u32, pixels })
}

/// Display transform: exposure in stops, clamp to [0, 1], sRGB encode.
pub fn to_srgb8(img: &RgbImage, exposure: f32) -> Vec<u8> {
    let k = 2f32.powf(exposure);
    img.pixels.iter().flat_map(|c| c.0.map(|v| (linear_to_srgb((v * k).clamp(0.0, 1.0)) * 255.0 + 0.5) as u8)).collect()
}

pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

pub fn write_png(path: &Path, img: &RgbImage, exposure: f32) -> Result<()> {
    let bytes = to_srgb8(img, exposure);
    write_atomic(path, |tmp| {
        image::save_buffer_with_format(
            tmp,
            &bytes,
            img.width,
            img.height,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| caustic_core::Error::image(path, e.to_string()))
    })
}

/// Reads EXR, PFM, or an 8-bit image (sRGB-decoded to linear).
pub fn read_image(path: &Path) -> Result<RgbImage> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("exr") => read_exr(path),
        Some("pfm") => read_pfm(path),
        _ => {
            let t = crate::images::load_image(path, caustic_core::texture::Encoding::Srgb)?;
            let pixels = (0..t.height)
                .flat_map(|y| (0..t.width).map(move |x| (x, y)))
                .map(|(x, y)| {
                    t.lookup(caustic_core::math::Vec2::new(
                        (x as f32 + 0.5) / t.width as f32,
                        1.0 - (y as f32 + 0.5) / t.height as f32,
                    ))
                })
                .collect();
            Ok(RgbImage { width: t.width, height: t.height, pixels })
        }
    }
}

/// Portable float map (PF, colour); rows are stored bottom to top.
pub fn read_pfm(path: &Path) -> Result<RgbImage> {
    let bad = |m: &str| Error::image(path, format!("not a colour PFM: {m}"));
    let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 && pos < data.len() {
        while pos < data.len() && data[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < data.len() && !data[pos].is_ascii_whitespace() {
            pos += 1;
        }
        fields.push(String::from_utf8_lossy(&data[start..pos]).into_owned());
    }
    pos += 1;
    if fields.len() < 4 || fields[0] != "PF" {
        return Err(bad("expected the header 'PF width height scale'"));
    }
    let w: u32 = fields[1].parse().map_err(|_| bad("bad width"))?;
    let h: u32 = fields[2].parse().map_err(|_| bad("bad height"))?;
    let scale: f32 = fields[3].parse().map_err(|_| bad("bad scale"))?;
    let n = (w * h * 3) as usize;
    let body = data.get(pos..pos + n * 4).ok_or_else(|| bad("file is shorter than its header says"))?;
    let rd = |b: &[u8]| {
        if scale < 0.0 {
            f32::from_le_bytes([b[0], b[1], b[2], b[3]])
        } else {
            f32::from_be_bytes([b[0], b[1], b[2], b[3]])
        }
    };
    let mut pixels = vec![Rgb::BLACK; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let i = ((y * w + x) * 3) as usize * 4;
            let c = Rgb([rd(&body[i..]), rd(&body[i + 4..]), rd(&body[i + 8..])]);
            pixels[((h - 1 - y) * w + x) as usize] = c;
        }
    }
    Ok(RgbImage { width: w, height: h, pixels })
}

pub fn write_pfm(path: &Path, img: &RgbImage) -> Result<()> {
    write_atomic(path, |tmp| {
        let mut out = format!("PF\n{} {}\n-1.0\n", img.width, img.height).into_bytes();
        for y in (0..img.height).rev() {
            for x in 0..img.width {
                for c in img.get(x, y).0 {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
        std::fs::write(tmp, out).map_err(|e| Error::io(tmp, e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_and_pfm_round_trip() {
        let dir = std::env::temp_dir().join(format!("caustic-io-{}", std::process::id()));
        let img = RgbImage { width: 3, height: 2, pixels: (0..6).map(|i| Rgb::new(i as f32, 0.5, 1e3)).collect() };
        write_exr(&dir.join("a.exr"), &img, "spp=1").unwrap();
        let back = read_exr(&dir.join("a.exr")).unwrap();
        assert_eq!((back.width, back.height), (3, 2));
        assert_eq!(back.pixels, img.pixels);
        write_pfm(&dir.join("a.pfm"), &img).unwrap();
        assert_eq!(read_pfm(&dir.join("a.pfm")).unwrap().pixels, img.pixels);
        // No temporary files left behind.
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(left.is_empty());
    }

    #[test]
    fn srgb_encoding_matches_the_standard() {
        assert!((linear_to_srgb(0.214_041) - 0.5).abs() < 1e-5);
        let img = RgbImage { width: 1, height: 1, pixels: vec![Rgb::new(0.0, 0.25, 4.0)] };
        let b = to_srgb8(&img, 1.0);
        assert_eq!(b, vec![0, 188, 255]);
    }
}
