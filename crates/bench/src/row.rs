//! One measured rung, and the CSV `caustic bench` writes of them.

/// One rung of one variant on one scene: a row of `bench.csv`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Row {
    /// The scene file's stem (made unique within the run).
    pub scene: String,
    pub variant: String,
    /// 0-based position in the ladder.
    pub rung: usize,
    pub spp: u32,
    /// Wall time of the passes up to this rung, metrics excluded.
    pub seconds: f64,
    pub samples_per_second: f64,
    pub rays_per_second: f64,
    /// NaN/Inf samples discarded up to this rung.
    pub nonfinite: u64,
    pub rel_mse: f64,
    pub rmse: f64,
    pub mae: f64,
    pub flip: f64,
}

pub(crate) const CSV_HEADER: &str =
    "scene,variant,rung,spp,seconds,samples_per_second,rays_per_second,nonfinite,rel_mse,rmse,mae,flip";

pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

pub(crate) fn csv_text(rows: &[Row]) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    for r in rows {
        s += &format!(
            "{},{},{},{},{:.6},{:.1},{:.1},{},{:.6e},{:.6e},{:.6e},{:.6}\n",
            csv_field(&r.scene),
            csv_field(&r.variant),
            r.rung,
            r.spp,
            r.seconds,
            r.samples_per_second,
            r.rays_per_second,
            r.nonfinite,
            r.rel_mse,
            r.rmse,
            r.mae,
            r.flip
        );
    }
    s
}
