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
/// Most pixels read (that 32768 x 16384 map).
pub const MAX_IMAGE_PIXELS: u64 = 1 << 29;
/// Most pixels per byte of file: no codec we read packs more (deflate's
/// ratio is at most 1032:1 and a pixel is at least a byte; a constant JPEG
/// block takes a few bits for 64 pixels), so a header that claims more
/// describes data the file cannot hold, and decoders allocate by the header.
pub const MAX_PIXELS_PER_BYTE: u64 = 4096;
/// A floor for tiny files (a 256 x 256 image in any file).
const PIXELS_ALWAYS_ALLOWED: u64 = 1 << 16;
/// EXR layers and channels per layer read.
const MAX_EXR_PARTS: usize = 64;

/// Whether `w x h` pixels may be decoded from a file of `file_len` bytes.
pub(crate) fn check_pixel_count(path: &Path, w: u64, h: u64, file_len: u64) -> Result<()> {
    let px = w.saturating_mul(h);
    let fits = (file_len.saturating_mul(MAX_PIXELS_PER_BYTE)).max(PIXELS_ALWAYS_ALLOWED);
    if w > MAX_IMAGE_SIDE as u64 || h > MAX_IMAGE_SIDE as u64 || px > MAX_IMAGE_PIXELS {
        return Err(Error::image(
            path,
            format!("the header says {w} x {h} pixels: at most {MAX_IMAGE_SIDE} on a side and {MAX_IMAGE_PIXELS} in all are read"),
        ));
    }
    if px > fits {
        return Err(Error::image(
            path,
            format!("the header says {w} x {h} pixels, more than a file of {file_len} bytes can hold"),
        ));
    }
    Ok(())
}

/// An OpenEXR file's headers, checked before a decoder allocates by them:
/// each layer's size, tiles no larger than their layer (or 256 x 256), a
/// chunk count whose offset table (8 bytes a chunk) fits in the file, and
/// at most 64 layers of at most 64 channels.
pub(crate) fn check_exr_header(path: &Path) -> Result<()> {
    use exr::meta::{BlockDescription, MetaData};
    let file_len = std::fs::metadata(path).map_err(|e| Error::io(path, e))?.len();
    let meta = MetaData::read_from_file(path, false).map_err(|e| Error::image(path, e.to_string()))?;
    if meta.headers.len() > MAX_EXR_PARTS {
        return Err(Error::image(path, format!("{} layers: at most {MAX_EXR_PARTS} are read", meta.headers.len())));
    }
    for h in meta.headers.iter() {
        let (w, hh) = (h.layer_size.0 as u64, h.layer_size.1 as u64);
        check_pixel_count(path, w, hh, file_len)?;
        if h.channels.list.len() > MAX_EXR_PARTS {
            return Err(Error::image(
                path,
                format!("{} channels: at most {MAX_EXR_PARTS} are read", h.channels.list.len()),
            ));
        }
        if (h.chunk_count as u64).saturating_mul(8) > file_len {
            return Err(Error::image(
                path,
                format!("{} chunks, more than a file of {file_len} bytes can index", h.chunk_count),
            ));
        }
        if let BlockDescription::Tiles(t) = h.blocks {
            let (tw, th) = (t.tile_size.0 as u64, t.tile_size.1 as u64);
            if tw.saturating_mul(th) > (w * hh).max(PIXELS_ALWAYS_ALLOWED) {
                return Err(Error::image(path, format!("tiles of {tw} x {th} pixels in a layer of {w} x {hh}")));
            }
        }
    }
    Ok(())
}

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
    let file_len = std::fs::metadata(path).map_err(|e| Error::io(path, e))?.len();
    check_pixel_count(path, w as u64, h as u64, file_len)?;
    if open()?.format() == Some(::image::ImageFormat::OpenExr) {
        check_exr_header(path)?;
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
    let path = path.to_path_buf();
    Ok(match img {
        ::image::DynamicImage::ImageRgb32F(buf) => {
            ImageTexture::from_texels(w, h, buf.pixels().map(|p| Rgb(p.0)).collect(), path)
        }
        ::image::DynamicImage::ImageRgba32F(buf) => {
            ImageTexture::from_texels(w, h, buf.pixels().map(|p| Rgb([p.0[0], p.0[1], p.0[2]])).collect(), path)
        }
        other => {
            let raw: [f32; 256] = std::array::from_fn(|i| i as f32 / 255.0);
            let lut = if encoding == Encoding::Raw { raw } else { srgb_lut() };
            ImageTexture::from_codes(w, h, other.to_rgb8().pixels().map(|p| p.0).collect(), lut, path)
        }
    })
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image_io::{read_exr, write_exr, RgbImage};

    /// An EXR of ours whose header is then made to claim `width` pixels
    /// across (the data window's xMax patched; the pixels stay 4 x 3).
    fn exr_claiming(dir: &Path, width: i32) -> PathBuf {
        let path = dir.join(format!("claims-{width}.exr"));
        let img = RgbImage { width: 4, height: 3, pixels: vec![Rgb::splat(0.5); 12] };
        write_exr(&path, &img, "").unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        let key = b"dataWindow\0box2i\0";
        let at = bytes.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
        // box2i: xMin, yMin, xMax, yMax.
        bytes[at + 8..at + 12].copy_from_slice(&(width - 1).to_le_bytes());
        std::fs::write(&path, bytes).unwrap();
        path
    }

    #[test]
    fn headers_that_claim_more_pixels_than_the_file_holds_are_errors_before_decoding() {
        let dir = std::env::temp_dir().join(format!("caustic-images-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // A file of a few hundred bytes claiming 536 million pixels: the
        // decoders would allocate gigabytes by the header (a fuzzed reference
        // render aborted on 48 GB before this check).
        for width in [536_871_712, 40_000] {
            let path = exr_claiming(&dir, width);
            let t = std::time::Instant::now();
            let a = load_image(&path, Encoding::Raw).map(|_| ()).unwrap_err().to_string();
            let b = read_exr(&path).map(|_| ()).unwrap_err().to_string();
            assert!(a.contains("pixels") && b.contains("pixels"), "{a}\n{b}");
            assert!(t.elapsed().as_secs_f64() < 0.5);
        }
        // More pixels than the bytes can hold, within the side limit.
        let p = Path::new("x.png");
        assert!(check_pixel_count(p, 20_000, 20_000, 1000)
            .unwrap_err()
            .to_string()
            .contains("more than a file of 1000 bytes"));
        assert!(check_pixel_count(p, 20_000, 20_000, 1 << 20).is_ok());
        assert!(check_pixel_count(p, 256, 256, 10).is_ok());
        // The same file unpatched reads.
        let ok = exr_claiming(&dir, 4);
        assert_eq!(load_image(&ok, Encoding::Raw).unwrap().width, 4);
        assert_eq!(read_exr(&ok).unwrap().pixels.len(), 12);
        // Tiles far larger than their layer (the fuzzed file kept in tests/fuzz).
        let tiles = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fuzz/image-1-giant-tile.exr");
        let e = check_exr_header(&tiles).unwrap_err().to_string();
        assert!(e.contains("tiles of"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
