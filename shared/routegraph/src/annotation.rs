//! The annotation of a floor plan (YAML): the map it annotates, its rooms and regions
//! (polygons), its doors and its named places — what the topological layer and `goto` need.
//!
//! ```yaml
//! map: office.yaml          # a ROS map_server map, relative to this file
//! # builtin: office         # … or a built-in world (exactly one of the two)
//! regions:
//!   - name: corridor
//!     kind: region          # room | region
//!     polygon: [[0.1, 5.0], [23.9, 5.0], [23.9, 7.0], [0.1, 7.0]]
//! doors:
//!   - name: door 1.01
//!     at: [2.9, 7.05]        # its centre, m
//!     width_m: 0.8
//! places:
//!   - name: kitchen
//!     at: [3.0, 9.5]
//!     heading_deg: 90        # optional: the heading to arrive with
//! ```

use rolland_chair::ConfigError;
use rolland_world::{builtin_world, load_ros_map, OccupancyMap};
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RegionKind {
    Room,
    Region,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Region {
    pub name: String,
    pub kind: RegionKind,
    pub polygon: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Door {
    pub name: String,
    pub at: [f64; 2],
    pub width_m: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NamedPlace {
    pub name: String,
    pub at: [f64; 2],
    #[serde(default)]
    pub heading_deg: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Annotations {
    #[serde(default)]
    pub map: Option<String>,
    #[serde(default)]
    pub builtin: Option<String>,
    #[serde(default)]
    pub regions: Vec<Region>,
    #[serde(default)]
    pub doors: Vec<Door>,
    #[serde(default)]
    pub places: Vec<NamedPlace>,
}

impl Annotations {
    /// Parses and checks `text` (from `path`, for the messages) without loading the map.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let p = path.display().to_string();
        let a: Annotations = serde_yaml::from_str(text).map_err(|e| ConfigError::Parse {
            path: p.clone(),
            message: e.to_string(),
        })?;
        a.check().map_err(|(field, message)| ConfigError::Invalid {
            path: p,
            field,
            message,
        })?;
        Ok(a)
    }

    /// The annotations a built-in world brings (`scenarios/maps/<name>.annotations.yaml`).
    pub fn builtin(world: &str) -> Option<Self> {
        let text = match world {
            "office" => include_str!("../../../scenarios/maps/office.annotations.yaml"),
            "building" => include_str!("../../../scenarios/maps/building.annotations.yaml"),
            _ => return None,
        };
        let path = format!("scenarios/maps/{world}.annotations.yaml");
        Self::parse(text, Path::new(&path)).ok()
    }

    /// The annotations of a scenario's world: the file it names (its places checked on
    /// `map`, the world the scenario loaded), else the built-in world's own, else none.
    pub fn of_scenario(
        scenario: &rolland_world::scenario::Scenario,
        map: &OccupancyMap,
    ) -> Result<Option<Self>, ConfigError> {
        let Some(path) = scenario.annotations_path() else {
            return Ok(scenario.world.builtin.as_deref().and_then(Self::builtin));
        };
        let p = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|source| ConfigError::Read {
            path: p.clone(),
            source,
        })?;
        let a = Self::parse(&text, &path)?;
        a.check_on(map, &p)?;
        Ok(Some(a))
    }

    /// Every place on the free floor of `map`.
    fn check_on(&self, map: &OccupancyMap, path: &str) -> Result<(), ConfigError> {
        for (i, place) in self.places.iter().enumerate() {
            let [x, y] = place.at;
            if map.is_occupied(x, y) || map.distance_at(x, y) <= 0.0 {
                return Err(ConfigError::Invalid {
                    path: path.into(),
                    field: format!("places[{i}].at"),
                    message: format!(
                        "`{}` at ({x}, {y}) is not on the map's free floor",
                        place.name
                    ),
                });
            }
        }
        Ok(())
    }

    /// Reads, parses and checks the file, and loads the map it names; every place must lie on
    /// the map's free floor.
    pub fn load(path: &Path) -> Result<(Self, OccupancyMap), ConfigError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: p.clone(),
            source,
        })?;
        let a = Self::parse(&text, path)?;
        let invalid = |field: &str, message: String| ConfigError::Invalid {
            path: p.clone(),
            field: field.into(),
            message,
        };
        let map = match (&a.map, &a.builtin) {
            (Some(m), None) => {
                let file = path.parent().unwrap_or(Path::new(".")).join(m);
                load_ros_map(&file).map_err(|e| invalid("map", e.to_string()))?
            }
            (None, Some(b)) => builtin_world(b)
                .ok_or_else(|| invalid("builtin", format!("no built-in world `{b}`")))?,
            _ => {
                return Err(invalid(
                    "map",
                    "give exactly one of `map` or `builtin`".into(),
                ))
            }
        };
        a.check_on(&map, &p)?;
        Ok((a, map))
    }

    /// The field and message of the first thing wrong.
    pub(crate) fn check(&self) -> Result<(), (String, String)> {
        let mut names = std::collections::BTreeSet::new();
        let mut unique = |field: String, name: &str| {
            if name.trim().is_empty() {
                return Err((field, "a name must not be empty".into()));
            }
            if name.len() > rolland_messages::NAME_LEN {
                let m = format!(
                    "`{name}` is longer than {} bytes (names travel in messages)",
                    rolland_messages::NAME_LEN
                );
                return Err((field, m));
            }
            match names.insert(name.to_string()) {
                true => Ok(()),
                false => Err((field, format!("`{name}` is named twice"))),
            }
        };
        let finite = |field: String, v: &[f64]| match v.iter().all(|x| x.is_finite()) {
            true => Ok(()),
            false => Err((field, "must be finite numbers".into())),
        };
        for (i, r) in self.regions.iter().enumerate() {
            unique(format!("regions[{i}].name"), &r.name)?;
            if r.polygon.len() < 3 {
                let field = format!("regions[{i}].polygon");
                return Err((field, "a polygon needs at least 3 corners".into()));
            }
            finite(format!("regions[{i}].polygon"), r.polygon.as_flattened())?;
        }
        for (i, d) in self.doors.iter().enumerate() {
            unique(format!("doors[{i}].name"), &d.name)?;
            finite(format!("doors[{i}].at"), &d.at)?;
            if !(d.width_m.is_finite() && d.width_m > 0.0) {
                return Err((
                    format!("doors[{i}].width_m"),
                    "must be a width > 0 m".into(),
                ));
            }
        }
        for (i, p) in self.places.iter().enumerate() {
            unique(format!("places[{i}].name"), &p.name)?;
            finite(format!("places[{i}].at"), &p.at)?;
            if let Some(h) = p.heading_deg {
                finite(format!("places[{i}].heading_deg"), &[h])?;
            }
        }
        Ok(())
    }

    /// The region whose polygon holds `at`, if any (the first in the file).
    pub fn region_of(&self, at: [f64; 2]) -> Option<usize> {
        self.regions.iter().position(|r| inside(&r.polygon, at))
    }
}

