//! Real-time scheduling for the loops on Linux: on a loaded machine an ordinary process
//! waits behind compilers and browsers for milliseconds; a SCHED_FIFO thread runs as
//! soon as its timer fires. The loops sleep between ticks, so they cannot starve others.

use std::io;

/// Puts the calling thread under SCHED_FIFO at `priority` (1–99) and locks the process's
/// memory (no page faults mid-loop). Needs root or CAP_SYS_NICE (and CAP_IPC_LOCK).
pub fn set_realtime_priority(priority: i32) -> io::Result<()> {
    if !(1..=99).contains(&priority) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("real-time priority {priority}: must be within 1–99"),
        ));
    }
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: plain system calls on the current thread with a valid, initialised argument.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        return Err(io::Error::last_os_error());
    }
    // SAFETY: as above; the flags are valid constants.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(())
}
