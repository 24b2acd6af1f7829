//! Files written whole or not at all: every export (GLB, BVH, JSON, label sidecars, the dataset's
//! arrays) goes to a temporary file beside its target, is flushed to disk, and is renamed into place.
//! A writer killed midway leaves the previous file as it was (and at worst a hidden `.part` file).

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `bytes` to `path` atomically.
pub fn write(path: impl AsRef<Path>, bytes: impl AsRef<[u8]>) -> io::Result<()> {
    write_with(path.as_ref(), |w| w.write_all(bytes.as_ref()))
}

/// Writes what `fill` writes to `path` atomically; when `fill` fails, `path` is untouched.
pub fn write_with(path: &Path, fill: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<()> {
    let tmp = temporary(path)?;
    let written = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        fill(&mut w)?;
        w.into_inner().map_err(io::IntoInnerError::into_error)?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// `dir/.name.<pid>-<n>.part`: beside the target (a rename does not cross file systems), unique per
/// process and call.
fn temporary(path: &Path) -> io::Result<PathBuf> {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, format!("{} names no file", path.display())))?;
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let part = format!(".{}.{}-{n}.part", name.to_string_lossy(), std::process::id());
    Ok(path.with_file_name(part))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("scenewalk-atomic-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn listing(d: &Path) -> Vec<String> {
        let mut names: Vec<String> =
            std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    }

    #[test]
    fn a_write_replaces_the_file_whole() {
        let d = dir("whole");
        let p = d.join("take.json");
        write(&p, b"old").unwrap();
        write(&p, b"new and longer").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new and longer");
        assert_eq!(listing(&d), ["take.json"], "no temporary file is left");
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_the_old_file() {
        let d = dir("failed");
        let p = d.join("take.glb");
        write(&p, b"the previous take").unwrap();
        let e = write_with(&p, |w| {
            w.write_all(&[7; 100_000])?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "disk full");
        assert_eq!(std::fs::read(&p).unwrap(), b"the previous take");
        assert_eq!(listing(&d), ["take.glb"]);
        assert!(write(d.join("missing/x.bvh"), b"x").is_err(), "a folder that is not there is an error");
        std::fs::remove_dir_all(d).unwrap();
    }
}