/// The annotation file's text with `place` added to its `places:` list as one more line,
/// so that its comments and layout stay as written; `None` when the file's layout is not one
/// this edit knows (the caller then writes the whole file from the parsed annotations).
pub fn with_place(text: &str, place: &NamedPlace) -> Option<String> {
    let name = serde_json::to_string(&place.name).ok()?;
    let [x, y] = place.at;
    let heading = place
        .heading_deg
        .map_or(String::new(), |h| format!(", heading_deg: {h:.1}"));
    let entry = format!("- {{name: {name}, at: [{x:.3}, {y:.3}]{heading}}}");
    let lines: Vec<&str> = text.lines().collect();
    let top_level = |l: &str| !l.is_empty() && !l.starts_with([' ', '\t', '-', '#']);
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    match lines.iter().position(|l| l.starts_with("places:")) {
        None => out.extend(["places:".to_string(), format!("  {entry}")]),
        Some(k) if lines[k].trim_end() == "places: []" => {
            out[k] = "places:".into();
            out.insert(k + 1, format!("  {entry}"));
        }
        Some(k) if lines[k].trim_end() != "places:" => return None,
        Some(k) => {
            let end = (k + 1..lines.len())
                .find(|&i| top_level(lines[i]))
                .unwrap_or(lines.len());
            let last = (k + 1..end).rev().find(|&i| !lines[i].trim().is_empty());
            let first = (k + 1..end).find(|&i| lines[i].trim_start().starts_with('-'));
            let indent = first.map_or("  ", |i| {
                let l = lines[i];
                &l[..l.len() - l.trim_start().len()]
            });
            out.insert(last.map_or(k + 1, |i| i + 1), format!("{indent}{entry}"));
        }
    }
    Some(out.join("\n") + "\n")
}

