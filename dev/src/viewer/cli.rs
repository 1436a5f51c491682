//! The viewer's command line: which scene, the view's size, and the options the tests use
//! (`--frames`, `--screenshot`, `--window-screenshot`, `--compare`).

use super::ViewerState;
use super::window::{WindowOptions, run};
use crate::scene_file::SceneFile;
use std::path::PathBuf;

/// The viewer's options.
pub const OPTS: &[crate::args::Opt] = &[
    crate::args::Opt {
        name: "--scene",
        takes_value: true,
        help: "a scene file (NAME_scene.json) to view",
    },
    crate::args::Opt {
        name: "--paper",
        takes_value: true,
        help: "one of the paper's scenes: sphere, sculpture, spotlights, boxes, robot (default sphere)",
    },
    crate::args::Opt {
        name: "--width",
        takes_value: true,
        help: "view width (default 480)",
    },
    crate::args::Opt {
        name: "--height",
        takes_value: true,
        help: "view height (default 360)",
    },
    crate::args::Opt {
        name: "--frames",
        takes_value: true,
        help: "quit after this many frames of an up-to-date view",
    },
    crate::args::Opt {
        name: "--screenshot",
        takes_value: true,
        help: "with --frames: write the view as shown in the window to this PNG",
    },
    crate::args::Opt {
        name: "--compare",
        takes_value: false,
        help: "start with \"compare with reference\" on",
    },
    crate::args::Opt {
        name: "--window-screenshot",
        takes_value: true,
        help: "with --frames: write the whole window to this PNG",
    },
    crate::args::Opt {
        name: "--out",
        takes_value: true,
        help: "where P writes PNG, EXR and the scene file (default out/viewer)",
    },
];

/// The viewer's whole run from its command line (program name first): `Ok(false)` when only
/// `--help` was asked for.
pub fn viewer_main(argv: &[String]) -> Result<bool, String> {
    let Some(args) = crate::args::Args::parse_from(argv, OPTS)? else {
        println!("{}", crate::args::usage(&argv[0], OPTS));
        return Ok(false);
    };
    let get = |name: &str| args.has(name).then(|| args.value(name, String::new()));
    let num = |name: &str, default: u32| -> Result<u32, String> {
        get(name).map_or(Ok(default), |v| {
            v.parse()
                .map_err(|_| format!("{name}: not a number: {v:?}"))
        })
    };
    let size = (num("--width", 480)?, num("--height", 360)?);
    if !(16..=4096).contains(&size.0) || !(16..=4096).contains(&size.1) {
        return Err(format!(
            "the view must be 16..=4096 pixels a side, got {}×{}",
            size.0, size.1
        ));
    }
    let scene = match (get("--scene"), get("--paper")) {
        (Some(_), Some(_)) => return Err("give --scene or --paper, not both".into()),
        (Some(file), None) => SceneFile::read(std::path::Path::new(&file))?,
        (None, paper) => {
            crate::scene_file::paper_scene(paper.as_deref().unwrap_or("sphere"), size)?
        }
    };
    let frames = get("--frames").map(|_| num("--frames", 1)).transpose()?;
    let screenshot = get("--screenshot").map(PathBuf::from);
    if (screenshot.is_some() || args.has("--window-screenshot")) && frames.is_none() {
        return Err("--screenshot and --window-screenshot need --frames".into());
    }
    run(WindowOptions {
        state: ViewerState::new(scene, size),
        frames: frames.map(|n| n.max(1)),
        screenshot,
        window_screenshot: get("--window-screenshot").map(PathBuf::from),
        compare: args.flag("--compare"),
        out: PathBuf::from(get("--out").unwrap_or_else(|| "out/viewer".into())),
    })?;
    Ok(true)
}
