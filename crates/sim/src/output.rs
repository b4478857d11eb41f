//! Atomic file output: every file is written to a temporary file in the same directory
//! and renamed into place, so an interrupted run leaves only complete files.

use crate::error::SimError;
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically (temporary file in the same directory, fsync,
/// rename). Creates the parent directory.
///
/// # Errors
/// The directory cannot be created or the file cannot be written or renamed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    write_atomic_with(path, |f| {
        f.write_all(bytes).map_err(|e| SimError::Output {
            path: path.to_owned(),
            message: e.to_string(),
        })
    })
}

/// Creates `path` atomically by letting `write` fill a temporary file in the same
/// directory (for large outputs such as MCAP logs that are streamed).
///
/// # Errors
/// As [`write_atomic`], or whatever `write` returns.
pub fn write_atomic_with<F>(path: &Path, write: F) -> Result<(), SimError>
where
    F: FnOnce(&mut std::fs::File) -> Result<(), SimError>,
{
    let mut inner = None;
    let r = write_atomic_io(path, true, |f| {
        write(f).map_err(|e| {
            inner = Some(e);
            std::io::Error::other("the writer failed")
        })
    });
    match (r, inner) {
        (_, Some(e)) => Err(e),
        (Err(e), None) if e.kind() == std::io::ErrorKind::InvalidInput => {
            Err(SimError::OutputPath {
                path: path.to_owned(),
                message: e.to_string(),
            })
        }
        (Err(e), None) => Err(SimError::Output {
            path: path.to_owned(),
            message: e.to_string(),
        }),
        (Ok(()), None) => Ok(()),
    }
}

/// The one atomic-write implementation (the CLI's files use it too): `write` fills a
/// temporary file in `path`'s directory (created first when `create_dirs`, otherwise it
/// must exist), which is synced, made an ordinary file (0644) and renamed over `path`; the
/// rename is then synced where the platform allows. On any error the temporary file is
/// removed and `path` is left as it was.
///
/// # Errors
/// The I/O error of creating the directory or the file, of `write`, or of the rename; a
/// missing directory (without `create_dirs`) or a file that cannot be created names the
/// directory.
pub fn write_atomic_io<F>(path: &Path, create_dirs: bool, write: F) -> std::io::Result<()>
where
    F: FnOnce(&mut std::fs::File) -> std::io::Result<()>,
{
    use std::io;
    // Only a regular file (or nothing) is replaced: renaming over a directory fails late
    // with an internal-looking error, and over a device node or FIFO it would replace it.
    if let Ok(meta) = std::fs::metadata(path)
        && !meta.is_file()
    {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a device node, FIFO or socket)"
        };
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("is {what}; give the path of a file to write"),
        ));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if create_dirs {
        std::fs::create_dir_all(dir)?;
    } else if !dir.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::NotFound,
            format!("the directory {} does not exist", dir.display()),
        ));
    }
    let mut tmp = tempfile::Builder::new()
        .prefix(".ridectl-")
        .suffix(".part")
        .tempfile_in(dir)
        .map_err(|e| {
            // tempfile's message names its random file; name the directory instead.
            let kind = e.kind();
            io::Error::new(
                kind,
                format!("cannot create a file in {}: {kind}", dir.display()),
            )
        })?;
    write(tmp.as_file_mut())?;
    publish_mode(tmp.as_file())?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    // Make the rename durable; not every platform or file system can sync a directory.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Temporary files are created private (0600); results are ordinary files (0644).
fn publish_mode(f: &std::fs::File) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        f.set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    #[cfg(not(unix))]
    let _ = f;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A directory or a device node where a file goes is refused as the user's input
    /// (exit 2 in the CLI) and left as it was; it was an internal error, or replaced.
    #[test]
    fn paths_that_are_not_regular_files_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("summary.csv");
        std::fs::create_dir(&dir).unwrap();
        let mut targets = vec![dir.clone()];
        if Path::new("/dev/null").exists() {
            targets.push("/dev/null".into());
        }
        for p in targets {
            let e = write_atomic(&p, b"x").unwrap_err();
            assert!(matches!(e, SimError::OutputPath { .. }), "{p:?}: {e}");
            assert!(e.is_input_error());
            assert!(e.to_string().contains("give the path of a file"), "{e}");
        }
        assert!(dir.is_dir());
        assert_eq!(
            std::fs::read_dir(d.path()).unwrap().count(),
            1,
            "no temporary left"
        );
    }

    #[test]
    fn writes_whole_file_and_leaves_no_temporary() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("sub/a.txt");
        write_atomic(&p, b"hello").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"hello");
        let names: Vec<_> = std::fs::read_dir(p.parent().unwrap()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn failed_writer_leaves_nothing() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("b.mcap");
        let r = write_atomic_with(&p, |_| {
            Err(SimError::Output {
                path: "x".into(),
                message: "boom".into(),
            })
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
    }
}
