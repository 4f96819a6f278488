//! Error-against-time plots (plotters), PNG and SVG: one figure per scene
//! with two log-log panels, relMSE and mean FLIP against wall time, one
//! line per variant. Text is drawn with a font compiled into the binary
//! (egui's Ubuntu Light), so plots look the same on a machine without
//! system fonts.

use caustic_core::error::{Error, Result};
use caustic_scene::image_io::write_atomic;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One rung: wall time in seconds and the errors then.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    pub seconds: f64,
    pub rel_mse: f64,
    pub flip: f64,
}

pub struct Series {
    pub name: String,
    pub points: Vec<Point>,
}

const SIZE: (u32, u32) = (1200, 520);

/// Tableau 10: distinguishable, and the same variant keeps its colour in
/// every scene's figure (series are coloured by position).
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn register_font() -> Result<()> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *DONE.get_or_init(|| register_font_once().is_ok());
    if ok {
        Ok(())
    } else {
        Err(Error::invalid("cannot load the plot font"))
    }
}

fn register_font_once() -> std::result::Result<(), ()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT).map_err(|_| ())
}

/// Writes `base.png` and `base.svg`; returns their paths.
pub fn plot_error_vs_time(base: &Path, title: &str, series: &[Series]) -> Result<[PathBuf; 2]> {
    register_font()?;
    let (png, svg) = (base.with_extension("png"), base.with_extension("svg"));
    let fail = |p: &Path, e: String| Error::image(p, e);

    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    draw(BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area(), title, series).map_err(|e| fail(&png, e))?;
    write_atomic(&png, |tmp| {
        image::save_buffer_with_format(
            tmp,
            &rgb,
            SIZE.0,
            SIZE.1,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| fail(&png, e.to_string()))
    })?;

    let mut text = String::new();
    draw(SVGBackend::with_string(&mut text, SIZE).into_drawing_area(), title, series).map_err(|e| fail(&svg, e))?;
    write_atomic(&svg, |tmp| std::fs::write(tmp, &text).map_err(|e| Error::io(tmp, e)))?;
    Ok([png, svg])
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    series: &[Series],
) -> std::result::Result<(), String> {
    let s = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(s)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(s)?;
    let (left, right) = root.split_horizontally(SIZE.0 / 2);
    panel(&left, "relMSE", series, |p| p.rel_mse)?;
    panel(&right, "mean FLIP", series, |p| p.flip)?;
    root.present().map_err(s)
}

/// A log range covering the positive finite values, padded by a little;
/// a decade around 1e-3..1 when there are none.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return 1e-3..1.0;
    }
    let (lo, hi) = if lo == hi { (lo / 2.0, hi * 2.0) } else { (lo, hi) };
    lo / 1.25..hi * 1.25
}

/// A time axis' label: short enough that the log axis' labels at 1, 2, ...
/// 9, 10, 20 do not run into each other (`{:.2e}` did from 5 s on).
fn tick(v: f64) -> String {
    if (1e-2..1e4).contains(&v) {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    metric: &str,
    series: &[Series],
    value: impl Fn(&Point) -> f64,
) -> std::result::Result<(), String> {
    let s = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let all = || series.iter().flat_map(|s| s.points.iter());
    let x = log_range(all().map(|p| p.seconds));
    let y = log_range(all().map(&value));
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(70)
        .build_cartesian_2d(x.log_scale(), y.log_scale())
        .map_err(s)?;
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc(metric)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .draw()
        .map_err(s)?;
    for (i, ser) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let pts: Vec<(f64, f64)> = ser
            .points
            .iter()
            .map(|p| (p.seconds, value(p)))
            .filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.1.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(s)?
            .label(ser.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled()))).map_err(s)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(s)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plots_are_written_as_png_and_svg() {
        let dir = std::env::temp_dir().join(format!("caustic-plot-{}", std::process::id()));
        let line = |name: &str, k: f64| Series {
            name: name.into(),
            points: (0..5)
                .map(|i| Point {
                    seconds: 0.01 * 2f64.powi(i),
                    rel_mse: k / 2f64.powi(i),
                    flip: 0.3 * k / 1.4f64.powi(i),
                })
                .collect(),
        };
        let [png, svg] =
            plot_error_vs_time(&dir.join("box-error-vs-time"), "box", &[line("path", 1.0), line("path:light", 2.0)])
                .unwrap();
        let img = image::open(&png).unwrap().into_rgb8();
        assert_eq!(img.dimensions(), SIZE);
        // The first series' colour is on the canvas.
        assert!(img.pixels().any(|p| p.0 == [31, 119, 180]));
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("<svg") && text.contains("path:light") && text.contains("relMSE"));
        // A series without positive values does not stop the plot.
        plot_error_vs_time(&dir.join("empty"), "empty", &[Series { name: "x".into(), points: vec![] }]).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn time_labels_are_short() {
        assert_eq!(tick(1.0), "1");
        assert_eq!(tick(20.0), "20");
        assert_eq!(tick(0.5), "0.5");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(3e-3), "3e-3");
    }

    #[test]
    fn log_ranges_cover_the_data() {
        let r = log_range([0.5, 0.0, f64::NAN, 8.0].into_iter());
        assert!(r.start < 0.5 && r.end > 8.0 && r.start > 0.0);
        assert_eq!(log_range(std::iter::empty()), 1e-3..1.0);
    }
}
