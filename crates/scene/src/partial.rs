//! Partial renders: a film's exact sums in an EXR, so that renders of
//! disjoint sample ranges (shards on other machines, a checkpoint and what
//! came after it) add up to the render of all of them bit for bit.
//!
//! A partial is a scan-line EXR (ZIP) with, per pixel:
//!
//! | channels | type | what |
//! |---|---|---|
//! | `R`, `G`, `B` | f32 | the partial's mean image (a preview: any EXR viewer shows it) |
//! | `caustic.count` | u32 | samples the pixel got |
//! | `caustic.sum.{R,G,B}.{0..3}` | u32 | the pixel's sum of samples, a 128-bit integer in units of 2^-56 ([`caustic_core::film`]), four 32-bit words from the least significant |
//! | `caustic.splat.{R,G,B}.{0..3}` | u32 | the same for splats (only when something splatted) |
//!
//! and in the header, as text attributes ([`PartialHeader`]): the format
//! version, the scene's hash, the settings, the shard, its sample range,
//! the samples every pixel finished, why it stopped, the light paths of
//! its splats and the caustic version that made it.

use caustic_core::error::{Error, ErrorKind, Result};
use caustic_core::film::{Film, Fixed, Fixed3};
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The layout this module writes (`caustic.partial`).
pub const FORMAT: &str = "1";

/// Why a partial's render stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// Every sample of its range: complete.
    Done,
    /// Its time limit (`--max-time`): as complete as it was asked to be.
    MaxTime,
    /// Interrupted, or a checkpoint of a render still running.
    Interrupted,
}

impl Stop {
    pub fn name(self) -> &'static str {
        match self {
            Stop::Done => "done",
            Stop::MaxTime => "max-time",
            Stop::Interrupted => "interrupted",
        }
    }

    fn parse(s: &str) -> Option<Stop> {
        [Stop::Done, Stop::MaxTime, Stop::Interrupted].into_iter().find(|k| k.name() == s)
    }
}

/// What a partial says about itself.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartialHeader {
    /// [`scene_hash`] of the scene file and every file it loaded.
    pub scene_hash: String,
    /// Everything else that decides the samples: integrator and its
    /// parameters, spp, seed, size, sampler, light sampler, path length.
    pub settings: String,
    /// Shard `index` of `count`.
    pub shard: (u32, u32),
    /// Samples per pixel of the whole render (all shards).
    pub spp: u32,
    /// The render's seed (in `settings` too).
    pub seed: u64,
    /// The shard's sample indices (of every pixel): [`shard_samples`].
    pub samples: Range<u32>,
    /// Every pixel has samples `samples.start..next` (an interrupted pass
    /// may have given some pixels one pass more; their counts say so).
    pub next: u32,
    pub stop: Stop,
    /// The caustic version that rendered it.
    pub version: String,
}

/// A partial render: its header and its film.
#[derive(Clone, Debug)]
pub struct Partial {
    pub header: PartialHeader,
    pub film: Film,
}

const COUNT: &str = "caustic.count";
const RGB: [&str; 3] = ["R", "G", "B"];

fn word_channel(kind: &str, c: usize, w: usize) -> String {
    format!("caustic.{kind}.{}.{w}", RGB[c])
}

fn bad(path: &Path, what: impl Into<String>) -> Error {
    Error::new(ErrorKind::Invalid, format!("not a caustic partial render: {}", what.into()))
        .or_at(caustic_core::error::Location::file(path))
}

