//! What every process that attaches to a world's run can fail at: an agent, the radio and a
//! host's gateway each read a launch description from standard input, join the run's
//! iceoryx2 namespace, open the world's services, and exchange samples every tick. Their
//! error enums hold an [`AttachError`] for these, beside what is their own, and get `?` on
//! each source through [`attach_error_conversions!`].

use crate::ipc::JoinError;
use crate::lockstep::{OpenError, TransferError};
// Named here for the macro, whose users need not depend on the model crate.
pub use model::mission::LaunchError;
use std::alloc::{GlobalAlloc, Layout, System};

/// Why a process could not attach to a run, or lost it.
#[derive(Debug, thiserror::Error)]
pub enum AttachError {
    /// Standard input did not hold a launch description (the world starts these processes).
    #[error(transparent)]
    Launch(#[from] LaunchError),
    /// Signal handling, the iceoryx2 node or the run name failed.
    #[error(transparent)]
    Join(#[from] JoinError),
    /// The world's services could not be opened.
    #[error(transparent)]
    Open(#[from] OpenError),
    /// Sending or receiving failed.
    #[error(transparent)]
    Transfer(#[from] TransferError),
}

/// Implements `From` of each of [`AttachError`]'s sources for an error enum `$error` with a
/// variant `Attach(AttachError)`, so that `?` takes them straight to it.
#[macro_export]
macro_rules! attach_error_conversions {
    ($error:ty) => {
        $crate::attach_error_conversions!(@one $error, $crate::attach::LaunchError);
        $crate::attach_error_conversions!(@one $error, $crate::ipc::JoinError);
        $crate::attach_error_conversions!(@one $error, $crate::lockstep::OpenError);
        $crate::attach_error_conversions!(@one $error, $crate::lockstep::TransferError);
    };
    (@one $error:ty, $source:ty) => {
        impl From<$source> for $error {
            fn from(source: $source) -> Self {
                Self::Attach($crate::attach::AttachError::from(source))
            }
        }
    };
}

/// The exit code of an agent that could not allocate memory (over its `[Global]
/// agentMemoryLimit`): the world marks it `crashed` with cause `memory`.
pub const EXIT_OUT_OF_MEMORY: u8 = 86;

/// The allocator of agent processes: the system's, but an allocation that fails ends the
/// process at once with [`EXIT_OUT_OF_MEMORY`] (after one line on standard error, written
/// without allocating) instead of an abort, so that the world can tell a memory death from
/// a crash. uavsim's own executable installs it; a user's agent executable in Rust does with
///
/// ```ignore
/// #[global_allocator]
/// static ALLOCATOR: protocol::attach::ExitWhenOutOfMemory = protocol::attach::ExitWhenOutOfMemory;
/// ```
pub struct ExitWhenOutOfMemory;

impl ExitWhenOutOfMemory {
    #[cold]
    fn exit(&self) -> ! {
        const LINE: &[u8] = b"uavsim: error: an allocation failed: over the agent's memory limit ([Global] agentMemoryLimit)\n";
        // SAFETY: write and _exit need no allocation and are safe from any state.
        unsafe {
            libc::write(2, LINE.as_ptr().cast(), LINE.len());
            libc::_exit(i32::from(EXIT_OUT_OF_MEMORY))
        }
    }
}

// SAFETY: every call is the system allocator's, with the same layout; a null result ends the
// process instead of returning.
unsafe impl GlobalAlloc for ExitWhenOutOfMemory {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            self.exit();
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc_zeroed(layout) };
        if p.is_null() {
            self.exit();
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p.is_null() {
            self.exit();
        }
        p
    }
}
