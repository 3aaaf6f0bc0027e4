//! Ctrl-C, SIGTERM and SIGHUP (a closed terminal or SSH connection), for every command: the
//! temporary files being written are removed and the process ends with the shell's code for the
//! signal (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP), so no output is ever left
//! half-written or half a set.
//!
//! The work stops at once, wherever it is (building a table from samples included), unless a
//! batch has started correcting photos ([`allow_grace`]): then it first gets a moment to stop
//! cleanly between steps and print its summary; a photo still in progress after it is
//! abandoned. A second signal ends the process at once, the same way.
//!
//! The handler writes its one line to stderr: no command may hold stderr's lock across long
//! work, or the line (and so the exit) would wait for it.

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU64, Ordering};
use std::time::Duration;

/// The first signal received, 0 before any.
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// Set when a command has stopped its work and only reports: a signal no longer cuts it short.
static FINISHING: AtomicBool = AtomicBool::new(false);

/// How long the command may take to stop by itself after the first signal, milliseconds.
static GRACE_MS: AtomicU64 = AtomicU64::new(0);

/// The temporary files being written. The lock is held while one is created and while outputs
/// are renamed into place, so the signal's clean-up never races either: it removes what is
/// registered, and nothing is renamed after it.
static PARTIALS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Installs the handler. Failing to install it leaves the default (the process ends), which
/// still leaves no partial output under an output's name, only the temporary file.
pub fn install() {
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    std::thread::spawn(move || {
        for signal in signals.forever() {
            if SIGNAL
                .compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst)
                .is_err()
            {
                abandon(true);
            }
            let grace = Duration::from_millis(GRACE_MS.load(Ordering::SeqCst));
            if grace.is_zero() {
                abandon(false);
            }
            std::thread::spawn(move || {
                std::thread::sleep(grace);
                abandon(false);
            });
        }
    });
}

/// From now on, the first signal gives the command `grace` to stop by itself (it checks
/// [`interrupted`] between its steps) before its work is abandoned.
pub fn allow_grace(grace: Duration) {
    GRACE_MS.store(
        u64::try_from(grace.as_millis()).unwrap_or(u64::MAX),
        Ordering::SeqCst,
    );
}

/// Removes every temporary file and ends the process with the signal's code; unless the
/// command is only reporting by now and `force` is not set (a second signal).
fn abandon(force: bool) {
    let partials = PARTIALS.lock().unwrap_or_else(|e| e.into_inner());
    if FINISHING.load(Ordering::SeqCst) && !force {
        return;
    }
    for path in partials.iter() {
        let _ = std::fs::remove_file(path);
    }
    // The one place besides `main` that reports: the process ends here. After SIGHUP the
    // terminal may be gone, so a failed write is no reason not to exit.
    let _ = writeln!(
        std::io::stderr(),
        "interrupted: stopped the work in progress; nothing of it was written"
    );
    std::process::exit(exit_status());
}

/// Whether Ctrl-C (or SIGTERM) was received.
pub fn interrupted() -> bool {
    SIGNAL.load(Ordering::SeqCst) != 0
}

/// The command has stopped its work and reports what it did; a first signal no longer ends it.
pub fn finishing() {
    let _partials = PARTIALS.lock().unwrap_or_else(|e| e.into_inner());
    FINISHING.store(true, Ordering::SeqCst);
}

fn exit_status() -> i32 {
    128 + SIGNAL.load(Ordering::SeqCst)
}

/// The process's exit code after an interruption: 128 plus the signal's number.
pub fn exit_code() -> ExitCode {
    ExitCode::from(u8::try_from(exit_status()).unwrap_or(130))
}

/// Runs `create` (which makes the temporary file it returns the path of) with the lock held,
/// and registers the file for removal on a signal.
pub fn create_partial<T>(
    create: impl FnOnce() -> std::io::Result<(T, PathBuf)>,
) -> std::io::Result<T> {
    let mut partials = PARTIALS.lock().unwrap_or_else(|e| e.into_inner());
    let (made, path) = create()?;
    partials.push(path);
    Ok(made)
}

/// Runs `commit` (which renames temporary files into place) with the lock held, unless a
/// signal came first; then forgets the temporary files `done`. Returns `None` if interrupted.
pub fn commit<T>(done: &[&Path], commit: impl FnOnce() -> T) -> Option<T> {
    let mut partials = PARTIALS.lock().unwrap_or_else(|e| e.into_inner());
    if interrupted() && !FINISHING.load(Ordering::SeqCst) {
        return None;
    }
    let result = commit();
    partials.retain(|p| !done.contains(&p.as_path()));
    Some(result)
}

/// Forgets a temporary file that was removed without being committed.
pub fn forget(path: &Path) {
    let mut partials = PARTIALS.lock().unwrap_or_else(|e| e.into_inner());
    partials.retain(|p| p != path);
}
