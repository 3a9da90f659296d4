//! Real-time mode's operating-system settings for the sim and controller
//! processes: pinning to a CPU (`timing.sim_cpu`, `timing.controller_cpu`) and
//! SCHED_FIFO priority (`timing.realtime_priority`). Where the OS refuses
//! (no CAP_SYS_NICE, a CPU outside the process's set) the process says so and
//! runs on normally: a slower tick is counted, never hidden.

use granhop_config::{ClockMode, TimingSection};

/// Applies the settings that concern `process` (`sim` or `controller`).
pub fn apply(process: &str, timing: &TimingSection) {
    if timing.mode != ClockMode::RealTime {
        return;
    }
    let cpu = match process {
        "sim" => timing.sim_cpu,
        "controller" => timing.controller_cpu,
        _ => return,
    };
    if let Some(cpu) = cpu {
        match pin_to_cpu(cpu) {
            Ok(()) => tracing::info!(cpu, "pinned to CPU"),
            Err(e) => tracing::warn!(cpu, error = %e, "cannot pin to CPU; running unpinned"),
        }
    }
    let priority = timing.realtime_priority;
    if priority > 0 {
        match set_fifo_priority(priority) {
            Ok(()) => tracing::info!(priority, "SCHED_FIFO"),
            Err(e) => tracing::warn!(
                priority,
                error = %e,
                "cannot use SCHED_FIFO (needs CAP_SYS_NICE or an rtprio limit); normal scheduling"
            ),
        }
    }
}

/// Pins the calling process (all its threads created afterwards) to `cpu`.
#[allow(unsafe_code)]
fn pin_to_cpu(cpu: usize) -> std::io::Result<()> {
    // SAFETY: `set` is a plain bit set, zeroed then filled by the libc macros
    // for an index they bound-check against CPU_SETSIZE; the pointer and size
    // passed are those of that local, valid for the call.
    let result = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_ZERO(&mut set);
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if result == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Puts the calling process under SCHED_FIFO at `priority` (1–99).
#[allow(unsafe_code)]
fn set_fifo_priority(priority: u8) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: a valid, initialised `sched_param` is passed by reference for
    // the duration of the call; pid 0 is the calling process.
    let result = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if result == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}
