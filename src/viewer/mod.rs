//! `caustic view`: an egui window on a live render session. The render
//! runs on the session's threads; the UI only reads snapshots and sends
//! commands, so it never waits for a pass. Every control that changes the
//! image (integrator, its parameters, spp, max depth, a new scene) starts
//! accumulation again.
//!
//! The UI is `ViewerApp::draw`, a function of `&mut Ui`, so the tests drive
//! it headless with egui_kittest; `run` puts it in an eframe window.

use crate::image_io::{linear_to_srgb, write_exr, write_png, RenderRecord, RgbImage};
use crate::integrator::MAX_DEPTH_PARAM;
use crate::live::{Command, Event, Session, SessionOptions, Snapshot};
use crate::math::Rgb;
use crate::registries::Registries;
use crate::registry::{ParamKind, ParamSpec, ParamValue, Params};
use crate::reload::Overrides;
use crate::scene::desc::NamedDesc;
use eframe::egui::{self, Color32, RichText};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Display transform after exposure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ToneMap {
    /// Clamp to [0, 1] (what the PNG output does).
    Clamp,
    /// x / (1 + x).
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
}

impl ToneMap {
    pub const ALL: [ToneMap; 3] = [ToneMap::Clamp, ToneMap::Reinhard, ToneMap::Aces];

    pub fn name(self) -> &'static str {
        match self {
            ToneMap::Clamp => "clamp",
            ToneMap::Reinhard => "Reinhard",
            ToneMap::Aces => "ACES",
        }
    }

    pub fn apply(self, x: f32) -> f32 {
        let x = x.max(0.0);
        match self {
            ToneMap::Clamp => x.min(1.0),
            ToneMap::Reinhard => x / (1.0 + x),
            ToneMap::Aces => ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0),
        }
    }
}

