//! Writing the places named on the spot into the floor plan's annotation file, beside the
//! hmi's loop: a thread of its own does the file's I/O, so a slow disk never holds the user
//! interface's cycle, and the name works at once in memory whether or not it is saved.

use rolland_routegraph::annotation::with_place;
use rolland_routegraph::{Annotations, NamedPlace};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, Sender};

/// The annotation file's writer: places in, and whether each was saved (or why not) out.
pub struct NamesFile {
    places: Sender<NamedPlace>,
    saved: Receiver<Result<String, String>>,
}

impl NamesFile {
    /// A writer of `path` (the scenario's annotation file), on a thread of its own.
    pub fn new(path: PathBuf) -> Result<Self, String> {
        let (places, inbox) = channel::<NamedPlace>();
        let (outbox, saved) = channel();
        std::thread::Builder::new()
            .name("names file".into())
            .spawn(move || {
                for place in inbox {
                    let done = save(&path, &place).map(|()| place.name);
                    if outbox.send(done).is_err() {
                        return;
                    }
                }
            })
            .map_err(|e| format!("names file: {e}"))?;
        Ok(Self { places, saved })
    }

    /// Hands `place` to the writer.
    pub fn add(&self, place: NamedPlace) -> Result<(), String> {
        self.places
            .send(place)
            .map_err(|_| "the annotation file's writer has stopped".to_string())
    }

    /// What became of the places handed over since the last call: the names saved, or why
    /// one was not.
    pub fn outcomes(&self) -> Vec<Result<String, String>> {
        self.saved.try_iter().collect()
    }
}

/// Adds `place` to the file: one more line in its `places:` (comments kept), or, for a
/// layout that edit does not know, the whole file written again; then the new text is read
/// back and must hold every place it held and this one. Written to a file beside it and
/// renamed, so a crash leaves the old file or the new one, never half of one.
fn save(path: &Path, place: &NamedPlace) -> Result<(), String> {
    let named = |e: String| format!("{}: {e}", path.display());
    let text = std::fs::read_to_string(path).map_err(|e| named(e.to_string()))?;
    let old = Annotations::parse(&text, path).map_err(|e| e.to_string())?;
    let new_text = match with_place(&text, place) {
        Some(t) => t,
        None => {
            let mut all = old.clone();
            all.places.push(place.clone());
            serde_yaml::to_string(&all).map_err(|e| named(e.to_string()))?
        }
    };
    let new = Annotations::parse(&new_text, path).map_err(|e| e.to_string())?;
    let mut expected = old.places;
    expected.push(place.clone());
    if new.places.len() != expected.len()
        || new.places.iter().zip(&expected).any(|(a, b)| {
            a.name != b.name || (a.at[0] - b.at[0]).abs() > 1e-3 || (a.at[1] - b.at[1]).abs() > 1e-3
        })
    {
        return Err(named(format!(
            "`{}` did not read back as written",
            place.name
        )));
    }
    let tmp = path.with_extension("yaml.naming");
    std::fs::write(&tmp, new_text).map_err(|e| named(e.to_string()))?;
    std::fs::rename(&tmp, path).map_err(|e| named(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_places_are_saved_in_order_and_a_missing_file_is_reported() {
        let dir = std::env::temp_dir().join(format!("rolland-names-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("floor.annotations.yaml");
        std::fs::write(
            &file,
            "builtin: office\n# mine\nplaces:\n  - {name: lift, at: [23.2, 6.0]}\n",
        )
        .unwrap();
        let names = NamesFile::new(file.clone()).unwrap();
        for (name, x) in [("bed", 2.0), ("table", 3.0)] {
            let at = [x, 9.0];
            let heading_deg = Some(90.0);
            names
                .add(NamedPlace {
                    name: name.into(),
                    at,
                    heading_deg,
                })
                .unwrap();
        }
        let mut done = Vec::new();
        while done.len() < 2 {
            done.extend(names.outcomes());
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert_eq!(done, [Ok("bed".to_string()), Ok("table".to_string())]);
        let text = std::fs::read_to_string(&file).unwrap();
        let a = Annotations::parse(&text, &file).unwrap();
        let got: Vec<_> = a.places.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(got, ["lift", "bed", "table"]);
        assert!(text.contains("# mine"), "{text}");
        // Negative control: the file gone, the place is not saved and the error names it.
        std::fs::remove_file(&file).unwrap();
        let at = [4.0, 9.0];
        names
            .add(NamedPlace {
                name: "chair".into(),
                at,
                heading_deg: None,
            })
            .unwrap();
        let outcome = loop {
            if let Some(o) = names.outcomes().pop() {
                break o;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        };
        let e = outcome.unwrap_err();
        assert!(e.contains("floor.annotations.yaml"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
