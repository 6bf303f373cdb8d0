//! Stopping runs from outside: a [`Cancel`] token, made by whoever starts the runs and
//! passed to them, and the command line's Ctrl-C and SIGTERM, which set one. A first
//! request asks the runs to stop after their current step (they then write their folders
//! and a checkpoint, and strata exits with 130); a second signal aborts at once, removing
//! the staging folders of the outputs being written.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// The exit status of an interrupted command (128 + SIGINT, as shells report it).
pub const EXIT_STATUS: u8 = 130;

/// A stop asked of the runs that hold it, after their current step: set by a signal
/// handler ([`install`]), by Python on `KeyboardInterrupt`, or by any caller. Clones share
/// the request. It also knows the staging folders its runs are writing, which an abort
/// removes.
#[derive(Clone, Debug, Default)]
pub struct Cancel {
    shared: Arc<Shared>,
}

#[derive(Debug, Default)]
struct Shared {
    requested: AtomicBool,
    staging: Mutex<Vec<PathBuf>>,
}

impl Cancel {
    /// A token nobody has set yet.
    pub fn new() -> Cancel {
        Cancel::default()
    }

    /// Asks the runs holding this token to stop after their step.
    pub fn cancel(&self) {
        self.shared.requested.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was asked for.
    pub fn is_cancelled(&self) -> bool {
        self.shared.requested.load(Ordering::Relaxed)
    }

    /// Registers a staging folder of a run holding this token, for removal on abort.
    pub(crate) fn stage(&self, folder: PathBuf) {
        self.staging().push(folder);
    }

    /// The folder is no longer staging (committed or removed).
    pub(crate) fn unstage(&self, folder: &Path) {
        self.staging().retain(|f| f != folder);
    }

    /// Removes every staging folder of the runs holding this token, each moved aside
    /// first, so that a run still writing can create nothing more in it.
    pub fn abort(&self) {
        for folder in self.staging().iter() {
            let mut aside = folder.clone().into_os_string();
            aside.push(".aborted");
            let target = match std::fs::rename(folder, &aside) {
                Ok(()) => PathBuf::from(aside),
                Err(_) => folder.clone(),
            };
            let _ = std::fs::remove_dir_all(target);
        }
    }

    fn staging(&self) -> std::sync::MutexGuard<'_, Vec<PathBuf>> {
        self.shared
            .staging
            .lock()
            .unwrap_or_else(|e| e.into_inner())
    }
}

/// Takes over SIGINT and SIGTERM for the rest of the process: the first sets `cancel`, a
/// second aborts its runs and exits.
pub fn install(cancel: &Cancel) -> std::io::Result<()> {
    let mut signals = Signals::new([SIGINT, SIGTERM])?;
    let cancel = cancel.clone();
    std::thread::spawn(move || {
        for _ in signals.forever() {
            if cancel.is_cancelled() {
                eprintln!("\nstrata: interrupted again: aborting, nothing more is written");
                cancel.abort();
                std::process::exit(i32::from(EXIT_STATUS));
            }
            cancel.cancel();
            eprintln!(
                "\nstrata: interrupted: stopping after the current step and writing what was \
                 reached, with a checkpoint (`strata resume`); interrupt again to abort"
            );
        }
    });
    Ok(())
}