/// sRGB8 RGBA of linear pixels with exposure (stops) and a tone map.
pub fn display_rgba(pixels: &[Rgb], exposure: f32, tone: ToneMap) -> Vec<u8> {
    let k = 2f32.powf(exposure);
    let mut out = Vec::with_capacity(pixels.len() * 4);
    for p in pixels {
        for c in p.0 {
            let v = if c.is_finite() { tone.apply(c * k) } else { 0.0 };
            out.push((linear_to_srgb(v) * 255.0 + 0.5) as u8);
        }
        out.push(255);
    }
    out
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Zoom {
    Fit,
    OneToOne,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warn,
    Error,
}

/// Where the first render of a pass went, for the status line.
#[derive(Clone, Copy, PartialEq)]
struct ShownKey {
    generation: u64,
    spp: u32,
    preview: bool,
    exposure: f32,
    tone: ToneMap,
}

pub struct ViewerApp {
    session: Session,
    registries: Arc<Registries>,
    overrides: Overrides,
    pub scene_path: Option<PathBuf>,
    /// The Import field's text.
    pub path_text: String,
    pub exposure: f32,
    pub tone: ToneMap,
    pub zoom: Zoom,
    /// The integrator shown in the dropdown and its parameter values.
    pub integrator: String,
    pub params: Params,
    pub spp: u32,
    pub max_depth: u32,
    pub log: Vec<(Level, String)>,
    /// The last load's error, shown over the image until a load succeeds.
    pub error: Option<String>,
    pub output: String,
    /// Loads seen (the newest generation).
    pub generation: u64,
    texture: Option<egui::TextureHandle>,
    shown: Option<ShownKey>,
    snapshot: Option<Snapshot>,
    hover: Option<(u32, u32, Rgb)>,
    dialog: egui_file_dialog::FileDialog,
}

impl ViewerApp {
    /// Starts a session (watching) on `path`; `ctx` is repainted whenever
    /// the session has news.
    pub fn new(
        ctx: &egui::Context,
        path: Option<PathBuf>,
        registries: Arc<Registries>,
        overrides: Overrides,
    ) -> crate::Result<ViewerApp> {
        let wake_ctx = ctx.clone();
        let opts =
            SessionOptions { registries: registries.clone(), overrides: overrides.clone(), watch: true, preview: true };
        let session = Session::start(path.as_deref(), opts, Arc::new(move || wake_ctx.request_repaint()))?;
        // The dialog starts in datasets/ (where the shipped and course
        // scenes live), else beside the scene.
        let start_dir = [PathBuf::from("datasets")]
            .into_iter()
            .chain(path.as_ref().and_then(|p| p.parent().map(Path::to_path_buf)))
            .find(|d| d.is_dir())
            .unwrap_or_else(|| PathBuf::from("."));
        let dialog = egui_file_dialog::FileDialog::new()
            .title("Import scene")
            .initial_directory(start_dir)
            .add_file_filter_extensions("Scenes (.xml, .ron)", vec!["xml", "ron"])
            .default_file_filter("Scenes (.xml, .ron)");
        let output = path.as_ref().map_or("out/render.png".into(), |p| {
            format!("out/{}.png", p.file_stem().unwrap_or_default().to_string_lossy())
        });
        Ok(ViewerApp {
            session,
            registries,
            overrides,
            path_text: path.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
            scene_path: path,
            exposure: 0.0,
            tone: ToneMap::Clamp,
            zoom: Zoom::Fit,
            integrator: "path".into(),
            params: Params::new(),
            spp: 64,
            max_depth: 5,
            log: Vec::new(),
            error: None,
            output,
            generation: 0,
            texture: None,
            shown: None,
            snapshot: None,
            hover: None,
            dialog,
        })
    }

    /// Loads another scene (Import).
    pub fn open(&mut self, path: PathBuf) {
        self.path_text = path.display().to_string();
        self.output = format!("out/{}.png", path.file_stem().unwrap_or_default().to_string_lossy());
        self.scene_path = Some(path.clone());
        // A new scene brings its own settings.
        self.overrides = Overrides { size: self.overrides.size, ..Default::default() };
        self.session.send(Command::Open { path, overrides: self.overrides.clone() });
    }

    /// The latest snapshot the UI has seen.
    pub fn snapshot(&self) -> Option<&Snapshot> {
        self.snapshot.as_ref()
    }

    fn push_log(&mut self, level: Level, msg: String) {
        self.log.push((level, msg));
        if self.log.len() > 500 {
            self.log.drain(..100);
        }
    }

    /// Takes the session's events and newest image.
    fn poll(&mut self) {
        while let Some(e) = self.session.try_event() {
            match e {
                Event::Loaded { generation, path, changed, rebuilt, warnings, elapsed, integrator, spp, max_depth } => {
                    self.generation = generation;
                    self.error = None;
                    self.push_log(
                        Level::Info,
                        format!(
                            "{}: loaded in {:.1} ms (changed: {changed}; rebuilt: {rebuilt})",
                            path.display(),
                            elapsed.as_secs_f64() * 1e3
                        ),
                    );
                    for w in warnings {
                        self.push_log(Level::Warn, w);
                    }
                    if integrator.kind != self.integrator {
                        self.integrator = integrator.kind.clone();
                    }
                    self.params = integrator.params;
                    self.spp = spp;
                    self.max_depth = max_depth;
                }
                Event::Failed { error, .. } => {
                    self.push_log(Level::Error, error.clone());
                    self.error = Some(error);
                }
                Event::Finished { spp, elapsed, .. } => {
                    self.push_log(Level::Info, format!("finished: {spp} spp in {:.2} s", elapsed.as_secs_f64()))
                }
                Event::Unchanged | Event::Pass { .. } => {}
            }
        }
        if let Some(s) = self.session.snapshot() {
            self.snapshot = Some(s);
        }
    }

    fn upload(&mut self, ctx: &egui::Context) {
        let Some(s) = &self.snapshot else { return };
        let key = ShownKey {
            generation: s.generation,
            spp: s.spp,
            preview: s.preview,
            exposure: self.exposure,
            tone: self.tone,
        };
        if self.shown == Some(key) {
            return;
        }
        let rgba = display_rgba(&s.pixels, self.exposure, self.tone);
        let img = egui::ColorImage::from_rgba_unmultiplied([s.width as usize, s.height as usize], &rgba);
        match &mut self.texture {
            Some(t) => t.set(img, egui::TextureOptions::NEAREST),
            None => self.texture = Some(ctx.load_texture("render", img, egui::TextureOptions::NEAREST)),
        }
        self.shown = Some(key);
    }

    /// Sends the controls' state to the session (a restart).
    fn apply(&mut self) {
        self.overrides.integrator =
            Some(NamedDesc { kind: self.integrator.clone(), params: self.params.clone(), origin: Default::default() });
        self.overrides.spp = Some(self.spp.max(1));
        self.overrides.max_depth = Some(self.max_depth);
        self.session.send(Command::SetOverrides(self.overrides.clone()));
    }

    fn save(&mut self, exr: bool) {
        let Some(s) = self.snapshot.clone().filter(|s| !s.preview) else {
            self.push_log(Level::Warn, "nothing to save yet".into());
            return;
        };
        let mut path = PathBuf::from(&self.output);
        path.set_extension(if exr { "exr" } else { "png" });
        let img = RgbImage { width: s.width, height: s.height, pixels: s.pixels.to_vec() };
        let r = if exr {
            let rec = RenderRecord {
                spp: s.spp,
                target_spp: s.target_spp,
                interrupted: !s.done,
                seed: s.seed,
                integrator: &s.integrator,
                sampling: &s.sampling,
            };
            write_exr(&path, &img, &rec.comment())
        } else {
            write_png(&path, &img, self.exposure)
        };
        match r {
            Ok(()) => self.push_log(Level::Info, format!("saved {} ({} spp)", path.display(), s.spp)),
            Err(e) => self.push_log(Level::Error, format!("cannot save: {e}")),
        }
    }

    /// The whole UI, one frame.
    pub fn draw(&mut self, ui: &mut egui::Ui) {
        self.poll();
        self.upload(ui.ctx());
        self.dialog.update(ui.ctx());
        if let Some(p) = self.dialog.take_picked() {
            self.open(p);
        }
        egui::Panel::left("controls").resizable(true).default_size(270.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
        });
        egui::Panel::bottom("log").resizable(true).default_size(120.0).show(ui, |ui| self.log_panel(ui));
        egui::CentralPanel::default().show(ui, |ui| self.image(ui));
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Scene");
        ui.horizontal(|ui| {
            if ui.button("Import…").clicked() {
                self.dialog.pick_file();
            }
            if ui.button("Reload").clicked() {
                self.session.send(Command::Reload);
            }
        });
        ui.horizontal(|ui| {
            let l = ui.label("Path");
            let r = ui.add(egui::TextEdit::singleline(&mut self.path_text).desired_width(150.0)).labelled_by(l.id);
            let enter = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if ui.button("Open").clicked() || enter {
                let p = PathBuf::from(self.path_text.trim());
                self.open(p);
            }
        });

        ui.separator();
        ui.heading("Integrator");
        let mut changed = false;
        let names: Vec<String> = self.registries.integrators.names().map(str::to_string).collect();
        egui::ComboBox::from_label("Integrator").selected_text(self.integrator.clone()).show_ui(ui, |ui| {
            for n in &names {
                if ui.selectable_value(&mut self.integrator, n.clone(), n).changed() {
                    // Parameters are per integrator.
                    self.params = Params::new();
                    changed = true;
                }
            }
        });
        let specs: Vec<ParamSpec> =
            self.registries.integrators.get(&self.integrator).map(|e| e.params.clone()).unwrap_or_default();
        // Path length is one control, under Render, for every integrator.
        for spec in specs.iter().filter(|s| s.name != MAX_DEPTH_PARAM) {
            changed |= param_widget(ui, spec, &mut self.params);
        }
        ui.separator();
        ui.heading("Render");
        ui.horizontal(|ui| {
            let l = ui.label("spp");
            changed |= ui.add(egui::DragValue::new(&mut self.spp).range(1..=1_000_000)).labelled_by(l.id).changed();
        });
        ui.horizontal(|ui| {
            let l = ui.label("max depth");
            changed |= ui.add(egui::DragValue::new(&mut self.max_depth).range(0..=1000)).labelled_by(l.id).changed();
        });
        let samplers: Vec<String> = self.registries.samplers.names().map(str::to_string).collect();
        let light_samplers: Vec<String> = self.registries.light_samplers.names().map(str::to_string).collect();
        changed |= override_combo(ui, "sampler", &samplers, &mut self.overrides.sampler);
        changed |= override_combo(ui, "light sampler", &light_samplers, &mut self.overrides.light_sampler);
        if changed {
            self.apply();
        }

        ui.separator();
        ui.heading("Display");
        ui.add(egui::Slider::new(&mut self.exposure, -10.0..=10.0).step_by(0.1).text("exposure"));
        egui::ComboBox::from_label("tone map").selected_text(self.tone.name()).show_ui(ui, |ui| {
            for t in ToneMap::ALL {
                ui.selectable_value(&mut self.tone, t, t.name());
            }
        });
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.zoom, Zoom::Fit, "Fit");
            ui.selectable_value(&mut self.zoom, Zoom::OneToOne, "1:1");
        });

        ui.separator();
        ui.heading("Output");
        ui.horizontal(|ui| {
            let l = ui.label("File");
            ui.add(egui::TextEdit::singleline(&mut self.output).desired_width(170.0)).labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            if ui.button("Save PNG").clicked() {
                self.save(false);
            }
            if ui.button("Save EXR").clicked() {
                self.save(true);
            }
        });

        ui.separator();
        ui.heading("Stats");
        match &self.snapshot {
            Some(s) => {
                let state = if s.preview {
                    "preview".to_string()
                } else if s.done {
                    "done".to_string()
                } else {
                    "rendering".to_string()
                };
                ui.label(format!("{} x {}, {state}", s.full_width, s.full_height));
                ui.label(format!("{} / {} spp", s.spp, s.target_spp));
                ui.label(format!("{:.1} s, {:.2} Msamples/s", s.elapsed.as_secs_f64(), s.samples_per_second() / 1e6));
                if s.nonfinite > 0 {
                    ui.label(format!("{} NaN/Inf samples discarded", s.nonfinite));
                }
            }
            None => {
                ui.label("no image yet");
            }
        }
        if let Some((x, y, c)) = self.hover {
            ui.label(RichText::new(format!("pixel ({x}, {y}): {:.4} {:.4} {:.4}", c.0[0], c.0[1], c.0[2])).monospace());
        }
    }

    fn log_panel(&mut self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical().stick_to_bottom(true).auto_shrink([false, false]).show(ui, |ui| {
            for (level, msg) in &self.log {
                let color = match level {
                    Level::Info => ui.visuals().text_color(),
                    Level::Warn => Color32::from_rgb(230, 180, 60),
                    Level::Error => Color32::from_rgb(240, 90, 80),
                };
                ui.label(RichText::new(msg).color(color).monospace());
            }
        });
    }

    fn image(&mut self, ui: &mut egui::Ui) {
        if let Some(e) = &self.error {
            ui.label(
                RichText::new(format!("error (showing the last good image): {e}"))
                    .color(Color32::from_rgb(240, 90, 80))
                    .strong(),
            );
        }
        let (Some(tex), Some(s)) = (&self.texture, &self.snapshot) else {
            ui.centered_and_justified(|ui| {
                ui.label(if self.scene_path.is_some() { "loading…" } else { "Import a scene (.xml or .ron)" })
            });
            return;
        };
        let full = egui::vec2(s.full_width as f32, s.full_height as f32);
        let size = match self.zoom {
            Zoom::OneToOne => full / ui.ctx().pixels_per_point(),
            Zoom::Fit => {
                let avail = ui.available_size();
                full * (avail.x / full.x).min(avail.y / full.y).max(1e-3)
            }
        };
        let (id, s) = (tex.id(), s.clone());
        let resp = egui::ScrollArea::both()
            .auto_shrink([false, false])
            .show(ui, |ui| {
                ui.add(egui::Image::new(egui::load::SizedTexture::new(id, size)).sense(egui::Sense::hover()))
            })
            .inner;
        self.hover = resp.hover_pos().and_then(|pos| {
            let rel = (pos - resp.rect.min) / resp.rect.size();
            let (x, y) = ((rel.x * s.width as f32) as i64, (rel.y * s.height as f32) as i64);
            if x < 0 || y < 0 || x >= s.width as i64 || y >= s.height as i64 {
                return None;
            }
            let scale = s.full_width / s.width;
            let c = s.pixels[(y as u32 * s.width + x as u32) as usize];
            Some((x as u32 * scale, y as u32 * scale, c))
        });
    }
}

