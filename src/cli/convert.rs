//! `caustic convert IN OUT`: any scene we read, written as the RON DSL.

use anyhow::{bail, Result};
use caustic::image_io::write_atomic;
use caustic::scene::{read_desc_with, ReadOptions};
use std::path::Path;

pub fn run(input: &Path, output: &Path, defines: &[String]) -> Result<i32> {
    if output.extension().and_then(|e| e.to_str()) != Some("ron") {
        bail!("{}: the output of convert is a .ron file", output.display());
    }
    let options = ReadOptions { defines: caustic::scene::mitsuba::parse_defines(defines)? };
    let desc = read_desc_with(input, &options)?;
    let text = caustic::scene::ron::write_ron(&desc)?;
    let header = format!("// Converted by `caustic convert` from {}\n", input.display());
    write_atomic(output, |tmp| {
        std::fs::write(tmp, format!("{header}{text}\n")).map_err(|e| caustic::Error::io(tmp, e))
    })?;
    eprintln!("{} -> {}", input.display(), output.display());
    Ok(0)
}
