//! Reload latency: the time from a file write to the first pass of the new
//! scene, through the same session the viewer uses (watcher, debounce,
//! reload diff, preview pass), on the staircase (1280x720, 29 K
//! triangles). Edits: the camera (XML), a light (XML), a material (MTL) and
//! the mesh (OBJ). Also the time to the first full-resolution pass.
//!
//! `cargo bench --bench reload [-- ROUNDS]`; the dataset is copied to a
//! temporary folder first (the shared copy is read-only).

use caustic::live::{wait_for, Event, Session, SessionOptions};
use caustic::registries::Registries;
use caustic::reload::Overrides;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn copy_dir(from: &Path, to: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    for e in std::fs::read_dir(from)? {
        let e = e?;
        let target = to.join(e.file_name());
        if e.file_type()?.is_dir() {
            copy_dir(&e.path(), &target)?;
        } else {
            std::fs::copy(e.path(), &target)?;
            let mut p = std::fs::metadata(&target)?.permissions();
            #[allow(clippy::permissions_set_readonly_false)]
            p.set_readonly(false);
            std::fs::set_permissions(&target, p)?;
        }
    }
    Ok(())
}

struct Sample {
    /// Write to the first pass (the preview) of the new scene.
    first: Duration,
    /// Write to the first full-resolution pass.
    full: Duration,
    /// The reload itself (read, diff, build), as the session measured it.
    load: Duration,
    rebuilt: String,
}

fn measure(s: &Session, edit: &dyn Fn(usize), round: usize) -> Option<Sample> {
    // Let the previous job's events drain.
    while s.try_event().is_some() {}
    let t0 = Instant::now();
    edit(round);
    let (generation, load, rebuilt) =
        match wait_for(s, Duration::from_secs(30), |e| matches!(e, Event::Loaded { .. } | Event::Failed { .. }))? {
            Event::Loaded { generation, elapsed, rebuilt, .. } => (generation, elapsed, rebuilt.to_string()),
            Event::Failed { error, .. } => panic!("the edit failed to load: {error}"),
            _ => unreachable!(),
        };
    let mut first = None;
    let full = loop {
        match wait_for(
            s,
            Duration::from_secs(60),
            |e| matches!(e, Event::Pass { generation: g, .. } if *g == generation),
        )? {
            Event::Pass { preview, at, .. } => {
                first.get_or_insert(at - t0);
                if !preview {
                    break at - t0;
                }
            }
            _ => unreachable!(),
        }
    };
    Some(Sample { first: first.unwrap(), full, load, rebuilt })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let rounds: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(7);
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/datasets/staircase");
    if !src.join("staircase.xml").is_file() {
        eprintln!("notice: {} not found; skipping the reload benchmark", src.display());
        return;
    }
    let dir = std::env::temp_dir().join(format!("caustic-reload-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&src, &dir).expect("cannot copy the staircase");
    let xml = dir.join("staircase.xml");
    let mtl = dir.join("stairscase.mtl");
    let obj = dir.join("stairscase.obj");
    let xml_text = std::fs::read_to_string(&xml).unwrap();
    let mtl_text = std::fs::read_to_string(&mtl).unwrap();
    let obj_text = std::fs::read_to_string(&obj).unwrap();

    let opts = SessionOptions {
        registries: Arc::new(Registries::with_builtins()),
        overrides: Overrides::default(),
        watch: true,
        preview: true,
    };
    let t = Instant::now();
    let s = Session::start(Some(&xml), opts, Arc::new(|| {})).unwrap();
    wait_for(&s, Duration::from_secs(60), |e| matches!(e, Event::Pass { preview: false, .. }))
        .expect("the staircase should render");
    println!(
        "first load and first full pass: {:.0} ms; {} rayon threads",
        t.elapsed().as_secs_f64() * 1e3,
        rayon::current_num_threads()
    );

    let first_v = xml_text.find("<eye x=\"").unwrap() + "<eye x=\"".len();
    let camera = |i: usize| {
        let x = format!("{:.4}", 6.9 - 0.02 * (i + 1) as f64);
        let end = first_v + xml_text[first_v..].find('"').unwrap();
        std::fs::write(&xml, format!("{}{x}{}", &xml_text[..first_v], &xml_text[end..])).unwrap();
    };
    let light = |i: usize| {
        let t = xml_text
            .replace("radiance=\"1.3,1.3,1.3\"", &format!("radiance=\"1.3,1.3,{:.2}\"", 1.3 + 0.1 * (i + 1) as f64));
        std::fs::write(&xml, t).unwrap();
    };
    // The wallpaper strip's diffuse colour scale.
    let material = |i: usize| {
        let k = format!("Kd {:.2} 0.9 0.9", 0.9 - 0.05 * (i % 8) as f64);
        let mut done = false;
        let t: String = mtl_text
            .lines()
            .map(|l| {
                if !done && l.trim_start().starts_with("Kd ") && l.trim() != "Kd 0 0 0" {
                    done = true;
                    k.clone()
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        std::fs::write(&mtl, t + "\n").unwrap();
    };
    // Move the first vertex a little.
    let mesh = |i: usize| {
        let at = obj_text.find("\nv ").unwrap() + 1;
        let end = at + obj_text[at..].find('\n').unwrap();
        let mut w: Vec<String> = obj_text[at..end].split_whitespace().map(str::to_string).collect();
        let y: f64 = w[2].parse().unwrap();
        w[2] = format!("{}", y + 1e-4 * (i + 1) as f64);
        std::fs::write(&obj, format!("{}{}{}", &obj_text[..at], w.join(" "), &obj_text[end..])).unwrap();
    };
    let edits: [(&str, &dyn Fn(usize)); 4] =
        [("camera (XML)", &camera), ("light (XML)", &light), ("material (MTL)", &material), ("mesh (OBJ)", &mesh)];
    println!("{rounds} rounds per edit; milliseconds from the write");
    println!(
        "{:<16} {:>14} {:>10} {:>16} {:>10}  rebuilt",
        "edit", "first pass med", "max", "full-res pass med", "load med"
    );
    for (name, edit) in edits {
        let mut v = Vec::new();
        for r in 0..rounds {
            // Let the previous render run a moment, as a user would.
            std::thread::sleep(Duration::from_millis(150));
            v.push(measure(&s, edit, r).expect("timed out"));
        }
        let ms = |f: &dyn Fn(&Sample) -> Duration| v.iter().map(|x| f(x).as_secs_f64() * 1e3).collect::<Vec<_>>();
        let first = ms(&|x| x.first);
        println!(
            "{:<16} {:>14.1} {:>10.1} {:>16.1} {:>10.1}  {}",
            name,
            median(first.clone()),
            first.iter().cloned().fold(0.0, f64::max),
            median(ms(&|x| x.full)),
            median(ms(&|x| x.load)),
            v[0].rebuilt
        );
    }
    drop(s);
    let _ = std::fs::remove_dir_all(&dir);
}
