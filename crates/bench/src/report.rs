//! What a bench run leaves: `bench.csv`, the error-against-time plots per
//! scene, and the equal-time table.

use crate::equal_time::{equal_time_table, table_markdown, table_text, EqualTime};
use crate::plot::{plot_error_vs_time, Point, Series};
use crate::row::{csv_text, Row};
use crate::settings::{BenchSettings, Ladder};
use caustic_core::error::{Error, Result};
use caustic_scene::image_io::write_atomic;
use std::path::PathBuf;

pub struct BenchReport {
    pub rows: Vec<Row>,
    pub csv: PathBuf,
    /// PNG and SVG per scene.
    pub plots: Vec<PathBuf>,
    pub equal_time: Vec<EqualTime>,
    /// The equal-time table as text for the terminal (also in `table_markdown`).
    pub table_text: String,
    pub table_markdown: PathBuf,
    /// The reference used for each scene, in order.
    pub references: Vec<PathBuf>,
    pub notes: Vec<String>,
    /// Stopped by `cancel`: the outputs hold the rungs finished before.
    pub cancelled: bool,
}

pub(crate) fn write_outputs(
    settings: &BenchSettings,
    ladder: &Ladder,
    scenes: &[(&str, (u32, u32))],
    rows: Vec<Row>,
    references: Vec<PathBuf>,
    notes: Vec<String>,
    cancelled: bool,
) -> Result<BenchReport> {
    let dir = &settings.out_dir;
    let csv = dir.join("bench.csv");
    write_atomic(&csv, |tmp| std::fs::write(tmp, csv_text(&rows)).map_err(|e| Error::io(tmp, e)))?;

    let mut plots = Vec::new();
    for &(label, (w, h)) in scenes {
        let series: Vec<Series> = settings
            .variants
            .iter()
            .map(|v| Series {
                name: v.name.clone(),
                points: rows
                    .iter()
                    .filter(|r| r.scene == label && r.variant == v.name)
                    .map(|r| Point { seconds: r.seconds, rel_mse: r.rel_mse, flip: r.flip })
                    .collect(),
            })
            .collect();
        let title = format!("{label}: error against time, {w}x{h}");
        plots.extend(plot_error_vs_time(&dir.join(format!("{label}-error-vs-time")), &title, &series)?);
    }

    let times = match ladder {
        Ladder::Seconds(t) => Some(t.as_slice()),
        Ladder::Spp(_) => None,
    };
    let equal_time = equal_time_table(&rows, times);
    let md_path = dir.join("equal-time.md");
    let md = format!("# Equal-time relMSE\n\n{}", table_markdown(&equal_time));
    write_atomic(&md_path, |tmp| std::fs::write(tmp, &md).map_err(|e| Error::io(tmp, e)))?;
    Ok(BenchReport {
        table_text: table_text(&equal_time),
        rows,
        csv,
        plots,
        equal_time,
        table_markdown: md_path,
        references,
        notes,
        cancelled,
    })
}
