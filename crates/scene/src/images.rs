//! Image textures from files: decoding (8-bit files are sRGB-decoded to
//! linear RGB, EXR is linear already) and the cache that loads each file
//! once and keeps it across scene builds until the file changes.

use crate::stamp::Stamp;
use caustic_core::error::{Error, Result};
use caustic_core::math::Rgb;
use caustic_core::texture::{srgb_lut, Encoding, ImageLoader, ImageTexture};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Largest image side read (a 32768 x 16384 environment map is fine).
pub const MAX_IMAGE_SIDE: u32 = 32768;
/// Largest decoding buffer (the decoder's own allocation limit).
pub const MAX_IMAGE_BYTES: u64 = 8 << 30;

/// Decodes an image file: 8-bit formats sRGB-decoded (or with
/// [`Encoding::Raw`] divided by 255), float formats (EXR) as they are.
pub fn load_image(path: &Path, encoding: Encoding) -> Result<ImageTexture> {
    let bad = |e: ::image::ImageError| Error::image(path, e.to_string());
    let open = || {
        ::image::ImageReader::open(path)
            .map_err(|e| Error::io(path, e))?
            .with_guessed_format()
            .map_err(|e| Error::io(path, e))
    };
    // The header's size is checked before anything is allocated: a file
    // that claims 100000 x 100000 pixels is an error, not 40 GB.
    let (w, h) = open()?.into_dimensions().map_err(bad)?;
    if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(Error::image(
            path,
            format!("the header says {w} x {h} pixels: at most {MAX_IMAGE_SIDE} on a side are read"),
        ));
    }
    let mut reader = open()?;
    let mut limits = ::image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(MAX_IMAGE_BYTES);
    reader.limits(limits);
    let img = reader.decode().map_err(bad)?;
    let (w, h) = (img.width(), img.height());
    if w == 0 || h == 0 {
        return Err(Error::image(path, "image has no pixels"));
    }
    let texels = match img {
        ::image::DynamicImage::ImageRgb32F(buf) => buf.pixels().map(|p| Rgb(p.0)).collect(),
        ::image::DynamicImage::ImageRgba32F(buf) => buf.pixels().map(|p| Rgb([p.0[0], p.0[1], p.0[2]])).collect(),
        other => {
            let raw: [f32; 256] = std::array::from_fn(|i| i as f32 / 255.0);
            let lut = if encoding == Encoding::Raw { raw } else { srgb_lut() };
            let rgb = other.to_rgb8();
            rgb.pixels().map(|p| Rgb([lut[p.0[0] as usize], lut[p.0[1] as usize], lut[p.0[2] as usize]])).collect()
        }
    };
    Ok(ImageTexture::from_texels(w, h, texels, path.to_path_buf()))
}

/// Loads each texture file once, however many materials name it, and keeps
/// it across scene builds (hot reload) until the file changes. Clones share
/// the cache.
#[derive(Clone, Default)]
pub struct TextureCache {
    inner: Arc<Mutex<CacheInner>>,
}

#[derive(Default)]
struct CacheInner {
    map: HashMap<(PathBuf, Encoding), (Option<Stamp>, Arc<ImageTexture>)>,
    /// Files looked up since the last `take_used`, with their stamps.
    used: Vec<(PathBuf, Option<Stamp>)>,
    loads: usize,
}

impl TextureCache {
    pub fn get(&self, path: &Path, encoding: Encoding) -> Result<Arc<ImageTexture>> {
        let key = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        let now = Stamp::of(&key);
        {
            let mut c = self.inner.lock().unwrap();
            c.used.push((key.clone(), now));
            if let Some((stamp, t)) = c.map.get(&(key.clone(), encoding)) {
                if Stamp::still(stamp, &key) {
                    return Ok(t.clone());
                }
            }
        }
        let t = Arc::new(load_image(path, encoding)?);
        let mut c = self.inner.lock().unwrap();
        c.loads += 1;
        c.map.insert((key, encoding), (now, t.clone()));
        Ok(t)
    }

    /// The files looked up since the last call, with their stamps then.
    pub fn take_used(&self) -> Vec<(PathBuf, Option<Stamp>)> {
        std::mem::take(&mut self.inner.lock().unwrap().used)
    }

    /// Images read from disk so far.
    pub fn loads(&self) -> usize {
        self.inner.lock().unwrap().loads
    }
}

impl ImageLoader for TextureCache {
    fn load(&self, path: &Path, encoding: Encoding) -> Result<Arc<ImageTexture>> {
        self.get(path, encoding)
    }
}