/// Whether `p` is inside `polygon` (even–odd rule).
pub use rolland_chair::plane::point_in_polygon as inside;

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Annotations, String> {
        Annotations::parse(text, Path::new("floor.annotations.yaml")).map_err(|e| e.to_string())
    }

    #[test]
    fn a_named_place_is_added_to_the_files_places_keeping_its_comments() {
        let spot = NamedPlace {
            name: "Anna's \"desk\"".into(),
            at: [3.25, 9.5],
            heading_deg: Some(-90.0),
        };
        let file = "builtin: office\n# the rooms\nregions: []\nplaces:\n  # by hand\n  - {name: kitchen, at: [20, 3.5]}\n  - name: lift\n    at: [23.2, 6.0]\n\ndoors: []\n";
        let text = with_place(file, &spot).unwrap();
        assert!(
            text.contains("# the rooms") && text.contains("# by hand"),
            "{text}"
        );
        let a = parse(&text).unwrap();
        let names: Vec<_> = a.places.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["kitchen", "lift", "Anna's \"desk\""]);
        assert_eq!(a.places[2].at, [3.25, 9.5]);
        assert_eq!(a.places[2].heading_deg, Some(-90.0));
        // No places yet, or an empty list: the list is made.
        for file in [
            "builtin: office\n",
            "builtin: office\nplaces: []\ndoors: []\n",
        ] {
            let a = parse(&with_place(file, &spot).unwrap()).unwrap();
            assert_eq!(a.places.len(), 1, "{file}");
        }
        // A layout the edit does not know is left to the caller.
        assert_eq!(with_place("places: [{name: a, at: [1, 1]}]\n", &spot), None);
    }

    #[test]
    fn a_floor_plans_annotations_parse_and_bad_ones_name_their_field() {
        let good = "builtin: office\nregions:\n  - name: corridor\n    kind: region\n    \
                    polygon: [[0, 5], [24, 5], [24, 7], [0, 7]]\ndoors:\n  - name: d1\n    \
                    at: [2.9, 7.05]\n    width_m: 0.8\nplaces:\n  - name: kitchen\n    at: [3, 9.5]\n";
        let a = parse(good).unwrap();
        assert_eq!(a.region_of([5.0, 6.0]), Some(0));
        assert_eq!(a.region_of([5.0, 8.0]), None);
        let twice = good.replace("name: d1", "name: kitchen");
        let e = parse(&twice).unwrap_err();
        assert!(
            e.contains("places[0].name") && e.contains("named twice"),
            "{e}"
        );
        let e = parse(&good.replace("width_m: 0.8", "width_m: -1")).unwrap_err();
        assert!(e.contains("doors[0].width_m"), "{e}");
        let e = parse(
            &good
                .replace("[24, 7], [0, 7]", "[24, 7]")
                .replace("[0, 5], ", ""),
        )
        .unwrap_err();
        assert!(e.contains("regions[0].polygon"), "{e}");
        let e = parse(&good.replace("kind: region", "kind: hall")).unwrap_err();
        assert!(
            e.contains("floor.annotations.yaml") && e.contains("line"),
            "{e}"
        );
        let e = parse(&good.replace("at: [3, 9.5]", "at: [3, .nan]")).unwrap_err();
        assert!(e.contains("places[0].at"), "{e}");
    }

    #[test]
    fn a_place_in_a_wall_or_off_the_map_is_refused_with_its_name() {
        let dir = std::env::temp_dir().join(format!("rolland-annot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("office.annotations.yaml");
        std::fs::write(
            &file,
            "builtin: office\nplaces:\n  - name: lift\n    at: [6.0, 9.0]\n",
        )
        .unwrap();
        let e = Annotations::load(&file).unwrap_err().to_string();
        assert!(e.contains("places[0].at") && e.contains("lift"), "{e}");
        std::fs::write(
            &file,
            "builtin: office\nplaces:\n  - name: lift\n    at: [5.0, 9.0]\n",
        )
        .unwrap();
        assert!(Annotations::load(&file).is_ok());
        std::fs::write(&file, "map: nowhere.yaml\n").unwrap();
        let e = Annotations::load(&file).unwrap_err().to_string();
        assert!(e.contains("field `map`"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
