//! Writing results: whole files or nothing (temp file in the same directory, then rename).

use std::io::Write as _;
use std::path::Path;

use atomic_write_file::AtomicWriteFile;

use crate::error::Error;

/// Writes `contents` to `path` atomically: readers see the old file or the new one, never a
/// part; on failure nothing is left behind.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let mut file = AtomicWriteFile::open(path).map_err(|e| Error::io(path, e))?;
    // Dropping `file` without `commit` (on a write error) discards the temporary file.
    file.write_all(contents).map_err(|e| Error::io(path, e))?;
    file.commit().map_err(|e| Error::io(path, e))
}