/// Writes `p` to `path` atomically (a temporary file renamed over it).
pub fn write_partial(path: &Path, p: &Partial) -> Result<()> {
    use exr::prelude::{
        AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Image, Layer, LayerAttributes, Text,
        WritableImage,
    };
    let film = &p.film;
    let (w, h) = (film.width as usize, film.height as usize);
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    let mean = film.image();
    for (c, name) in RGB.iter().enumerate() {
        channels.push(AnyChannel::new(*name, FlatSamples::F32(mean.iter().map(|v| v.0[c]).collect())));
    }
    channels.push(AnyChannel::new(COUNT, FlatSamples::U32(film.counts().to_vec())));
    let mut words = |kind: &str, sums: &[Fixed3]| {
        for c in 0..3 {
            for wd in 0..4 {
                let v = sums.iter().map(|s| ((s[c] as u128) >> (32 * wd)) as u32).collect();
                channels.push(AnyChannel::new(word_channel(kind, c, wd).as_str(), FlatSamples::U32(v)));
            }
        }
    };
    words("sum", film.sums());
    if !film.splat_sums().is_empty() {
        words("splat", film.splat_sums());
    }
    let mut attrs = LayerAttributes::named("");
    attrs.software_name = Some(Text::from("caustic"));
    let hd = &p.header;
    let text = |s: &str| AttributeValue::Text(Text::from_bytes_unchecked(s.as_bytes().into()));
    for (k, v) in [
        ("caustic.partial", FORMAT.to_string()),
        ("caustic.scene", hd.scene_hash.clone()),
        ("caustic.settings", hd.settings.clone()),
        ("caustic.shard", format!("{}/{}", hd.shard.0, hd.shard.1)),
        ("caustic.spp", hd.spp.to_string()),
        ("caustic.seed", hd.seed.to_string()),
        ("caustic.samples", format!("{}..{}", hd.samples.start, hd.samples.end)),
        ("caustic.next", hd.next.to_string()),
        ("caustic.stop", hd.stop.name().to_string()),
        ("caustic.light_paths", film.light_paths().to_string()),
        ("caustic.version", hd.version.clone()),
    ] {
        attrs.other.insert(Text::from(k), text(&v));
    }
    let layer = Layer::new((w, h), attrs, Encoding::SMALL_LOSSLESS, AnyChannels::sort(channels.into()));
    crate::image_io::write_atomic(path, |tmp| {
        Image::from_layer(layer).write().to_file(tmp).map_err(|e| Error::image(path, e.to_string()))
    })
}

/// What a partial's header says, without its pixels: the header, the
/// size and the splats' light paths.
pub struct PartialInfo {
    pub header: PartialHeader,
    pub width: u32,
    pub height: u32,
    pub light_paths: u64,
}

fn parse_header(path: &Path, attrs: &exr::meta::header::LayerAttributes, size: (usize, usize)) -> Result<PartialInfo> {
    use exr::prelude::{AttributeValue, Text};
    let attr = |k: &str| -> Result<String> {
        match attrs.other.get(&Text::from(k)) {
            Some(AttributeValue::Text(t)) => Ok(String::from_utf8_lossy(t.bytes()).into_owned()),
            _ => Err(bad(path, format!("no `{k}` attribute"))),
        }
    };
    let format = attr("caustic.partial")?;
    if format != FORMAT {
        return Err(bad(path, format!("layout {format}; this caustic reads layout {FORMAT}")));
    }
    let num = |k: &str| -> Result<u64> {
        let v = attr(k)?;
        v.trim().parse().map_err(|_| bad(path, format!("`{k}` is `{v}`, expected a number")))
    };
    let pair = |k: &str, sep: &str| -> Result<(u32, u32)> {
        let v = attr(k)?;
        v.split_once(sep)
            .and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?)))
            .ok_or_else(|| bad(path, format!("`{k}` is `{v}`, expected A{sep}B")))
    };
    let stop = attr("caustic.stop")?;
    let (s0, s1) = pair("caustic.samples", "..")?;
    let header = PartialHeader {
        scene_hash: attr("caustic.scene")?,
        settings: attr("caustic.settings")?,
        shard: pair("caustic.shard", "/")?,
        spp: num("caustic.spp")? as u32,
        seed: num("caustic.seed")?,
        samples: s0..s1,
        next: num("caustic.next")? as u32,
        stop: Stop::parse(&stop).ok_or_else(|| bad(path, format!("`caustic.stop` is `{stop}`")))?,
        version: attr("caustic.version")?,
    };
    Ok(PartialInfo { header, width: size.0 as u32, height: size.1 as u32, light_paths: num("caustic.light_paths")? })
}

/// Reads only a partial's header (fast: no pixels).
pub fn read_partial_info(path: &Path) -> Result<PartialInfo> {
    crate::images::check_exr_header(path)?;
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| Error::image(path, e.to_string()))?;
    let [h] = meta.headers.as_slice() else {
        return Err(bad(path, "expected one layer"));
    };
    parse_header(path, &h.own_attributes, (h.layer_size.0, h.layer_size.1))
}

