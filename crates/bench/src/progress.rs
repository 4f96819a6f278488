//! What a bench run reports while it runs, to one callback.

use crate::row::Row;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WorkUnit {
    Samples,
    Milliseconds,
}

#[derive(Debug)]
pub enum ProgressEvent<'a> {
    /// A phase begins ("references" or "ladders"): reset the bar to `total`.
    Phase { name: &'a str, total: u64, unit: WorkUnit },
    /// The next scene x variant (variant "reference" for a reference render).
    Step { scene: &'a str, variant: &'a str },
    /// Work done since the last event, in the phase's unit.
    Advance(u64),
    /// A rung was measured.
    Rung(&'a Row),
    /// Something the user should read (a reused cache, a downsampled reference).
    Note(&'a str),
}

pub type Progress<'a> = &'a (dyn Fn(ProgressEvent) + Sync);
