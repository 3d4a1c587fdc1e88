//! Writing results: whole files or nothing (temp file in the same directory, then rename).

use std::io::Write as _;
use std::path::Path;

use atomic_write_file::AtomicWriteFile;

use crate::error::Error;

/// Writes `contents` to `path` atomically: readers see the old file or the new one, never a
/// part; on failure nothing is left behind. Only a regular file is replaced (keeping its
/// permission bits); a symbolic link, directory, device or FIFO at `path` is refused, never
/// replaced.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    check_target(path)?;
    let mut file = AtomicWriteFile::open(path).map_err(|e| Error::io(path, e))?;
    // Dropping `file` without `commit` (on a write error) discards the temporary file.
    file.write_all(contents).map_err(|e| Error::io(path, e))?;
    file.commit().map_err(|e| Error::io(path, e))
}

/// A file written piece by piece (a long simulation's samples, without keeping them in memory)
/// and published whole by [`Streamed::commit`]; dropped without it, nothing appears. The same
/// rules as [`write_atomic`] for what may be replaced.
pub struct Streamed {
    file: std::io::BufWriter<AtomicWriteFile>,
    path: std::path::PathBuf,
}

impl Streamed {
    pub fn create(path: &Path) -> Result<Streamed, Error> {
        check_target(path)?;
        let file = AtomicWriteFile::open(path).map_err(|e| Error::io(path, e))?;
        Ok(Streamed {
            file: std::io::BufWriter::new(file),
            path: path.to_path_buf(),
        })
    }

    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), Error> {
        self.file
            .write_all(bytes)
            .map_err(|e| Error::io(&self.path, e))
    }

    pub fn commit(self) -> Result<(), Error> {
        let path = self.path;
        let file = self
            .file
            .into_inner()
            .map_err(|e| Error::io(&path, e.into_error()))?;
        file.commit().map_err(|e| Error::io(&path, e))
    }
}

/// `Err` unless `path` is absent or a regular file.
fn check_target(path: &Path) -> Result<(), Error> {
    let refuse = |what: String| Error::Io {
        path: path.to_path_buf(),
        message: what,
    };
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => Err(refuse(format!(
            "is a symbolic link{}: refused (not followed, not replaced); name the file itself",
            std::fs::read_link(path)
                .map(|t| format!(" to {}", crate::escape::terminal(&t.display().to_string())))
                .unwrap_or_default()
        ))),
        Ok(m) if m.is_dir() => Err(refuse("is a directory: refused".into())),
        Ok(m) if !m.is_file() => Err(refuse(
            "is not a regular file (a device, FIFO or socket): refused, not replaced".into(),
        )),
        _ => Ok(()),
    }
}

/// Where a path would be written, for comparing paths of one run: absolute, with its folder
/// resolved when that exists (so `out/a` and `./out/../out/a` are the same).
fn resolved(p: &Path) -> std::path::PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    match (abs.parent(), abs.file_name()) {
        (Some(dir), Some(name)) => dir
            .canonicalize()
            .map(|d| d.join(name))
            .unwrap_or_else(|_| abs.clone()),
        _ => abs,
    }
}

/// `Err` when two outputs of one run land on the same path, or an output on an input: each
/// would silently overwrite the other.
pub fn distinct_outputs(outputs: &[&Path], inputs: &[&Path]) -> Result<(), Error> {
    let mut seen: Vec<(std::path::PathBuf, &Path)> = Vec::new();
    for &o in outputs {
        let r = resolved(o);
        if let Some((_, first)) = seen.iter().find(|(x, _)| *x == r) {
            return Err(Error::Io {
                path: o.to_path_buf(),
                message: format!(
                    "two outputs of this run would be written to the same file (also {}); nothing was written",
                    first.display()
                ),
            });
        }
        if let Some(i) = inputs.iter().find(|i| resolved(i) == r) {
            return Err(Error::Io {
                path: o.to_path_buf(),
                message: format!(
                    "is an input of this run ({}): refused to overwrite it; nothing was written",
                    i.display()
                ),
            });
        }
        seen.push((r, o));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_are_replaced() {
        let dir = std::env::temp_dir().join(format!("unicycle-output-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.txt");
        std::fs::write(&f, "old").unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o640)).unwrap();
            write_atomic(&f, b"new").unwrap();
            let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, 0o640);
            let link = dir.join("link.txt");
            std::os::unix::fs::symlink(&f, &link).unwrap();
            let e = write_atomic(&link, b"x").unwrap_err().to_string();
            assert!(e.contains("symbolic link"), "{e}");
            assert!(std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
            let e = write_atomic(Path::new("/dev/null"), b"x")
                .unwrap_err()
                .to_string();
            assert!(e.contains("not a regular file"), "{e}");
        }
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "new");
        let e = write_atomic(&dir, b"x").unwrap_err().to_string();
        assert!(e.contains("directory"), "{e}");
        let d2 = dir.join("./a.txt");
        assert!(distinct_outputs(&[&f, &d2], &[]).is_err());
        assert!(distinct_outputs(&[&f], &[&d2]).is_err());
        assert!(distinct_outputs(&[&f, &dir.join("b.txt")], &[]).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
