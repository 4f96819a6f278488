//! Sharded renders (`render --shard`, `merge`, `--checkpoint`/`--resume`):
//! the merge of N shards is the single render bit for bit, also after a
//! shard was killed and resumed; sets that do not belong together are
//! refused with errors that say why.

use caustic::film::Film;
use caustic::render::{render, render_range, RenderSettings};
use caustic::scene::partial::read_partial;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/datasets/cornell-box/cornell-box.xml");

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-shards-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn caustic(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_caustic")).args(args).output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("panicked"), "{text}");
    (out.status.code().unwrap_or(-1), text)
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn bits(path: &Path) -> Vec<[u32; 3]> {
    caustic::image_io::read_exr(path).unwrap().pixels.iter().map(|c| c.0.map(f32::to_bits)).collect()
}

/// The film sums are exact: sample ranges rendered apart, in any order,
/// add up to the film of one render of all of them, sums and image alike.
#[test]
fn films_of_disjoint_sample_ranges_add_up_to_the_whole_render() {
    let mut desc = caustic::scene::read_desc(Path::new(SCENE)).unwrap();
    caustic::reload::Overrides { size: Some((24, 20)), ..Default::default() }.apply(&mut desc);
    let (scene, _) = caustic::scene::build_scene(&desc).unwrap();
    let integrator =
        caustic::scene::build_integrator(&desc, &caustic::registries::Registries::with_builtins()).unwrap();
    let settings = RenderSettings { spp: 7, seed: 11, pass_spp: 2 };
    let cancel = AtomicBool::new(false);
    let whole = render(&scene, integrator.as_ref(), &settings, &cancel, &|_| {}).film;
    let (w, h) = (whole.width, whole.height);
    let mut parts: Vec<Film> = [0..3, 3..4, 4..7]
        .into_iter()
        .map(|r| {
            render_range(&scene, integrator.as_ref(), &settings, r, Film::new(w, h), &cancel, &|_| {}, &mut |_, _| {})
                .film
        })
        .collect();
    parts.reverse();
    let mut sum = Film::new(w, h);
    for f in &parts {
        sum.add(f);
    }
    assert_eq!(sum.counts(), whole.counts());
    assert_eq!(sum.sums(), whole.sums());
    assert_eq!(sum.image(), whole.image());
    // A render continued from a film of the first samples is the same too.
    let first =
        render_range(&scene, integrator.as_ref(), &settings, 0..3, Film::new(w, h), &cancel, &|_| {}, &mut |_, _| {});
    let rest = render_range(&scene, integrator.as_ref(), &settings, 3..7, first.film, &cancel, &|_| {}, &mut |_, _| {});
    assert_eq!(rest.film.sums(), whole.sums());
    assert_eq!(rest.spp, 4);
}

/// Three shards of the default scene, one of them killed mid-render and
/// resumed from its checkpoint, merge into the single render's image.
#[test]
fn merged_shards_equal_the_single_render_bit_for_bit_after_a_killed_shard() {
    let d = tmp_dir("merge");
    // Enough samples that the killed shard is caught mid-render.
    let common = ["--size", "24x16", "--spp", "1500", "--seed", "3"];
    let single = d.join("single.exr");
    let (code, out) = caustic(&[&["render", SCENE, "-o", p(&single)][..], &common].concat());
    assert_eq!(code, 0, "{out}");
    let parts: Vec<PathBuf> = (0..3).map(|i| d.join(format!("part{i}.exr"))).collect();
    for i in [0, 2] {
        let shard = format!("{i}/3");
        let (code, out) = caustic(&[&["render", SCENE, "--shard", &shard, "-o", p(&parts[i])][..], &common].concat());
        assert_eq!(code, 0, "{out}");
        assert!(out.contains(&format!("shard {i}/3")), "{out}");
    }
    // Shard 1, killed (SIGKILL) as soon as its first checkpoint exists.
    let ck = d.join("ck1.exr");
    let shard1 =
        [&["render", SCENE, "--shard", "1/3", "-o", p(&parts[1]), "--checkpoint", p(&ck), "--resume"][..], &common]
            .concat();
    let mut child = Command::new(env!("CARGO_BIN_EXE_caustic"))
        .args(&shard1)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !ck.exists() && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let killed = read_partial(&ck).unwrap();
    assert!(
        killed.header.next < killed.header.samples.end,
        "the shard finished before it was killed: {:?}",
        killed.header
    );
    assert!(!parts[1].exists(), "a killed shard writes no output");
    // Resumed with other settings: refused by name.
    let other = [
        &["render", SCENE, "--shard", "1/3", "-o", p(&parts[1]), "--checkpoint", p(&ck), "--resume"][..],
        &["--size", "24x16", "--spp", "1500", "--seed", "4"],
    ]
    .concat();
    let (code, out) = caustic(&other);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("does not continue this render") && out.contains("seed: 3 vs seed: 4"), "{out}");
    // Resumed as it was started.
    let (code, out) = caustic(&shard1);
    assert_eq!(code, 0, "{out}");
    let merged = d.join("merged.exr");
    let (code, out) = caustic(&["merge", p(&parts[2]), p(&parts[0]), p(&parts[1]), "-o", p(&merged)]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("3 of 3 shards") && out.contains("1500 spp of 1500"), "{out}");
    assert_eq!(bits(&merged), bits(&single), "the merge differs from the single render");
    let (code, out) = caustic(&["compare", "--exact", p(&merged), p(&single)]);
    assert_eq!(code, 0, "{out}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn merge_refuses_missing_overlapping_and_foreign_parts() {
    let d = tmp_dir("refuse");
    let common = ["--size", "16x16", "--spp", "4"];
    let part = |i: u32, n: u32, extra: &[&str]| {
        let path = d.join(format!("p{i}-{n}{}.exr", extra.join("")));
        let shard = format!("{i}/{n}");
        let (code, out) =
            caustic(&[&["render", SCENE, "--shard", &shard, "-o", p(&path)][..], &common, extra].concat());
        assert_eq!(code, 0, "{out}");
        path
    };
    let (a, b, c) = (part(0, 3, &[]), part(1, 3, &[]), part(2, 3, &[]));
    let out_path = d.join("m.png");
    let merge = |parts: &[&PathBuf], extra: &[&str]| {
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|x| p(x)));
        args.extend(["-o", p(&out_path)]);
        args.extend(extra);
        caustic(&args)
    };
    let (code, out) = merge(&[&a, &c], &[]);
    assert_eq!(code, 1);
    assert!(out.contains("shard 1/3 missing"), "{out}");
    let (code, out) = merge(&[&a, &c], &["--partial"]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("2 of 3 shards"), "{out}");
    let (code, out) = merge(&[&a, &b, &b, &c], &[]);
    assert_eq!(code, 1);
    assert!(out.contains("shard 1/3 is given twice"), "{out}");
    let other_seed = part(1, 3, &["--seed", "9"]);
    let (code, out) = merge(&[&a, &other_seed, &c], &[]);
    assert_eq!(code, 1);
    assert!(out.contains("not parts of one render") && out.contains("seed: 0 vs seed: 9"), "{out}");
    let other_count = part(1, 2, &[]);
    let (code, out) = merge(&[&a, &other_count], &[]);
    assert_eq!(code, 1);
    assert!(out.contains("shard counts differ"), "{out}");
    // An ordinary render is no partial.
    let plain = d.join("plain.exr");
    let (code, _) = caustic(&[&["render", SCENE, "-o", p(&plain)][..], &common].concat());
    assert_eq!(code, 0);
    let (code, out) = merge(&[&a, &plain], &[]);
    assert_eq!(code, 1);
    assert!(out.contains("not a caustic partial render"), "{out}");
    // More shards than samples per pixel.
    let (code, out) = caustic(&[&["render", SCENE, "--shard", "0/5", "-o", p(&d.join("x.exr"))][..], &common].concat());
    assert_eq!(code, 1);
    assert!(out.contains("more shards than samples per pixel"), "{out}");
    std::fs::remove_dir_all(&d).ok();
}

