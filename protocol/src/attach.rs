//! What every process that attaches to a world's run can fail at: an agent, the radio and a
//! host's gateway each read a launch description from standard input, join the run's
//! iceoryx2 namespace, open the world's services, and exchange samples every tick. Their
//! error enums hold an [`AttachError`] for these, beside what is their own, and get `?` on
//! each source through [`attach_error_conversions!`].

use crate::ipc::JoinError;
use crate::lockstep::{OpenError, TransferError};
use crate::mission::LaunchError;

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
        $crate::attach_error_conversions!(@one $error, $crate::mission::LaunchError);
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
