//! Where Symbolica runs: one worker thread at a time, in one process at a time.
//!
//! Unlicensed Symbolica allows one thread per user and aborts the process when a second one
//! touches it. So every CAS job runs on a fresh worker thread, while this process holds a
//! mutex (other threads of this process queue) and an advisory lock on a per-user file
//! ([`lock_path`]; other processes of the user queue, and say so on stderr). The thread ends
//! before the locks are released, which releases Symbolica's allowance. Jobs return plain
//! data: no Symbolica value leaves the worker.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::PathBuf;
use std::sync::Mutex;

use crate::error::Error;

static IN_PROCESS: Mutex<()> = Mutex::new(());

/// The lock file shared by every process of this user on the machine: `UNICYCLE_CAS_LOCK`,
/// else in the user's runtime folder (`XDG_RUNTIME_DIR`), else in the temp folder with the
/// user id in its name. Symbolica's restriction is per user, and so is the queue: another
/// user's lock never blocks this one.
pub fn lock_path() -> PathBuf {
    if let Some(p) = std::env::var_os("UNICYCLE_CAS_LOCK") {
        return PathBuf::from(p);
    }
    if let Some(d) = std::env::var_os("XDG_RUNTIME_DIR").map(PathBuf::from) {
        if d.is_absolute() && d.is_dir() {
            return d.join("unicycle-symbolica.lock");
        }
    }
    std::env::temp_dir().join(format!("unicycle-symbolica-{}.lock", user_id()))
}

/// This process's uid (the owner of `/proc/self`), where the system says.
fn my_uid() -> Option<u32> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        std::fs::metadata("/proc/self").ok().map(|m| m.uid())
    }
    #[cfg(not(unix))]
    None
}

/// This process's user: its uid, else the login name.
fn user_id() -> String {
    if let Some(uid) = my_uid() {
        return uid.to_string();
    }
    std::env::var("USER")
        .or_else(|_| std::env::var("USERNAME"))
        .unwrap_or_else(|_| "user".into())
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '-')
        .collect()
}

/// Whether a lock file opened at a shared path belongs to another user (who could hold it
/// forever): then this user's own folder is used instead.
fn foreign(file: &File) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        if let (Ok(f), Some(me)) = (file.metadata(), my_uid()) {
            return f.uid() != me;
        }
    }
    let _ = file;
    false
}

fn open(path: &std::path::Path) -> Result<File, Error> {
    OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(path)
        .map_err(|e| Error::io(path, e))
}

fn lock_file() -> Result<File, Error> {
    let mut path = lock_path();
    let mut file = open(&path);
    if file.as_ref().map_or(true, foreign) && std::env::var_os("UNICYCLE_CAS_LOCK").is_none() {
        // Someone else's file (or one this user cannot open) at the shared path.
        if let Some(home) = std::env::var_os("HOME").map(PathBuf::from) {
            let dir = home.join(".cache");
            let _ = std::fs::create_dir_all(&dir);
            path = dir.join("unicycle-symbolica.lock");
            file = open(&path);
        }
    }
    let file = file?;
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
            // Walks of an expression tree recurse once per level; the model language bounds
            // the depth (expr::MAX_DEPTH, MAX_TREE_DEPTH), and this stack holds that depth with room
            // to spare even unoptimized (the pages are only reserved, not used).
            .stack_size(256 << 20)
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
