//! The route-description benchmark: descriptions on a floor plan, each with the chair's start
//! and the place it means (or `"none"`: the description must give no target), read from TOML:
//!
//! ```toml
//! [[description]]
//! start = [10.0, 19.5, -90.0]   # x, y (m), heading (deg) on the map
//! text = "leave the room, turn left, take the first door on the left"
//! expect = "room 1.03"          # a room or region (the target inside it) or a place (within 1.5 m)
//! ```

use super::{parse, DescriptionError, Interpretation, Interpreter};
use crate::annotation::inside;
use crate::route_graph::{dist, RouteGraph};
use rolland_chair::ConfigError;
use std::path::Path;

/// A target within this distance of the place expected is right, m.
pub const PLACE_TOLERANCE_M: f64 = 1.5;
/// `expect` of a description that must give no target.
pub const NONE: &str = "none";

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub start: [f64; 3],
    pub text: String,
    pub expect: String,
}

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    description: Vec<Case>,
}

/// Reads the benchmark; every `expect` must name a place, room or region of `graph` (or be
/// `"none"`), every start be finite.
pub fn load(path: &Path, graph: &RouteGraph) -> Result<Vec<Case>, ConfigError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: p.clone(),
        source,
    })?;
    let file: File = toml::from_str(&text).map_err(|e| ConfigError::Parse {
        path: p.clone(),
        message: e.to_string(),
    })?;
    for (i, c) in file.description.iter().enumerate() {
        let invalid = |field: &str, message: String| ConfigError::Invalid {
            path: p.clone(),
            field: format!("description[{i}].{field}"),
            message,
        };
        if !c.start.iter().all(|v| v.is_finite()) {
            return Err(invalid("start", format!("{:?} is not finite", c.start)));
        }
        if c.expect != NONE && graph.knows(&c.expect).is_err() {
            return Err(invalid(
                "expect",
                format!("no place or region named `{}`", c.expect),
            ));
        }
    }
    Ok(file.description)
}

/// One description interpreted from its start.
pub fn run(interpreter: &Interpreter, c: &Case) -> Result<Interpretation, DescriptionError> {
    let start = [c.start[0], c.start[1], c.start[2].to_radians()];
    interpreter.interpret(start, &parse(&c.text)?)
}

/// Whether the outcome is the one the case expects: a target in its room or region or near
/// its place, or no target for `"none"`.
pub fn correct(
    graph: &RouteGraph,
    c: &Case,
    outcome: &Result<Interpretation, DescriptionError>,
) -> bool {
    let a = &graph.annotations;
    let Ok(i) = outcome else {
        return c.expect == NONE;
    };
    let at = [i.target[0], i.target[1]];
    if let Some(r) = a.regions.iter().find(|r| r.name == c.expect) {
        return inside(&r.polygon, at);
    }
    a.places
        .iter()
        .find(|p| p.name == c.expect)
        .is_some_and(|p| dist(p.at, at) <= PLACE_TOLERANCE_M)
}
