//! Veach's MIS figure on the course's veach-mis: renders light sampling
//! only, BSDF sampling only and MIS at equal spp, compares each with a long
//! MIS render per plate, prints the table, and writes the three images side
//! by side (light | BSDF | MIS).
//!
//!   cargo run --release --example mis_figure -- [SCENE] [WxH] [SPP] [REF_SPP] [OUT.png]

use caustic::bench::metrics::rel_mse_where;
use caustic::image_io::{write_png, RgbImage};
use caustic::integrator::{PathIntegrator, Strategy};
use caustic::render::{render, RenderSettings};
use caustic::scene::{build_scene, read_desc};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene_path = PathBuf::from(args.first().map_or("../shared/datasets/veach-mis/veach-mis.xml", String::as_str));
    let (w, h) = args
        .get(1)
        .and_then(|s| s.split_once('x'))
        .map_or((320, 180), |(a, b)| (a.parse().unwrap(), b.parse().unwrap()));
    let spp: u32 = args.get(2).map_or(16, |s| s.parse().unwrap());
    let ref_spp: u32 = args.get(3).map_or(1024, |s| s.parse().unwrap());
    let out = PathBuf::from(args.get(4).map_or("docs/mis-veach.png", String::as_str));

    let mut desc = read_desc(&scene_path)?;
    desc.camera.width = w;
    desc.camera.height = h;
    let (scene, _) = build_scene(&desc)?;
    let mats = scene.materials_at_pixel_centres();
    let no_cancel = AtomicBool::new(false);
    let run = |strategy, spp, seed| {
        let o = render(
            &scene,
            &PathIntegrator { strategy, ..Default::default() },
            &RenderSettings { spp, seed, pass_spp: 4 },
            &no_cancel,
            &|_| {},
        );
        (RgbImage { width: w, height: h, pixels: o.film.image() }, o.elapsed.as_secs_f64())
    };
    let (reference, t_ref) = run(Strategy::Mis, ref_spp, 1000);
    eprintln!("reference: {ref_spp} spp MIS in {t_ref:.1} s");
    let strategies = [("light", Strategy::Light), ("bsdf", Strategy::Bsdf), ("mis", Strategy::Mis)];
    let images: Vec<(RgbImage, f64)> = strategies.iter().map(|(_, s)| run(*s, spp, 7)).collect();

    println!("| plate (Phong exponent) | light sampling | BSDF sampling | MIS |");
    println!("|---|---|---|---|");
    let mut plates: Vec<(String, u32)> = scene
        .material_names
        .iter()
        .enumerate()
        .filter(|(_, n)| n.starts_with("material") && n.as_str() != "material0")
        .map(|(i, n)| (n.clone(), i as u32))
        .collect();
    plates.sort();
    for (name, m) in plates {
        let errs: Vec<f64> = images.iter().map(|(img, _)| rel_mse_where(img, &reference, |i| mats[i] == m)).collect();
        let best = errs.iter().cloned().fold(f64::INFINITY, f64::min);
        let cell = |e: f64| if e == best { format!("**{e:.3e}**") } else { format!("{e:.3e}") };
        let ns = match &scene.materials[m as usize] {
            caustic::bxdf::Material::Phong(p) => format!("{}", p.exponent.max_value().r()),
            other => other.kind().to_string(),
        };
        println!("| {name} ({ns}) | {} | {} | {} |", cell(errs[0]), cell(errs[1]), cell(errs[2]));
    }
    println!(
        "\n{w}x{h}, {spp} spp each (times: {}), reference {ref_spp} spp MIS.",
        images.iter().zip(&strategies).map(|((_, t), (n, _))| format!("{n} {t:.2} s")).collect::<Vec<_>>().join(", ")
    );

    // Side by side, with a 4-pixel black gutter.
    let gutter = 4;
    let mut pixels = vec![caustic::math::Rgb::BLACK; ((3 * w + 2 * gutter) * h) as usize];
    for (k, (img, _)) in images.iter().enumerate() {
        for y in 0..h {
            for x in 0..w {
                pixels[(y * (3 * w + 2 * gutter) + k as u32 * (w + gutter) + x) as usize] = img.get(x, y);
            }
        }
    }
    write_png(&out, &RgbImage { width: 3 * w + 2 * gutter, height: h, pixels }, 0.0)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
