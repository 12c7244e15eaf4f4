//! The advisory lock on an output directory: one run at a time writes into a DIR.
//!
//! Every command with an output directory (`sweep`, `ensemble`, `demo`, `merge`, `analyse`,
//! `hexagonal`, `two-bubble`) takes an exclusive `flock(2)` on `DIR/.mwfoam.lock` before its
//! work starts and keeps it until the process ends. A second run into the same DIR is
//! refused at once (exit code 1) with a line naming the holder (its process id and command
//! line, which the holder writes into the file). The kernel releases the lock when the
//! holder ends, however it ends (a crash or SIGKILL too), so a lock file left behind never
//! blocks a later run; the file stays in DIR (removing it could let two runs hold locks on
//! two different files).

use crate::util::{command_line, CliError};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The name of the lock file inside an output directory.
pub const LOCK_FILE: &str = ".mwfoam.lock";

/// An output directory locked by this process (released when dropped, or at exit).
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    dir: PathBuf,
    /// The directory did not exist before this run.
    created: bool,
}

impl DirLock {
    /// Create `dir` (and parents) if needed and lock it, or say who holds it.
    pub fn acquire(dir: &Path) -> Result<Self, CliError> {
        let created = !dir.exists();
        crate::util::ensure_dir(dir)?;
        let path = dir.join(LOCK_FILE);
        let cannot = |e: std::io::Error| {
            CliError::Input(format!(
                "{}: cannot open the lock file of the output directory: {e}",
                path.display()
            ))
        };
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(cannot)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = crate::util::single_line(&holder);
                let holder = if holder.is_empty() {
                    "another mwfoam run (it has not yet written its name)".to_string()
                } else {
                    format!("another mwfoam run ({holder})")
                };
                return Err(CliError::Input(format!(
                    "{}: the output directory is in use by {holder}; wait until it ends, or \
                     give another -o DIR",
                    dir.display()
                )));
            }
            Err(TryLockError::Error(e)) => return Err(cannot(e)),
        }
        let me = format!("pid {}: {}\n", std::process::id(), command_line());
        file.set_len(0)
            .and_then(|_| file.seek(SeekFrom::Start(0)))
            .and_then(|_| file.write_all(me.as_bytes()))
            .map_err(cannot)?;
        Ok(Self {
            _file: file,
            dir: dir.to_path_buf(),
            created,
        })
    }

    /// After a failed run: if this run created the directory and left nothing in it but the
    /// lock file, remove both (a refused command leaves no empty directory behind).
    pub fn discard_if_unused(self) {
        if !self.created {
            return;
        }
        let only_lock = std::fs::read_dir(&self.dir).is_ok_and(|entries| {
            entries
                .filter_map(Result::ok)
                .all(|e| e.file_name() == LOCK_FILE)
        });
        if only_lock {
            let _ = std::fs::remove_file(self.dir.join(LOCK_FILE));
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}
