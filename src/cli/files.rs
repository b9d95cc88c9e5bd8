//! Everything that touches the file system: reading inputs, the output folder as the stages'
//! cache, and atomic writes (write a temporary file in the target folder, then rename it over the
//! target, so a reader sees the old file or the new one, never half of one).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::export::pattern_file;
use crate::io::{IoError, strip_bom};
use crate::pattern::FacePattern;
use crate::pipeline::verify::Verification;
use crate::pipeline::{Cache, OptState, SimState};

/// Reads a file as UTF-8 text, without a leading byte-order mark ([`crate::io::strip_bom`]).
pub fn read_text(path: &Path) -> Result<String, std::io::Error> {
    let text = fs::read_to_string(path)?;
    Ok(match strip_bom(&text) {
        t if t.len() == text.len() => text,
        t => t.to_string(),
    })
}

/// Writes `bytes` to `path` atomically, creating parent folders. Leaves an identical file alone
/// (returns false then).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<bool, IoError> {
    if let Ok(old) = fs::read(path)
        && old == bytes
    {
        return Ok(false);
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(|e| IoError::new("create the folder", dir, e))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(IoError::new("write", path, e));
    }
    Ok(true)
}

/// Files written into an output folder, and those left alone because they were identical.
pub struct Writer {
    pub out: PathBuf,
    pub written: Vec<String>,
    pub unchanged: Vec<String>,
}

impl Writer {
    pub fn new(out: &Path) -> Self {
        Writer { out: out.to_path_buf(), written: Vec::new(), unchanged: Vec::new() }
    }

    /// Writes `bytes` to `rel` in the output folder (atomically).
    pub fn put(&mut self, rel: &str, bytes: &[u8]) -> Result<(), IoError> {
        if write_atomic(&self.out.join(rel), bytes)? {
            self.written.push(rel.to_string());
        } else {
            self.unchanged.push(rel.to_string());
        }
        Ok(())
    }
}

/// Memory available to this process, bytes (Linux `MemAvailable`), or None when unknown.
pub fn available_memory() -> Option<u64> {
    let text = fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// A stage result that the output folder keeps: where, and how it is read back.
pub trait Stored: Sized {
    /// The files that may hold it, relative to the output folder (the first whose key matches
    /// is used).
    const FILES: &'static [&'static str];
    /// The result in `bytes` if its key is `key`.
    fn read(bytes: &[u8], key: &str) -> Option<Self>;
}

impl Stored for FacePattern {
    // the faces' textures: a face may reuse the other face's when their keys agree
    const FILES: &'static [&'static str] = &["pattern/top.fspat", "pattern/bottom.fspat"];
    fn read(bytes: &[u8], key: &str) -> Option<Self> {
        if pattern_file::peek_key(bytes).as_deref() != Some(key) {
            return None;
        }
        pattern_file::decode(bytes).ok()
    }
}

impl Stored for SimState {
    const FILES: &'static [&'static str] = &["simulate/state.json"];
    fn read(bytes: &[u8], key: &str) -> Option<Self> {
        serde_json::from_slice::<SimState>(bytes).ok().filter(|s| s.key == key)
    }
}

impl Stored for OptState {
    const FILES: &'static [&'static str] = &["optimise/state.json"];
    fn read(bytes: &[u8], key: &str) -> Option<Self> {
        serde_json::from_slice::<OptState>(bytes).ok().filter(|s| s.key == key)
    }
}

impl Stored for Verification {
    const FILES: &'static [&'static str] = &["verify/verification.json"];
    fn read(bytes: &[u8], key: &str) -> Option<Self> {
        serde_json::from_slice::<Verification>(bytes).ok().filter(|v| v.key == key)
    }
}

impl Stored for crate::pipeline::LawState {
    const FILES: &'static [&'static str] = &["homogenise/law.json"];
    fn read(bytes: &[u8], key: &str) -> Option<Self> {
        serde_json::from_slice::<Self>(bytes).ok().filter(|s| s.key == key)
    }
}

/// The output folder as the cache of every stage.
pub struct DirCache {
    pub out: PathBuf,
}

impl<T: Stored> Cache<T> for DirCache {
    fn lookup(&self, key: &str) -> Option<T> {
        T::FILES.iter().find_map(|rel| T::read(&fs::read(self.out.join(rel)).ok()?, key))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_skips_identical() {
        let dir = std::env::temp_dir().join(format!("fspa-atomic-{}", std::process::id()));
        let p = dir.join("sub/a.txt");
        assert!(write_atomic(&p, b"one").unwrap());
        assert!(!write_atomic(&p, b"one").unwrap());
        assert!(write_atomic(&p, b"two").unwrap());
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let leftovers: Vec<_> = fs::read_dir(p.parent().unwrap())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn text_files_are_read_without_a_byte_order_mark() {
        let dir = std::env::temp_dir().join(format!("fspa-bom-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.csv");
        fs::write(&p, "\u{feff}x_mm,y_mm\n").unwrap();
        assert_eq!(read_text(&p).unwrap(), "x_mm,y_mm\n");
        fs::remove_dir_all(&dir).unwrap();
    }
}
