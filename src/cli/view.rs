//! `caustic view`: the egui viewer on a live session.

use anyhow::Result;
use std::path::PathBuf;

pub fn run(scene: Option<PathBuf>, size: Option<(u32, u32)>, plugins: &[PathBuf]) -> Result<i32> {
    #[cfg(feature = "viewer")]
    {
        let registries = std::sync::Arc::new(super::registries(plugins)?);
        caustic::viewer::run(scene, registries, caustic::reload::Overrides { size, ..Default::default() })?;
        Ok(0)
    }
    #[cfg(not(feature = "viewer"))]
    {
        let _ = (scene, size, plugins);
        anyhow::bail!("this caustic was built without the viewer (cargo feature \"viewer\"); `caustic render --watch` re-renders without a window")
    }
}
