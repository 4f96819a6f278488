//! The report: one row per measured check and input, printed as a table.

use super::Check;
use std::fmt;
use std::time::Duration;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Pass,
    Fail,
    /// Not run (missing data); says why in the message.
    Skip,
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(match self {
            Status::Pass => "ok",
            Status::Fail => "FAILED",
            Status::Skip => "skipped",
        })
    }
}

/// One measured line of the report. `measured` and `bound` are display
/// text (values of different checks have different units).
#[derive(Clone, Debug)]
pub struct Row {
    pub check: Check,
    /// The scene or input the row is about.
    pub input: String,
    pub measured: String,
    pub bound: String,
    pub status: Status,
    pub message: String,
    pub elapsed: Duration,
}

impl Row {
    pub fn new(
        check: Check,
        input: impl Into<String>,
        pass: bool,
        measured: impl Into<String>,
        bound: impl Into<String>,
        message: impl Into<String>,
    ) -> Row {
        Row {
            check,
            input: input.into(),
            measured: measured.into(),
            bound: bound.into(),
            status: if pass { Status::Pass } else { Status::Fail },
            message: message.into(),
            elapsed: Duration::ZERO,
        }
    }

    pub fn skip(check: Check, input: impl Into<String>, why: impl Into<String>) -> Row {
        Row { status: Status::Skip, ..Row::new(check, input, true, "-", "-", why) }
    }

    /// A row for something that could not be measured at all.
    pub fn error(check: Check, input: impl Into<String>, why: impl Into<String>) -> Row {
        Row::new(check, input, false, "-", "-", why)
    }

    pub fn passed(&self) -> bool {
        self.status != Status::Fail
    }
}

impl fmt::Display for Row {
    /// One self-contained line (for progress output, where the table's
    /// column widths are not known yet).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:<7} {} / {}: {} (bound {}) in {:.1}s: {}",
            self.status.to_string(),
            self.check.name(),
            self.input,
            self.measured,
            self.bound,
            self.elapsed.as_secs_f64(),
            self.message
        )
    }
}

#[derive(Clone, Debug, Default)]
pub struct StressReport {
    pub rows: Vec<Row>,
    pub elapsed: Duration,
}

impl StressReport {
    /// No row failed (skipped rows do not fail the report).
    pub fn passed(&self) -> bool {
        self.rows.iter().all(Row::passed)
    }

    pub fn failures(&self) -> impl Iterator<Item = &Row> {
        self.rows.iter().filter(|r| r.status == Status::Fail)
    }
}

impl fmt::Display for StressReport {
    /// An aligned table, one line per row, and a summary line.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let head = ["check", "input", "measured", "bound", "result", "time"];
        let cells: Vec<[String; 6]> = self
            .rows
            .iter()
            .map(|r| {
                [
                    r.check.name().to_string(),
                    r.input.clone(),
                    r.measured.clone(),
                    r.bound.clone(),
                    r.status.to_string(),
                    format!("{:.1}s", r.elapsed.as_secs_f64()),
                ]
            })
            .collect();
        let mut w = head.map(str::len);
        for c in &cells {
            for i in 0..6 {
                w[i] = w[i].max(c[i].chars().count());
            }
        }
        let line = |f: &mut fmt::Formatter<'_>, c: &[&str; 6], msg: &str| -> fmt::Result {
            for i in 0..6 {
                write!(f, "{:<width$}  ", c[i], width = w[i])?;
            }
            writeln!(f, "{msg}")
        };
        line(f, &head, "message")?;
        for (r, c) in self.rows.iter().zip(&cells) {
            line(f, &[&c[0], &c[1], &c[2], &c[3], &c[4], &c[5]], &r.message)?;
        }
        let count = |s: Status| self.rows.iter().filter(|r| r.status == s).count();
        write!(
            f,
            "{} checks: {} ok, {} failed, {} skipped, in {:.1}s",
            self.rows.len(),
            count(Status::Pass),
            count(Status::Fail),
            count(Status::Skip),
            self.elapsed.as_secs_f64()
        )
    }
}
