//! Errors of the library: a kind, an optional place in a scene file, and a
//! message. Every error that comes from user input says where (file, line,
//! column where known) and what was expected; the command line prints
//! `file:line:col: message` and exits non-zero.
//!
//! Layers add what they know as an error travels up: [`Error::or_at`] puts
//! a location on an error that has none (a registry factory does not know
//! where its parameters were written; the scene build does), and
//! [`Error::context`] prefixes what was being made ("material 'wood'").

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
    /// No file: a location that says nothing.
    pub fn is_unknown(&self) -> bool {
        self.file.as_os_str().is_empty()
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

/// What went wrong, for callers that react to it (tests, the viewer, the
/// reload loop); the message says it for people.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// Malformed text: XML, RON, OBJ, MTL syntax.
    Syntax,
    /// A name that is not registered or not defined (a BxDF type, a
    /// texture, a material); the message suggests the closest one.
    UnknownName,
    /// A parameter the entry does not declare.
    UnknownParameter,
    /// A parameter of the wrong type, out of its range, or not one of its
    /// choices.
    BadValue,
    /// A required parameter or element is absent.
    Missing,
    /// The same name defined twice.
    Duplicate,
    /// Reading or writing a file failed.
    Io,
    /// An image could not be decoded or encoded.
    Image,
    /// A plugin could not be loaded, or panicked while making something.
    Plugin,
    /// Input beyond a hard limit (file size, image size, nesting depth).
    Limit,
    /// Anything else that is wrong with the input.
    Invalid,
}

#[derive(Debug)]
pub struct Error {
    kind: ErrorKind,
    location: Option<Location>,
    message: String,
    source: Option<Box<dyn std::error::Error + Send + Sync + 'static>>,
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Error {
        Error { kind, location: None, message: message.into(), source: None }
    }
    /// Bad content at a known place in a file.
    pub fn at(loc: Location, message: impl Into<String>) -> Error {
        Error::new(ErrorKind::Syntax, message).or_at(loc)
    }
    pub fn invalid(message: impl Into<String>) -> Error {
        Error::new(ErrorKind::Invalid, message)
    }
    pub fn io(path: &Path, source: std::io::Error) -> Error {
        let message = source.to_string();
        Error { kind: ErrorKind::Io, location: Some(Location::file(path)), message, source: Some(Box::new(source)) }
    }
    pub fn image(path: &Path, message: impl Into<String>) -> Error {
        Error::new(ErrorKind::Image, message).or_at(Location::file(path))
    }

    pub fn kind(&self) -> ErrorKind {
        self.kind
    }
    pub fn location(&self) -> Option<&Location> {
        self.location.as_ref()
    }
    /// The message without the location.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// The same error of another kind.
    pub fn with_kind(mut self, kind: ErrorKind) -> Error {
        self.kind = kind;
        self
    }
    /// Puts `loc` on an error that has no (known) location yet.
    pub fn or_at(mut self, loc: Location) -> Error {
        if self.location.as_ref().is_none_or(Location::is_unknown) && !loc.is_unknown() {
            self.location = Some(loc);
        }
        self
    }
    /// Prefixes the message with what was being done: "material 'wood'".
    pub fn context(mut self, what: impl fmt::Display) -> Error {
        self.message = format!("{what}: {}", self.message);
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Some(l) if !l.is_unknown() => write!(f, "{l}: {}", self.message),
            _ => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.source.as_deref().map(|e| e as &(dyn std::error::Error + 'static))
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

    #[test]
    fn errors_keep_the_first_known_location_and_gather_context() {
        let e = Error::new(ErrorKind::BadValue, "eta -1 must be positive").context("material 'glass'");
        assert_eq!(e.to_string(), "material 'glass': eta -1 must be positive");
        let e = e.or_at(Location::new("s.ron", 4, 9)).or_at(Location::new("other.ron", 1, 1));
        assert_eq!(e.to_string(), "s.ron:4:9: material 'glass': eta -1 must be positive");
        assert_eq!((e.kind(), e.location().map(|l| l.line)), (ErrorKind::BadValue, Some(4)));
        let io = Error::io(Path::new("x.obj"), std::io::Error::new(std::io::ErrorKind::NotFound, "gone"));
        assert_eq!((io.kind(), io.to_string()), (ErrorKind::Io, "x.obj: gone".to_string()));
        assert!(std::error::Error::source(&io).is_some());
    }
}
