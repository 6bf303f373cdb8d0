//! Ctrl-C and SIGTERM: the first asks the running models to stop after their current step
//! (they then write their folders and a checkpoint, and strata exits with 130); a second
//! aborts at once, removing the staging folders of the outputs being written.

use std::cell::RefCell;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// The exit status of an interrupted command (128 + SIGINT, as shells report it).
pub const EXIT_STATUS: u8 = 130;

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Staging folders being written, removed by an abort.
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Takes over SIGINT and SIGTERM for the rest of the process.
pub fn install() -> std::io::Result<()> {
    let mut signals = Signals::new([SIGINT, SIGTERM])?;
    std::thread::spawn(move || {
        for _ in signals.forever() {
            if REQUESTED.swap(true, Ordering::SeqCst) {
                eprintln!("\nstrata: interrupted again: aborting, nothing more is written");
                let staging = STAGING.lock().unwrap_or_else(|e| e.into_inner());
                for folder in staging.iter() {
                    // Moved aside first: the run, still writing, can then create nothing
                    // more in it.
                    let mut aside = folder.clone().into_os_string();
                    aside.push(".aborted");
                    let target = match std::fs::rename(folder, &aside) {
                        Ok(()) => PathBuf::from(aside),
                        Err(_) => folder.clone(),
                    };
                    let _ = std::fs::remove_dir_all(target);
                }
                std::process::exit(i32::from(EXIT_STATUS));
            }
            eprintln!(
                "\nstrata: interrupted: stopping after the current step and writing what was \
                 reached, with a checkpoint (`strata resume`); interrupt again to abort"
            );
        }
    });
    Ok(())
}

/// Whether an interruption was asked for: by a signal, or of this thread's runs.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
        || TOKEN.with(|t| {
            t.borrow()
                .as_ref()
                .is_some_and(|f| f.load(Ordering::Relaxed))
        })
}

/// Registers a staging folder for removal on abort.
pub fn stage(folder: PathBuf) {
    STAGING
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(folder);
}

/// The folder is no longer staging (committed or removed).
pub fn unstage(folder: &std::path::Path) {
    STAGING
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|f| f != folder);
}

thread_local! {
    /// A stop asked of the runs of this thread alone (see [`with_token`]).
    static TOKEN: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// Runs `work` on this thread with `token`: setting it stops the runs `work` makes after
/// their step, as a first Ctrl-C stops every run. For a host that handles the signal
/// itself and runs several runs at once (the Python module, on `KeyboardInterrupt`).
pub fn with_token<T>(token: Arc<AtomicBool>, work: impl FnOnce() -> T) -> T {
    TOKEN.with(|t| *t.borrow_mut() = Some(token));
    let value = work();
    TOKEN.with(|t| *t.borrow_mut() = None);
    value
}
