//! A directory of files derived from the configuration (the safety layer's table), so a
//! process starts in milliseconds instead of rebuilding them.
//!
//! **Where:** `$ROLLAND_CACHE_DIR`, else `$XDG_CACHE_HOME/rolland`, else
//! `$HOME/.cache/rolland`. What a file holds and when it is stale is the producer's business:
//! it names the file by a hash of its inputs and checks the content it reads back. Files are
//! written to a temporary name and renamed, so a reader never sees half a file and concurrent
//! starts never corrupt each other. A cache that cannot be read or written is reported and
//! skipped: the content is built instead.

use std::path::{Path, PathBuf};

/// The cache directory (see the module), if the environment names one.
pub fn default_dir() -> Option<PathBuf> {
    let env = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    env("ROLLAND_CACHE_DIR")
        .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("rolland")))
        .or_else(|| env("HOME").map(|d| d.join(".cache").join("rolland")))
}

/// What became of a cached item, for the log.
#[derive(Debug, Clone, PartialEq)]
pub enum CacheNote {
    /// Read from this file.
    Loaded(PathBuf),
    /// Made anew and written to this file.
    Stored(PathBuf),
    /// Made anew; why it was not read or not stored.
    Skipped(String),
}

/// What a producer makes of the cached bytes it is given: the value, the bytes to store (it
/// was made anew) or `None` (the cached bytes were used), and why cached bytes that were
/// there were not used.
pub type Made<T> = (T, Option<Vec<u8>>, Option<String>);

/// Gives `make` the bytes of `dir/name` (if any) and stores what it asks to.
pub fn cached<T, E>(
    dir: Option<&Path>,
    name: &str,
    make: impl FnOnce(Option<Vec<u8>>) -> Result<Made<T>, E>,
) -> Result<(T, CacheNote), E> {
    let Some(dir) = dir else {
        let (value, _, _) = make(None)?;
        return Ok((value, CacheNote::Skipped("no cache directory".into())));
    };
    let path = dir.join(name);
    let (bytes, unreadable) = match std::fs::read(&path) {
        Ok(b) => (Some(b), None),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => (None, None),
        Err(e) => (None, Some(format!("{}: {e}", path.display()))),
    };
    let (value, store, rejected) = make(bytes)?;
    let note = match (store, rejected.or(unreadable)) {
        (None, _) => CacheNote::Loaded(path),
        (Some(bytes), rejected) => match write_atomic(&path, &bytes) {
            Ok(()) => match rejected {
                Some(why) => CacheNote::Skipped(format!("{why}; rebuilt and stored again")),
                None => CacheNote::Stored(path),
            },
            Err(e) => CacheNote::Skipped(e),
        },
    };
    Ok((value, note))
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: {e}", path.display())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn make(
        seen: &mut Vec<Option<Vec<u8>>>,
        good: bool,
    ) -> impl FnMut(Option<Vec<u8>>) -> Result<Made<u32>, ()> + '_ {
        move |bytes| {
            seen.push(bytes.clone());
            Ok(match bytes {
                Some(b) if good && b == b"42" => (42, None, None),
                Some(_) => (42, Some(b"42".to_vec()), Some("bad".into())),
                None => (42, Some(b"42".to_vec()), None),
            })
        }
    }

    #[test]
    fn stores_once_reads_back_and_replaces_what_the_producer_rejects() {
        let dir = tempfile::tempdir().unwrap();
        let mut seen = Vec::new();
        let (_, n) = cached(Some(dir.path()), "x.bin", make(&mut seen, true)).unwrap();
        assert_eq!(n, CacheNote::Stored(dir.path().join("x.bin")));
        let (_, n) = cached(Some(dir.path()), "x.bin", make(&mut seen, true)).unwrap();
        assert_eq!(n, CacheNote::Loaded(dir.path().join("x.bin")));
        std::fs::write(dir.path().join("x.bin"), b"junk").unwrap();
        let (_, n) = cached(Some(dir.path()), "x.bin", make(&mut seen, true)).unwrap();
        assert!(matches!(n, CacheNote::Skipped(w) if w.contains("bad")));
        assert_eq!(std::fs::read(dir.path().join("x.bin")).unwrap(), b"42");
        assert_eq!(
            seen,
            vec![None, Some(b"42".to_vec()), Some(b"junk".to_vec())]
        );
        // No directory: made, nothing stored.
        let (v, n) = cached(None, "x.bin", make(&mut seen, true)).unwrap();
        assert_eq!(v, 42);
        assert!(matches!(n, CacheNote::Skipped(_)));
    }
}
