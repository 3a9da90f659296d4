//! A process of a run ends with its launcher: `granhop run` names itself in
//! [`LAUNCHER_PID_ENV`], and each child asks the kernel for SIGTERM when its
//! parent dies (`PR_SET_PDEATHSIG`), so a launcher killed with SIGKILL leaves
//! no orphan: every child stops as on Ctrl-C (the sim publishes its final
//! state, the recorder drains and closes a readable file, iceoryx2's files
//! are removed).

/// The environment variable holding the launcher's pid, set for its children.
pub const LAUNCHER_PID_ENV: &str = "GRANHOP_LAUNCHER_PID";

/// Arranges SIGTERM for this process when the launcher that started it dies;
/// nothing for a process started by hand (no [`LAUNCHER_PID_ENV`]). If the
/// launcher is already gone (it died before this call), the process ends now.
pub fn end_with_launcher() {
    let Some(launcher) = std::env::var(LAUNCHER_PID_ENV)
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    else {
        return;
    };
    if let Err(e) = term_on_parent_death() {
        tracing::warn!(error = %e, "cannot ask to be stopped with the launcher");
    }
    // The parent changes (to a reaper) once the launcher has died.
    if std::os::unix::process::parent_id() != launcher {
        tracing::warn!(launcher, "the launcher is gone: stopping");
        terminate_self();
    }
}

/// Makes writes to a closed stderr fail instead of killing the process: a
/// child's stderr is a pipe to its launcher, and a launcher that died closed
/// it, so the next log line would end the child by SIGPIPE before it could
/// stop cleanly. Every write to stderr in a process ignores its error.
#[allow(unsafe_code)]
pub fn survive_closed_stderr() {
    // SAFETY: called first in the process, before any thread exists; SIG_IGN
    // is always a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
    }
}

/// `prctl(PR_SET_PDEATHSIG, SIGTERM)`.
#[allow(unsafe_code)]
fn term_on_parent_death() -> std::io::Result<()> {
    let signal = libc::c_ulong::try_from(libc::SIGTERM).unwrap_or(15);
    // SAFETY: PR_SET_PDEATHSIG takes a signal number by value and reads or
    // writes no memory of this process.
    let result = unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, signal, 0, 0, 0) };
    if result == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Ends this process as SIGTERM would (it has opened nothing yet).
fn terminate_self() -> ! {
    std::process::exit(128 + libc::SIGTERM)
}
