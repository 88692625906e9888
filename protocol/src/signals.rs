//! Termination signals, owned by uavsim rather than iceoryx2.
//!
//! The handler only records the signal, so that the process finishes its tick, writes what
//! it must and drops its iceoryx2 ports (which removes their shared memory). It is installed
//! without `SA_RESTART`, so a blocking wait returns early and the loop sees the request.
//! A second signal asks for more: stop at once ([`stop_at_once`]), as a second Ctrl-C does
//! in most tools, for a user who will not wait for the results to be written.

use std::sync::atomic::{AtomicI32, AtomicU32, Ordering};

static LAST_SIGNAL: AtomicI32 = AtomicI32::new(0);
static SIGNALS: AtomicU32 = AtomicU32::new(0);

extern "C" fn record_signal(signal: libc::c_int) {
    LAST_SIGNAL.store(signal, Ordering::SeqCst);
    SIGNALS.fetch_add(1, Ordering::SeqCst);
}

/// Records SIGINT and SIGTERM instead of dying on them; see [`termination_signal`].
pub fn install_termination_handlers() -> std::io::Result<()> {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: sigaction with a zeroed struct, an empty mask and a handler that only
        // stores to an atomic, which is async-signal-safe.
        let result = unsafe {
            let mut action: libc::sigaction = core::mem::zeroed();
            action.sa_sigaction = record_signal as *const () as libc::sighandler_t;
            libc::sigemptyset(&mut action.sa_mask);
            action.sa_flags = 0;
            libc::sigaction(signal, &action, core::ptr::null_mut())
        };
        if result != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// The termination signal received so far (SIGINT or SIGTERM), if any.
pub fn termination_signal() -> Option<i32> {
    match LAST_SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        signal => Some(signal),
    }
}

/// True once a second termination signal came: the process ends at once, without
/// finishing what the first one let it finish.
pub fn stop_at_once() -> bool {
    SIGNALS.load(Ordering::SeqCst) >= 2
}

/// Asks the kernel to send SIGTERM to this process when its parent exits (Linux).
/// Returns false when the parent is already gone (the signal would never come).
pub fn terminate_with_parent(expected_parent: u32) -> std::io::Result<bool> {
    // SAFETY: prctl(PR_SET_PDEATHSIG) takes a signal number and has no memory effects.
    let result = unsafe {
        libc::prctl(
            libc::PR_SET_PDEATHSIG,
            libc::SIGTERM as libc::c_ulong,
            0,
            0,
            0,
        )
    };
    if result != 0 {
        return Err(std::io::Error::last_os_error());
    }
    // The parent may have died between our start and the prctl call.
    Ok(parent_pid() == expected_parent)
}

/// True when this process's parent is no longer `expected_parent`. After a termination
/// signal pass a `settle` time: a parent with several threads (a relay, whose Zenoh runtime
/// has its own) sends the death signal when the thread that started this process dies,
/// while its other threads are still dying and `getppid` still names it; the question is
/// asked again until `settle` has passed.
pub fn parent_gone(expected_parent: u32, settle: std::time::Duration) -> bool {
    let deadline = std::time::Instant::now() + settle;
    loop {
        if parent_pid() != expected_parent {
            return true;
        }
        if std::time::Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
}

/// This process's parent process id.
pub fn parent_pid() -> u32 {
    // SAFETY: getppid has no failure modes.
    unsafe { libc::getppid() as u32 }
}
