//! Everything that touches the file system: reading inputs, the output folder's pattern cache,
//! and atomic writes (write a temporary file in the target folder, then rename it over the
//! target, so a reader sees the old file or the new one, never half of one).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::IoError;
use crate::export::pattern_file;
use crate::field::Face;
use crate::pattern::FacePattern;
use crate::pipeline::PatternCache;

/// Reads a file as UTF-8 text.
pub fn read_text(path: &Path) -> Result<String, std::io::Error> {
    fs::read_to_string(path)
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

/// Memory available to this process, bytes (Linux `MemAvailable`), or None when unknown.
pub fn available_memory() -> Option<u64> {
    let text = fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Path of a face's pattern container in an output folder.
pub fn pattern_path(out: &Path, face: Face) -> PathBuf {
    out.join("pattern").join(format!("{}.fspat", face.name()))
}

/// The output folder's pattern files, used as the pattern stage's cache.
pub struct DirCache {
    pub out: PathBuf,
}

impl PatternCache for DirCache {
    fn lookup(&self, face: Face, key: &str) -> Option<FacePattern> {
        let order = if face == Face::Top { [Face::Top, Face::Bottom] } else { [Face::Bottom, Face::Top] };
        for f in order {
            let bytes = fs::read(pattern_path(&self.out, f)).ok()?;
            if pattern_file::peek_key(&bytes).as_deref() == Some(key)
                && let Ok(mut p) = pattern_file::decode(&bytes)
            {
                p.face = face;
                return Some(p);
            }
        }
        None
    }
}

/// The output folder's simulation state, used as the simulation's cache.
pub struct DirSimCache {
    pub out: PathBuf,
}

impl crate::pipeline::SimCache for DirSimCache {
    fn lookup(&self, key: &str) -> Option<crate::pipeline::SimState> {
        let bytes = fs::read(self.out.join("simulate").join("state.json")).ok()?;
        let st: crate::pipeline::SimState = serde_json::from_slice(&bytes).ok()?;
        (st.key == key).then_some(st)
    }
}

/// The output folder's optimisation state, used as the optimiser's cache.
pub struct DirOptCache {
    pub out: PathBuf,
}

impl crate::pipeline::OptCache for DirOptCache {
    fn lookup(&self, key: &str) -> Option<crate::pipeline::OptState> {
        let bytes = fs::read(self.out.join("optimise").join("state.json")).ok()?;
        let st: crate::pipeline::OptState = serde_json::from_slice(&bytes).ok()?;
        (st.key == key).then_some(st)
    }
}

/// Reuses `verify/verification.json` when its key matches.
pub struct DirVerifyCache {
    pub out: PathBuf,
}

impl crate::verify::VerifyCache for DirVerifyCache {
    fn lookup(&self, key: &str) -> Option<crate::verify::Verification> {
        let text = std::fs::read_to_string(self.out.join("verify").join("verification.json")).ok()?;
        let v: crate::verify::Verification = serde_json::from_str(&text).ok()?;
        (v.key == key).then_some(v)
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
}