/// Reads a partial written by [`write_partial`]; a clear error for any
/// other file.
pub fn read_partial(path: &Path) -> Result<Partial> {
    use exr::prelude::{read_all_flat_layers_from_file, FlatSamples};
    crate::images::check_exr_header(path)?;
    let img = read_all_flat_layers_from_file(path).map_err(|e| Error::image(path, e.to_string()))?;
    let [layer] = img.layer_data.as_slice() else {
        return Err(bad(path, "expected one layer"));
    };
    let size = (layer.size.0, layer.size.1);
    let info = parse_header(path, &layer.attributes, size)?;
    let n = size.0 * size.1;
    let mut u32s: HashMap<String, &Vec<u32>> = HashMap::new();
    for ch in &layer.channel_data.list {
        if let FlatSamples::U32(v) = &ch.sample_data {
            u32s.insert(String::from_utf8_lossy(ch.name.bytes()).into_owned(), v);
        }
    }
    let channel = |name: &str| -> Result<&Vec<u32>> {
        u32s.get(name).copied().filter(|v| v.len() == n).ok_or_else(|| bad(path, format!("no u32 channel `{name}`")))
    };
    let sums = |kind: &str| -> Result<Vec<Fixed3>> {
        let mut out = vec![[0 as Fixed; 3]; n];
        for c in 0..3 {
            for wd in 0..4 {
                let ch = channel(&word_channel(kind, c, wd))?;
                for (o, v) in out.iter_mut().zip(ch) {
                    o[c] = ((o[c] as u128) | ((*v as u128) << (32 * wd))) as Fixed;
                }
            }
        }
        Ok(out)
    };
    let count = channel(COUNT)?.clone();
    let sum = sums("sum")?;
    let splat = if u32s.contains_key(&word_channel("splat", 0, 0)) { sums("splat")? } else { Vec::new() };
    let film = Film::from_parts(info.width, info.height, sum, count, splat, info.light_paths)
        .ok_or_else(|| bad(path, "channels of the wrong size"))?;
    Ok(Partial { header: info.header, film })
}

