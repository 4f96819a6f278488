//! Where plugins are found: the folders whose libraries are loaded at
//! start-up, and bare names (`--plugin oren_nayar`) resolved to files.

use std::path::{Path, PathBuf};

/// The folders whose libraries are all plugins to load at start-up, in
/// order (see the module docs). Folders that do not exist are included;
/// [`plugin_files`] of them is empty.
pub fn search_paths() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::env::var_os("CAUSTIC_PLUGIN_PATH")
        .map(|v| std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()).collect())
        .unwrap_or_default();
    if let Some(exe_dir) = exe_dir() {
        dirs.push(exe_dir.join("plugins"));
    }
    if let Some(data) = data_dir() {
        dirs.push(data.join("caustic").join("plugins"));
    }
    dirs
}

fn exe_dir() -> Option<PathBuf> {
    std::env::current_exe().ok()?.parent().map(Path::to_path_buf)
}

fn data_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    if cfg!(windows) {
        var("APPDATA")
    } else {
        var("XDG_DATA_HOME").or_else(|| var("HOME").map(|h| h.join(".local").join("share")))
    }
}

/// The shared libraries in `dir`, sorted; empty when it does not exist.
pub fn plugin_files(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut files: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.is_file()
                && p.file_name().and_then(|f| f.to_str()).is_some_and(|f| {
                    f.starts_with(std::env::consts::DLL_PREFIX) && f.ends_with(std::env::consts::DLL_SUFFIX)
                })
        })
        .collect();
    files.sort();
    files
}

/// A plugin given by name (`oren_nayar`): the first `liboren_nayar.so` in
/// [`search_paths`], then in the executable's own folder.
pub fn find_plugin(name: &str) -> Option<PathBuf> {
    let file = format!("{}{name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    search_paths().into_iter().chain(exe_dir()).map(|d| d.join(&file)).find(|p| p.is_file())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn search_paths_start_with_the_environment_variable() {
        // Read only: tests run in parallel and must not set variables.
        let dirs = search_paths();
        if let Some(v) = std::env::var_os("CAUSTIC_PLUGIN_PATH") {
            let first: Vec<PathBuf> = std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()).collect();
            assert_eq!(dirs[..first.len()], first[..]);
        }
        assert!(dirs.iter().any(|d| d.ends_with("plugins")));
        assert!(plugin_files(Path::new("/nonexistent/caustic")).is_empty());
    }
}
