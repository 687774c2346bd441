//! Atomic file writes: every file the crate writes (checkpoints, configs, CSVs, plots, case files,
//! exports) goes through [`write_atomic`], so a reader never sees a half-written file.
//!
//! The bytes go to `<name>.tmp` in the target's folder, are flushed to disk, and the temporary is
//! renamed over the target; the folder is then synced. A failed write removes its temporary. An
//! existing target that is not a regular file (a directory, a symlink, a FIFO, a device) is
//! refused before anything is written: a rename would replace it.

use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary that [`write_atomic`] writes `path` through: `<path>.tmp`.
pub fn temporary_of(path: &Path) -> PathBuf {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    PathBuf::from(tmp)
}

/// Refuse an existing `path` that is not a regular file (module docs); a missing one is fine.
pub fn check_regular_target(path: &Path) -> Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() => Ok(()),
        Ok(m) => {
            let what = if m.file_type().is_dir() {
                "a directory"
            } else if m.file_type().is_symlink() {
                "a symbolic link"
            } else {
                "not a regular file (a FIFO, socket or device)"
            };
            Err(Error::invalid(
                "output path",
                path.display(),
                format!("is {what}; flyonic writes only regular files and replaces none of these: name a new or regular file"),
            ))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(path, e)),
    }
}

/// Write `bytes` to `path` atomically (module docs); creates missing parent folders.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_all_atomic(&[(path, bytes)])
}

/// Write several files with [`write_atomic`], every target checked before the first is written:
/// a refused one leaves all of them as they were (the two files of a C export, the files of a
/// flight).
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<()> {
    for (path, _) in files {
        if path.file_name().is_none() {
            return Err(Error::invalid("output path", path.display(), "must name a file"));
        }
        check_regular_target(path)?;
        check_regular_target(&temporary_of(path))?;
    }
    for (path, bytes) in files {
        replace(path, bytes)?;
    }
    Ok(())
}

/// The write of [`write_atomic`] once `path` is checked: temporary, flush, rename, folder sync.
fn replace(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let tmp = temporary_of(path);
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(&tmp, e));
    }
    if let Err(e) = std::fs::rename(&tmp, path) {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("flyonic-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn writes_and_replaces_a_regular_file() {
        let d = scratch("regular");
        let p = d.join("sub/a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert!(!temporary_of(&p).exists());
    }

    #[test]
    fn refuses_a_directory_a_symlink_and_a_fifo() {
        let d = scratch("special");
        let dir = d.join("x.c");
        std::fs::create_dir(&dir).unwrap();
        let e = write_atomic(&dir, b"x").unwrap_err().to_string();
        assert!(e.contains("a directory") && e.contains("x.c"), "{e}");
        let target = d.join("target.txt");
        std::fs::write(&target, b"keep").unwrap();
        let link = d.join("link.txt");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let e = write_atomic(&link, b"x").unwrap_err().to_string();
        assert!(e.contains("symbolic link"), "{e}");
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read(&target).unwrap(), b"keep");
        let e = write_atomic(Path::new("/dev/null"), b"x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
}
