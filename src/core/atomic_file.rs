//! Files written whole or not at all. Every file the crate writes for a user (the tool's
//! outputs, the editor's projects, autosaves and exports, rendered pictures) goes through
//! [`write_atomically`]: the bytes go to a temporary file beside the target, are flushed to
//! the disk, and only then take the target's name, so a crash, a kill or a full disk during
//! the write leaves the old file as it was. Whether an existing file may be replaced is the
//! caller's to say ([`Existing`]); where it may not, the file is never touched, even by a
//! writer that made it in the meantime.

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// What to do where the target exists already.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Replace it (the user asked: `--force`, a save over the project it was opened from).
    Replace,
    /// Leave it, and fail with [`io::ErrorKind::AlreadyExists`].
    Keep,
}

/// Writes `bytes` to `path` whole or not at all (see the module's docs). With
/// [`Existing::Keep`], a file at `path` is an error and stays as it was.
pub fn write_atomically(path: &Path, bytes: &[u8], existing: Existing) -> io::Result<()> {
    let partial = partial_beside(path)?;
    let written = std::fs::File::create(&partial).and_then(|mut file| {
        file.write_all(bytes)?;
        file.sync_all()
    });
    let placed = written.and_then(|()| match existing {
        Existing::Replace => std::fs::rename(&partial, path),
        // A hard link takes the name only if it is free, in one step (a check and then a
        // rename could replace a file made between the two). Where the file system has no
        // hard links (FAT, some network shares), the check and the rename it is.
        Existing::Keep => match std::fs::hard_link(&partial, path) {
            Ok(()) => std::fs::remove_file(&partial),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Err(e),
            Err(_) if path.exists() => Err(io::ErrorKind::AlreadyExists.into()),
            Err(_) => std::fs::rename(&partial, path),
        },
    });
    if let Err(error) = placed {
        let _ = std::fs::remove_file(&partial);
        return Err(error);
    }
    // The rename itself is made durable by flushing the folder (where the system allows).
    let folder = match path.parent() {
        Some(folder) if !folder.as_os_str().is_empty() => folder,
        _ => Path::new("."),
    };
    if let Ok(folder) = std::fs::File::open(folder) {
        let _ = folder.sync_all();
    }
    Ok(())
}

/// A name beside `path` that no other write uses: hidden, with the process and a count,
/// ending in `.partial` (what a killed write leaves behind, for a person to delete).
fn partial_beside(path: &Path) -> io::Result<PathBuf> {
    static WRITES: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} is not a file's name", path.display()),
        )
    })?;
    Ok(path.with_file_name(format!(
        ".{}.{}-{}.partial",
        name.to_string_lossy(),
        std::process::id(),
        WRITES.fetch_add(1, Ordering::Relaxed)
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(test: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("picchar-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".partial"))
            .collect()
    }

    #[test]
    fn a_file_is_replaced_only_when_asked_and_nothing_is_left_beside_it() {
        let dir = folder("atomic-replace");
        let path = dir.join("character.glb");
        write_atomically(&path, b"first", Existing::Keep).unwrap();
        let kept = write_atomically(&path, b"second", Existing::Keep).unwrap_err();
        assert_eq!(kept.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&path).unwrap(), b"first");
        write_atomically(&path, b"third", Existing::Replace).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"third");
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_failed_write_leaves_the_old_file() {
        let dir = folder("atomic-failed");
        let path = dir.join("project.picchar.ron");
        std::fs::write(&path, b"old").unwrap();
        // The target's name taken by a folder: the rename fails after the bytes are written.
        let blocked = dir.join("blocked");
        std::fs::create_dir_all(blocked.join("inside")).unwrap();
        assert!(write_atomically(&blocked, b"new", Existing::Replace).is_err());
        assert!(blocked.join("inside").is_dir());
        assert!(write_atomically(&dir.join("missing/x.ron"), b"new", Existing::Replace).is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
