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
    let err = |e: std::io::Error| SimError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(err)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".ridectl-")
        .suffix(".part")
        .tempfile_in(dir)
        .map_err(err)?;
    write(tmp.as_file_mut())?;
    publish_mode(tmp.as_file()).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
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