/// Shards with a deadline (`--max-time`) stop at the end of the pass that
/// crosses it, exit 0, and merge: each pixel the mean of what it got.
#[test]
fn shards_stopped_by_their_time_limit_merge() {
    let d = tmp_dir("deadline");
    let parts: Vec<PathBuf> = (0..2).map(|i| d.join(format!("t{i}.exr"))).collect();
    for (i, part) in parts.iter().enumerate() {
        let shard = format!("{i}/2");
        let args = [
            "render",
            SCENE,
            "--size",
            "16x16",
            "--spp",
            "1000000",
            "--max-time",
            "0.3",
            "--shard",
            &shard,
            "-o",
            p(part),
        ];
        let (code, out) = caustic(&args);
        assert_eq!(code, 0, "{out}");
        assert!(out.contains("(max-time;"), "{out}");
    }
    let merged = d.join("m.exr");
    let (code, out) = caustic(&["merge", p(&parts[0]), p(&parts[1]), "-o", p(&merged)]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("stopped at their time limit") && out.contains(" of 1000000"), "{out}");
    let a = read_partial(&parts[0]).unwrap().film;
    let b = read_partial(&parts[1]).unwrap().film;
    let mut sum = a.clone();
    sum.add(&b);
    let img = caustic::image_io::read_exr(&merged).unwrap();
    assert_eq!(img.pixels, sum.image());
    std::fs::remove_dir_all(&d).ok();
}
