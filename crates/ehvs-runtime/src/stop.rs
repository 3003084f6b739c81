//! Stop requests: a shared flag the control loop and the rig server poll,
//! and [`stop_on_signals`], which sets it on Ctrl-C (SIGINT) or SIGTERM
//! and keeps which of them it was ([`StopFlag::cause`]: the exit status
//! of `ehvs run` says how the run ended).

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

/// Why a stop was requested.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCause {
    /// [`StopFlag::request`] (by the program itself).
    Requested,
    /// SIGINT (Ctrl-C).
    Interrupt,
    /// SIGTERM.
    Terminate,
}

impl StopCause {
    fn code(self) -> u8 {
        match self {
            Self::Requested => 1,
            Self::Interrupt => 2,
            Self::Terminate => 15,
        }
    }

    /// The signal's name, or "stop request".
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Requested => "stop request",
            Self::Interrupt => "SIGINT",
            Self::Terminate => "SIGTERM",
        }
    }
}

/// A shared stop request (cheap to clone; all clones see one flag). The
/// first cause set is kept.
#[derive(Debug, Clone, Default)]
pub struct StopFlag(Arc<AtomicU8>);

impl StopFlag {
    /// A flag not yet requested.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Requests a stop.
    pub fn request(&self) {
        self.request_by(StopCause::Requested);
    }

    /// Requests a stop for `cause` (kept only if no stop was requested
    /// before).
    pub fn request_by(&self, cause: StopCause) {
        let _ = self
            .0
            .compare_exchange(0, cause.code(), Ordering::SeqCst, Ordering::SeqCst);
    }

    /// True once a stop was requested.
    #[must_use]
    pub fn is_requested(&self) -> bool {
        self.0.load(Ordering::SeqCst) != 0
    }

    /// Why the stop was requested, if it was.
    #[must_use]
    pub fn cause(&self) -> Option<StopCause> {
        match self.0.load(Ordering::SeqCst) {
            0 => None,
            2 => Some(StopCause::Interrupt),
            15 => Some(StopCause::Terminate),
            _ => Some(StopCause::Requested),
        }
    }
}

/// Sets `flag` when the process receives SIGINT (Ctrl-C) or SIGTERM (on
/// other platforms: Ctrl-C only). The handlers are installed before this
/// returns, so no signal after it is lost; from then on the signals no
/// longer terminate the process, the owner of the flag must stop. A
/// background thread (running a small tokio runtime) waits for them for the
/// rest of the process.
///
/// # Errors
/// The operating system's error if the runtime, the handlers or the thread
/// cannot be created.
pub fn stop_on_signals(flag: StopFlag) -> std::io::Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .build()?;
    #[cfg(unix)]
    let (mut interrupt, mut terminate) = {
        use tokio::signal::unix::{SignalKind, signal};
        let _guard = rt.enter();
        (
            signal(SignalKind::interrupt())?,
            signal(SignalKind::terminate())?,
        )
    };
    std::thread::Builder::new()
        .name("ehvs-signals".into())
        .spawn(move || {
            let cause = rt.block_on(async move {
                #[cfg(unix)]
                let cause = tokio::select! {
                    _ = interrupt.recv() => StopCause::Interrupt,
                    _ = terminate.recv() => StopCause::Terminate,
                };
                #[cfg(not(unix))]
                let cause = {
                    let _ = tokio::signal::ctrl_c().await;
                    StopCause::Interrupt
                };
                cause
            });
            flag.request_by(cause);
        })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_cause_is_kept_by_every_clone() {
        let flag = StopFlag::new();
        assert_eq!(flag.cause(), None);
        assert!(!flag.is_requested());
        let other = flag.clone();
        other.request_by(StopCause::Terminate);
        flag.request_by(StopCause::Interrupt);
        flag.request();
        assert!(flag.is_requested());
        assert_eq!(flag.cause(), Some(StopCause::Terminate));
        assert_eq!(other.cause().map(StopCause::name), Some("SIGTERM"));
    }
}
