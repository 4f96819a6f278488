//! The equal-time table: for each scene and time budget T, each variant's
//! relMSE after T seconds and the variant with the lowest.
//!
//! A variant's relMSE at T is interpolated between the two rungs around T
//! linearly in log(time)-log(error) (Monte Carlo error falls as a power of
//! time, a straight line there). Outside its rungs it is extrapolated
//! along the nearest segment by at most a factor [`MAX_EXTRAPOLATION`] in
//! time, so that a time ladder's rungs, which end just after their T,
//! still count; farther out the cell is empty rather than guessed.

use crate::row::Row;

/// How far past its first or last rung a variant's error is extrapolated.
pub const MAX_EXTRAPOLATION: f64 = 1.5;

#[derive(Clone, Debug, PartialEq)]
pub struct EqualTime {
    pub scene: String,
    pub seconds: f64,
    /// (variant, relMSE at `seconds`), in the order the variants ran.
    pub rel_mse: Vec<(String, Option<f64>)>,
    /// The variant with the lowest relMSE, if any had a value.
    pub best: Option<String>,
}

/// relMSE at `t` from (seconds, relMSE) points sorted by time.
pub fn interpolate_log_log(points: &[(f64, f64)], t: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> =
        points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite()).copied().collect();
    let (first, last) = (*pts.first()?, *pts.last()?);
    if t == first.0 || t == last.0 {
        return Some(if t == first.0 { first.1 } else { last.1 });
    }
    if pts.len() < 2 || t < first.0 / MAX_EXTRAPOLATION || t > last.0 * MAX_EXTRAPOLATION {
        return None;
    }
    // The segment containing t, or the end segment nearest to it.
    let i = pts.windows(2).position(|w| t <= w[1].0).unwrap_or(pts.len() - 2);
    let (a, b) = (pts[i], pts[i + 1]);
    if a.0 == b.0 {
        return Some(a.1.min(b.1));
    }
    let f = (t.ln() - a.0.ln()) / (b.0.ln() - a.0.ln());
    Some((a.1.ln() + f * (b.1.ln() - a.1.ln())).exp())
}

/// Scenes and variants in the order they first appear in `rows`.
fn ordered<'a>(rows: &'a [Row], key: impl Fn(&'a Row) -> &'a str) -> Vec<&'a str> {
    let mut v: Vec<&str> = Vec::new();
    for r in rows {
        if !v.contains(&key(r)) {
            v.push(key(r));
        }
    }
    v
}

