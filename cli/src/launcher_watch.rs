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

/// Makes stderr unable to stop the process. A child's stderr is a pipe to its
/// launcher: a launcher that died closed it, so the next log line would end
/// the child by SIGPIPE before it could stop cleanly (SIGPIPE is ignored: the
/// write fails); a launcher that is stopped (SIGSTOP) reads nothing, so a
/// full pipe would block the next log line and with it the sim's ticks or the
/// recorder (the pipe is made non-blocking: lines that do not fit are
/// dropped). Every write to stderr in a process ignores its error.
#[allow(unsafe_code)]
pub fn make_stderr_harmless() {
    // SAFETY: called first in the process, before any thread exists; SIG_IGN
    // is always a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
    }
    if std::env::var_os(LAUNCHER_PID_ENV).is_some() && stderr_is_a_pipe() {
        // SAFETY: fcntl on fd 2 with F_GETFL/F_SETFL reads and sets its flags
        // only; the pipe's open file description belongs to this child alone
        // (the launcher made one pipe per child).
        unsafe {
            let flags = libc::fcntl(libc::STDERR_FILENO, libc::F_GETFL);
            if flags >= 0 {
                libc::fcntl(libc::STDERR_FILENO, libc::F_SETFL, flags | libc::O_NONBLOCK);
            }
        }
    }
}

/// Whether fd 2 is a pipe (not a terminal or file shared with a shell).
#[allow(unsafe_code)]
fn stderr_is_a_pipe() -> bool {
    // SAFETY: fstat writes only into the zeroed struct it is given.
    unsafe {
        let mut stat: libc::stat = std::mem::zeroed();
        libc::fstat(libc::STDERR_FILENO, &mut stat) == 0
            && stat.st_mode & libc::S_IFMT == libc::S_IFIFO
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
