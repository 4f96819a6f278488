//! Errors of the library. Every error that comes from user input says where
//! (file, line, column where known) and what was expected.

use std::fmt;
use std::path::{Path, PathBuf};

/// A place in a scene file; `line` and `col` are 1-based, 0 when unknown.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Location {
    pub file: PathBuf,
    pub line: u32,
    pub col: u32,
}

impl Location {
    pub fn new(file: impl Into<PathBuf>, line: u32, col: u32) -> Location {
        Location { file: file.into(), line, col }
    }
    pub fn file(file: impl Into<PathBuf>) -> Location {
        Location { file: file.into(), line: 0, col: 0 }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
            if self.col > 0 {
                write!(f, ":{}", self.col)?;
            }
        }
        Ok(())
    }
}

/// Where a description item was written: metadata for messages, which two
/// descriptions of the same scene in different files need not share (it
/// always compares equal).
#[derive(Clone, Debug, Default)]
pub struct Origin(pub Option<Location>);

impl PartialEq for Origin {
    fn eq(&self, _: &Origin) -> bool {
        true
    }
}

impl Origin {
    pub fn at(loc: Location) -> Origin {
        Origin(Some(loc))
    }
    /// "file:line:col: " or "".
    pub fn prefix(&self) -> String {
        self.0.as_ref().map(|l| format!("{l}: ")).unwrap_or_default()
    }
    pub fn location(&self) -> Location {
        self.0.clone().unwrap_or_default()
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad content at a known place in a file.
    #[error("{loc}: {msg}")]
    Syntax { loc: Location, msg: String },
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {msg}", path.display())]
    Image { path: PathBuf, msg: String },
    #[error("{0}")]
    Invalid(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn at(loc: Location, msg: impl Into<String>) -> Error {
        Error::Syntax { loc, msg: msg.into() }
    }
    pub fn io(path: &Path, source: std::io::Error) -> Error {
        Error::Io { path: path.to_path_buf(), source }
    }
}

/// "; did you mean 'x'?" for the closest of `candidates` to `name`, or an
/// empty string when nothing is close (Jaro-Winkler above 0.7, or a
/// case-insensitive match).
pub fn suggest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let mut best: Option<(&str, f64)> = None;
    for c in candidates {
        let score = if c.eq_ignore_ascii_case(name) { 2.0 } else { strsim::jaro_winkler(name, c) };
        if best.is_none_or(|(_, s)| score > s) {
            best = Some((c, score));
        }
    }
    match best {
        Some((c, s)) if s > 0.7 => format!("; did you mean '{c}'?"),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_pick_the_closest_name() {
        assert_eq!(suggest("lookt", ["eye", "lookat", "up"]), "; did you mean 'lookat'?");
        assert_eq!(suggest("FOVY", ["fovy", "width"]), "; did you mean 'fovy'?");
        assert_eq!(suggest("zzzzzz", ["eye", "up"]), "");
    }

    #[test]
    fn locations_print_as_file_line_col() {
        assert_eq!(Location::new("a.xml", 3, 7).to_string(), "a.xml:3:7");
        assert_eq!(Location::file("a.xml").to_string(), "a.xml");
    }
}
