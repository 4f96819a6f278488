//! An edit storm under both live front ends (the viewer's session and
//! `caustic render --watch`): valid and broken saves of a scene's XML, OBJ
//! and MTL, hundreds a second, must end in the image of the last valid
//! files, bit for bit, with memory flat. `caustic storm` runs the issue's
//! 1,000 saves in 10 s; this is a shorter one. Its own test binary, so the
//! session's resident memory is this storm's alone.

use caustic::bench::storm::{run, Front, StormOptions};
use std::path::PathBuf;

#[test]
fn an_edit_storm_ends_in_the_render_of_the_last_valid_files() {
    let opts = StormOptions {
        saves: 300,
        seconds: 3.0,
        seed: 3,
        exe: Some(PathBuf::from(env!("CARGO_BIN_EXE_caustic"))),
        ..Default::default()
    };
    for front in [Front::Session, Front::Watch] {
        let r = run(front, &opts);
        eprintln!("{}: {r}", front.name());
        assert!(r.passed(), "{}: {r}", front.name());
        assert_eq!(r.saves, 300);
        // The storm was a storm: broken saves, some loads failed, several
        // renders; and the files did change under the session.
        assert!(r.broken > 30 && r.split > 30 && r.renamed > 30, "{r}");
        assert!(r.renders >= 3, "{}: {r}", front.name());
    }
}