/// A dropdown of registry `names` that overrides the scene's choice, or
/// (`scene's`) leaves it; true when it changed.
fn override_combo(ui: &mut egui::Ui, label: &str, names: &[String], choice: &mut Option<String>) -> bool {
    let before = choice.clone();
    egui::ComboBox::from_label(label).selected_text(choice.as_deref().unwrap_or("scene's")).show_ui(ui, |ui| {
        ui.selectable_value(choice, None, "scene's");
        for n in names {
            ui.selectable_value(choice, Some(n.clone()), n);
        }
    });
    *choice != before
}

/// A widget for one parameter from its spec; true when it changed.
fn param_widget(ui: &mut egui::Ui, spec: &ParamSpec, params: &mut Params) -> bool {
    let current = params.get(spec.name).cloned().or_else(|| spec.default.clone());
    let mut changed = false;
    ui.horizontal(|ui| {
        let l = ui.label(spec.name).on_hover_text(spec.doc);
        let new = match (spec.kind, current) {
            (ParamKind::String, Some(ParamValue::String(mut s))) if !spec.choices.is_empty() => {
                let before = s.clone();
                egui::ComboBox::from_id_salt(spec.name)
                    .selected_text(s.clone())
                    .show_ui(ui, |ui| {
                        for c in spec.choices {
                            ui.selectable_value(&mut s, c.to_string(), *c);
                        }
                    })
                    .response
                    .labelled_by(l.id);
                (s != before).then_some(ParamValue::String(s))
            }
            (ParamKind::Bool, Some(ParamValue::Bool(mut b))) => {
                ui.checkbox(&mut b, "").labelled_by(l.id).changed().then_some(ParamValue::Bool(b))
            }
            (ParamKind::Int, Some(ParamValue::Int(mut i))) => ui
                .add(ranged(egui::DragValue::new(&mut i), spec))
                .labelled_by(l.id)
                .changed()
                .then_some(ParamValue::Int(i)),
            (ParamKind::Float | ParamKind::FloatTexture, Some(ParamValue::Float(mut x))) => ui
                .add(ranged(egui::DragValue::new(&mut x).speed(0.01), spec))
                .labelled_by(l.id)
                .changed()
                .then_some(ParamValue::Float(x)),
            (ParamKind::Int, Some(ParamValue::Float(x))) => {
                let mut i = x as i64;
                ui.add(ranged(egui::DragValue::new(&mut i), spec))
                    .labelled_by(l.id)
                    .changed()
                    .then_some(ParamValue::Int(i))
            }
            (ParamKind::Float, Some(ParamValue::Int(i))) => {
                let mut x = i as f64;
                ui.add(ranged(egui::DragValue::new(&mut x).speed(0.01), spec))
                    .labelled_by(l.id)
                    .changed()
                    .then_some(ParamValue::Float(x))
            }
            (ParamKind::Rgb | ParamKind::Vector | ParamKind::Spectrum, Some(ParamValue::Rgb(mut c))) => {
                let mut any = false;
                for v in &mut c {
                    any |= ui.add(ranged(egui::DragValue::new(v).speed(0.01), spec)).changed();
                }
                any.then_some(ParamValue::Rgb(c))
            }
            (ParamKind::String, Some(ParamValue::String(mut s))) => {
                let r = ui.add(egui::TextEdit::singleline(&mut s).desired_width(90.0)).labelled_by(l.id);
                // Applied when editing ends, not per keystroke.
                if r.changed() {
                    params.set(spec.name, ParamValue::String(s.clone()), None);
                }
                (r.lost_focus()).then_some(ParamValue::String(s))
            }
            (_, Some(v)) => {
                ui.label(v.to_string());
                None
            }
            (_, None) => {
                ui.label("(required)");
                None
            }
        };
        if let Some(v) = new {
            params.set(spec.name, v, None);
            changed = true;
        }
    });
    changed
}

/// A drag clamped to the spec's declared range (the registry refuses
/// values outside it).
fn ranged<'a>(d: egui::DragValue<'a>, spec: &ParamSpec) -> egui::DragValue<'a> {
    match spec.range {
        Some((lo, hi)) => d.range(lo..=hi),
        None => d,
    }
}

/// Opens the window; returns when it is closed.
pub fn run(path: Option<PathBuf>, registries: Arc<Registries>, overrides: Overrides) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 820.0]).with_title("caustic"),
        ..Default::default()
    };
    eframe::run_native(
        "caustic",
        options,
        Box::new(move |cc| {
            let app = ViewerApp::new(&cc.egui_ctx, path, registries, overrides)?;
            Ok(Box::new(Window(app)))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the viewer window: {e}"))
}

struct Window(ViewerApp);

impl eframe::App for Window {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.0.draw(ui);
    }
}