/// A hash (SHA-256, hex) of the scene file and every file it loaded:
/// their contents, each under its path relative to the scene file's
/// folder (so that a copy of the folder elsewhere hashes the same), in
/// sorted order.
pub fn scene_hash(scene_file: &Path, files: &[PathBuf]) -> Result<String> {
    use sha2::{Digest, Sha256};
    let base = crate::reload::absolute(scene_file).parent().map(Path::to_path_buf).unwrap_or_default();
    let mut named: Vec<(String, PathBuf)> = std::iter::once(scene_file.to_path_buf())
        .chain(files.iter().cloned())
        .map(|p| {
            let abs = crate::reload::absolute(&p);
            let rel = abs.strip_prefix(&base).map(Path::to_path_buf).unwrap_or_else(|_| abs.clone());
            (rel.to_string_lossy().replace('\\', "/"), abs)
        })
        .collect();
    named.sort();
    named.dedup();
    let mut h = Sha256::new();
    for (name, path) in &named {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        h.update((name.len() as u64).to_le_bytes());
        h.update(name.as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// The block of sample indices shard `index` of `count` renders out of
/// `spp`: contiguous, in order, the sizes differing by at most one, so
/// that the blocks of all shards are `0..spp` exactly.
pub fn shard_samples(index: u32, count: u32, spp: u32) -> Range<u32> {
    let at = |i: u32| (i as u64 * spp as u64 / count.max(1) as u64) as u32;
    at(index)..at(index + 1)
}

/// The settings a partial records beside the scene hash: what decides the
/// samples and is not in the scene's files (the command line's overrides
/// are applied to `desc` already), one `name=value` per item.
pub fn settings_text(desc: &crate::SceneDesc, scene: &crate::Scene) -> String {
    let named = |n: &Option<crate::desc::NamedDesc>, default: &str| match n {
        Some(n) => std::iter::once(n.kind.clone())
            .chain(n.params.values.iter().map(|(k, v)| format!("{k}={v}")))
            .collect::<Vec<_>>()
            .join(" "),
        None => format!("{default} (default)"),
    };
    let r = &desc.render;
    format!(
        "integrator: {}; spp: {}; seed: {}; size: {}x{}; sampler: {}; light_sampler: {}; max_depth: {}",
        named(&desc.integrator, "scene's"),
        scene.spp,
        scene.seed,
        scene.camera.width,
        scene.camera.height,
        named(&r.sampler, caustic_core::sampler::DEFAULT),
        named(&r.light_sampler, &caustic_core::light_sampler::LightSamplerKind::default_rule()),
        r.max_depth.map_or("default".to_string(), |d| d.to_string()),
    )
}

/// Where two [`settings_text`]s differ: the items that do, as `a` vs `b`.
pub fn settings_difference(a: &str, b: &str) -> String {
    let (ia, ib): (Vec<&str>, Vec<&str>) = (a.split("; ").collect(), b.split("; ").collect());
    let d: Vec<String> = ia.iter().zip(&ib).filter(|(x, y)| x != y).map(|(x, y)| format!("{x} vs {y}")).collect();
    if d.is_empty() || ia.len() != ib.len() {
        format!("{a} vs {b}")
    } else {
        d.join("; ")
    }
}

/// Partials added up by [`merge`].
#[derive(Debug)]
pub struct Merged {
    pub film: Film,
    /// Shards merged, of how many.
    pub shards: (usize, u32),
    /// Fewest and most samples a pixel got.
    pub spp: (u32, u32),
    /// Samples per pixel the settings ask for (the blocks of all shards).
    pub target_spp: u32,
    /// Shards that stopped at their time limit, by index.
    pub timed_out: Vec<u32>,
    pub seed: u64,
}

/// Adds up the partials of one render, after checking that they belong
/// together: the same scene (hash), settings, caustic version, shard
/// count and size, each shard's sample range the one its index gives
/// ([`shard_samples`]), and no shard twice, so no two ranges overlap. With `allow_incomplete` false, every shard must be there and
/// have finished its range (or stopped at its time limit); errors name
/// the missing or unfinished ones. The sums are exact, so the result is
/// the same in any order of `parts`; they are added in shard order anyway.
pub fn merge(paths: &[PathBuf], allow_incomplete: bool) -> Result<Merged> {
    let invalid = |m: String| Error::new(ErrorKind::Invalid, m);
    if paths.is_empty() {
        return Err(invalid("no partial renders to merge".into()));
    }
    // The headers first (no pixels), so that a bad set fails at once and
    // only one part's pixels are in memory at a time.
    let mut parts: Vec<(PathBuf, PartialInfo)> =
        paths.iter().map(|p| Ok((p.clone(), read_partial_info(p)?))).collect::<Result<_>>()?;
    parts.sort_by_key(|(_, p)| p.header.shard.0);
    let (first_path, first) = (&parts[0].0, &parts[0].1);
    let h0 = &first.header;
    let n = h0.shard.1;
    let mut seen: Vec<Option<&Path>> = vec![None; n as usize];
    for (path, p) in &parts {
        let h = &p.header;
        let differs = |what: &str, a: &str, b: &str| {
            invalid(format!(
                "{} and {} are not parts of one render: their {what} differ ({a}, {b})",
                first_path.display(),
                path.display()
            ))
        };
        if h.scene_hash != h0.scene_hash {
            return Err(differs(
                "scenes (the scene file or a file it loads)",
                &h0.scene_hash[..12.min(h0.scene_hash.len())],
                &h.scene_hash[..12.min(h.scene_hash.len())],
            ));
        }
        if h.settings != h0.settings {
            return Err(differs("settings", &settings_difference(&h0.settings, &h.settings), "in that order"));
        }
        if h.version != h0.version {
            return Err(differs("caustic versions", &h0.version, &h.version));
        }
        if h.spp != h0.spp {
            return Err(differs("samples per pixel", &h0.spp.to_string(), &h.spp.to_string()));
        }
        if h.samples != shard_samples(h.shard.0, h.shard.1, h.spp) {
            return Err(invalid(format!(
                "{}: shard {}/{} has samples {:?}, but that shard of {} spp is {:?}",
                path.display(),
                h.shard.0,
                h.shard.1,
                h.samples,
                h.spp,
                shard_samples(h.shard.0, h.shard.1, h.spp)
            )));
        }
        if h.shard.1 != n {
            return Err(differs("shard counts", &n.to_string(), &h.shard.1.to_string()));
        }
        if (p.width, p.height) != (first.width, first.height) {
            return Err(differs(
                "sizes",
                &format!("{}x{}", first.width, first.height),
                &format!("{}x{}", p.width, p.height),
            ));
        }
        let i = h.shard.0;
        if i >= n {
            return Err(invalid(format!(
                "{}: shard {i}/{n} does not exist (shards are 0 to {})",
                path.display(),
                n - 1
            )));
        }
        if let Some(other) = seen[i as usize] {
            return Err(invalid(format!(
                "shard {i}/{n} is given twice ({} and {}): its samples would count twice",
                other.display(),
                path.display()
            )));
        }
        seen[i as usize] = Some(path);
    }
    if !allow_incomplete {
        let missing: Vec<String> =
            seen.iter().enumerate().filter(|(_, s)| s.is_none()).map(|(i, _)| format!("{i}/{n}")).collect();
        if !missing.is_empty() {
            return Err(invalid(format!(
                "shard{} {} missing ({} of {n} given); render {} or merge with --partial for an image of what is there",
                if missing.len() > 1 { "s" } else { "" },
                missing.join(", "),
                parts.len(),
                if missing.len() > 1 { "them" } else { "it" }
            )));
        }
        for (path, p) in &parts {
            let h = &p.header;
            if h.stop == Stop::Interrupted {
                return Err(invalid(format!(
                    "{}: shard {}/{n} stopped early, at sample {} of {:?}; continue it with --resume, or merge with --partial",
                    path.display(),
                    h.shard.0,
                    h.next,
                    h.samples
                )));
            }
        }
    }
    let mut film = Film::new(first.width, first.height);
    for (path, info) in &parts {
        let part = read_partial(path)?;
        if part.header != info.header {
            return Err(invalid(format!("{}: changed while it was being merged", path.display())));
        }
        film.add(&part.film);
    }
    let counts = film.counts();
    let spp = (counts.iter().copied().min().unwrap_or(0), counts.iter().copied().max().unwrap_or(0));
    let target_spp = h0.spp;
    let timed_out =
        parts.iter().filter(|(_, p)| p.header.stop == Stop::MaxTime).map(|(_, p)| p.header.shard.0).collect();
    Ok(Merged { film, shards: (parts.len(), n), spp, target_spp, timed_out, seed: h0.seed })
}

#[cfg(test)]
mod tests {
    use super::*;
    use caustic_core::film::Tile;
    use caustic_core::math::Rgb;

    fn film() -> Film {
        let mut f = Film::new(5, 3);
        let mut t = Tile::new(0, 0, 5, 3);
        for (i, v) in [1e-9f32, 0.25, 3.5e7, -2.0, 7.0].iter().enumerate() {
            t.add_sample(i as u32 % 5, i as u32 % 3, Rgb([*v, v * 0.5, 1.0]));
            t.add_sample(i as u32 % 5, i as u32 % 3, Rgb([*v * 3.0, 0.1, 1e12]));
        }
        f.merge(&t);
        f
    }

    fn header() -> PartialHeader {
        PartialHeader {
            scene_hash: "ab12".into(),
            settings: "integrator=path; spp=8; ümlaut".into(),
            shard: (1, 4),
            spp: 8,
            seed: 3,
            samples: 2..4,
            next: 4,
            stop: Stop::Done,
            version: "0.1.0".into(),
        }
    }

    #[test]
    fn a_partial_reads_back_bit_for_bit() {
        let dir = std::env::temp_dir().join(format!("caustic-partial-{}", std::process::id()));
        let path = dir.join("p.exr");
        let p = Partial { header: header(), film: film() };
        write_partial(&path, &p).unwrap();
        let q = read_partial(&path).unwrap();
        assert_eq!(q.header, p.header);
        assert_eq!(q.film.sums(), p.film.sums());
        assert_eq!(q.film.counts(), p.film.counts());
        assert!(q.film.splat_sums().is_empty());
        assert_eq!(q.film.image(), p.film.image());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn an_ordinary_exr_is_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("caustic-partial-plain-{}", std::process::id()));
        let path = dir.join("plain.exr");
        let img = crate::image_io::RgbImage { width: 2, height: 2, pixels: vec![Rgb([1.0; 3]); 4] };
        crate::image_io::write_exr(&path, &img, "").unwrap();
        let e = read_partial(&path).unwrap_err().to_string();
        assert!(e.contains("not a caustic partial render") && e.contains("caustic.partial"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn the_scene_hash_follows_contents_not_the_folder() {
        let root = std::env::temp_dir().join(format!("caustic-hash-{}", std::process::id()));
        let (a, b) = (root.join("a"), root.join("b"));
        for d in [&a, &b] {
            std::fs::create_dir_all(d.join("m")).unwrap();
            std::fs::write(d.join("s.ron"), "scene").unwrap();
            std::fs::write(d.join("m/x.obj"), "v 0 0 0").unwrap();
        }
        let ha = scene_hash(&a.join("s.ron"), &[a.join("m/x.obj")]).unwrap();
        let hb = scene_hash(&b.join("s.ron"), &[b.join("m/x.obj")]).unwrap();
        assert_eq!(ha, hb);
        std::fs::write(b.join("m/x.obj"), "v 0 0 1").unwrap();
        assert_ne!(ha, scene_hash(&b.join("s.ron"), &[b.join("m/x.obj")]).unwrap());
        std::fs::remove_dir_all(&root).ok();
    }
}
