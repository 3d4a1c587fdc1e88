//! Where Symbolica runs: one worker thread at a time, in one process at a time.
//!
//! Unlicensed Symbolica allows one thread per user and aborts the process when a second one
//! touches it. So every CAS job runs on a fresh worker thread, while this process holds a
//! mutex (other threads of this process queue) and an advisory lock on a file in the temp dir
//! (other processes queue, and say so on stderr). The thread ends before the locks are released,
//! which releases Symbolica's allowance. Jobs return plain data: no Symbolica value leaves the
//! worker.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::PathBuf;
use std::sync::Mutex;

use crate::error::Error;

static IN_PROCESS: Mutex<()> = Mutex::new(());

/// The lock file shared by every process of this user on the machine.
pub fn lock_path() -> PathBuf {
    std::env::var_os("UNICYCLE_CAS_LOCK")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("unicycle-symbolica.lock"))
}

fn lock_file() -> Result<File, Error> {
    let path = lock_path();
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(TryLockError::WouldBlock) => {
            eprintln!(
                "unicycle: another process is using Symbolica (lock {}); waiting for it to finish",
                path.display()
            );
            file.lock().map_err(|e| Error::io(&path, e))?;
            Ok(file)
        }
        Err(TryLockError::Error(e)) => Err(Error::io(&path, e)),
    }
}

/// Runs `job` on a Symbolica worker thread, after every other job of this user has finished.
pub fn run<R: Send>(job: impl FnOnce() -> R + Send) -> Result<R, Error> {
    // A poisoned mutex only means an earlier job panicked; the lock itself is still sound.
    let _guard = IN_PROCESS.lock().unwrap_or_else(|p| p.into_inner());
    let _file = lock_file()?;
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .name("symbolica".into())
            .spawn_scoped(s, job)
            .map_err(|e| Error::Derivation(format!("cannot start the CAS worker: {e}")))?
            .join()
            .map_err(|p| {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                Error::Derivation(format!("the CAS worker failed: {msg}"))
            })
    })
}