/// The table at `times` for every scene, or, when `times` is `None`, at the
/// rung times of each scene's first variant (the baseline: "after the time
/// `path` needs for N spp").
pub fn equal_time_table(rows: &[Row], times: Option<&[f64]>) -> Vec<EqualTime> {
    let mut out = Vec::new();
    let variants = ordered(rows, |r| &r.variant);
    for scene in ordered(rows, |r| &r.scene) {
        let curve = |v: &str| -> Vec<(f64, f64)> {
            let mut c: Vec<(f64, f64)> =
                rows.iter().filter(|r| r.scene == scene && r.variant == v).map(|r| (r.seconds, r.rel_mse)).collect();
            c.sort_by(|a, b| a.0.total_cmp(&b.0));
            c
        };
        let ts: Vec<f64> = match times {
            Some(t) => t.to_vec(),
            None => variants.first().map(|v| curve(v).iter().map(|p| p.0).collect()).unwrap_or_default(),
        };
        for &t in &ts {
            let rel_mse: Vec<(String, Option<f64>)> =
                variants.iter().map(|v| (v.to_string(), interpolate_log_log(&curve(v), t))).collect();
            let best = rel_mse
                .iter()
                .filter_map(|(v, e)| e.map(|e| (v, e)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(v, _)| v.clone());
            out.push(EqualTime { scene: scene.to_string(), seconds: t, rel_mse, best });
        }
    }
    out
}

fn cells(t: &EqualTime) -> Vec<String> {
    let mut c = vec![t.scene.clone(), format!("{:.4}", t.seconds)];
    c.extend(t.rel_mse.iter().map(|(_, e)| e.map_or("-".to_string(), |e| format!("{e:.3e}"))));
    c.push(t.best.clone().unwrap_or_else(|| "-".into()));
    c
}

fn header(table: &[EqualTime]) -> Vec<String> {
    let mut h = vec!["scene".to_string(), "time (s)".to_string()];
    if let Some(t) = table.first() {
        h.extend(t.rel_mse.iter().map(|(v, _)| v.clone()));
    }
    h.push("lowest relMSE".into());
    h
}

/// Plain text with aligned columns, for the terminal.
pub fn table_text(table: &[EqualTime]) -> String {
    let mut rows = vec![header(table)];
    rows.extend(table.iter().map(cells));
    let widths: Vec<usize> = (0..rows[0].len()).map(|i| rows.iter().map(|r| r[i].len()).max().unwrap_or(0)).collect();
    let mut s = String::from("relMSE at equal time (interpolated in log-log between rungs)\n");
    for r in rows {
        let line: Vec<String> = r.iter().zip(&widths).map(|(c, w)| format!("{c:<w$}")).collect();
        s += line.join("  ").trim_end();
        s.push('\n');
    }
    s
}

/// A markdown table with the lowest relMSE of each row in bold.
pub fn table_markdown(table: &[EqualTime]) -> String {
    let h = header(table);
    let mut s =
        String::from("relMSE at equal time (interpolated in log-log between rungs; - = no rung near that time)\n\n");
    s += &format!("| {} |\n|{}\n", h.join(" | "), "---|".repeat(h.len()));
    for t in table {
        let mut c = cells(t);
        for (i, (v, _)) in t.rel_mse.iter().enumerate() {
            if t.best.as_ref() == Some(v) {
                c[2 + i] = format!("**{}**", c[2 + i]);
            }
        }
        s += &format!("| {} |\n", c.join(" | "));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(scene: &str, variant: &str, seconds: f64, rel_mse: f64) -> Row {
        Row { scene: scene.into(), variant: variant.into(), seconds, rel_mse, ..Default::default() }
    }

    #[test]
    fn interpolation_is_a_straight_line_in_log_log() {
        // Error 0.1 at 1 s and 0.025 at 4 s: error ~ 1/t, so 0.05 at 2 s.
        let pts = [(1.0, 0.1), (4.0, 0.025)];
        assert!((interpolate_log_log(&pts, 2.0).unwrap() - 0.05).abs() < 1e-12);
        assert_eq!(interpolate_log_log(&pts, 4.0), Some(0.025));
        // Slightly outside: extrapolated along the end segment.
        assert!((interpolate_log_log(&pts, 0.8).unwrap() - 0.125).abs() < 1e-12);
        // Far outside, or from one point: nothing.
        assert_eq!(interpolate_log_log(&pts, 100.0), None);
        assert_eq!(interpolate_log_log(&[(1.0, 0.1)], 1.2), None);
        assert_eq!(interpolate_log_log(&[], 1.0), None);
    }

    #[test]
    fn the_variant_with_lower_error_at_equal_time_wins() {
        // "fast" renders more samples per second but each is noisier: it
        // loses at 1 s (0.1 vs 0.06) ...
        let rows = vec![
            row("box", "fast", 0.5, 0.2),
            row("box", "fast", 2.0, 0.05),
            row("box", "slow", 1.0, 0.06),
            row("box", "slow", 4.0, 0.015),
            row("box", "slow", 16.0, 0.00375),
        ];
        let t = equal_time_table(&rows, Some(&[1.0, 2.0, 100.0]));
        assert_eq!(t.len(), 3);
        assert_eq!(t[0].best.as_deref(), Some("slow"));
        assert!((t[0].rel_mse[0].1.unwrap() - 0.1).abs() < 1e-12);
        // ... and at 2 s (0.05 vs 0.03).
        assert_eq!(t[1].best.as_deref(), Some("slow"));
        assert_eq!(t[2].best, None);
        // Without times: at the first variant's rungs.
        let t = equal_time_table(&rows, None);
        assert_eq!(t.iter().map(|e| e.seconds).collect::<Vec<_>>(), [0.5, 2.0]);
        // At 0.5 s "slow" has no rung near enough; "fast" is the only one.
        assert_eq!(t[0].best.as_deref(), Some("fast"));
        // Flip the speeds: now "fast" wins at 1 s.
        let rows2: Vec<Row> = rows
            .iter()
            .map(|r| Row { rel_mse: if r.variant == "fast" { r.rel_mse * 0.1 } else { r.rel_mse }, ..r.clone() })
            .collect();
        assert_eq!(equal_time_table(&rows2, Some(&[1.0]))[0].best.as_deref(), Some("fast"));
    }

    #[test]
    fn tables_show_every_variant_and_mark_the_best() {
        let rows = vec![
            row("box", "a", 1.0, 0.2),
            row("box", "a", 2.0, 0.1),
            row("box", "b", 1.0, 0.05),
            row("box", "b", 2.0, 0.02),
        ];
        let t = equal_time_table(&rows, None);
        let md = table_markdown(&t);
        assert!(md.contains("| scene | time (s) | a | b | lowest relMSE |"), "{md}");
        assert!(md.contains("| box | 1.0000 | 2.000e-1 | **5.000e-2** | b |"), "{md}");
        let txt = table_text(&t);
        assert!(txt.lines().nth(1).unwrap().starts_with("scene"), "{txt}");
        assert_eq!(txt.lines().count(), 4);
    }
}
