//! A child's last words: the one line that says why it failed, kept where the process that
//! started it can read it after the exit, so that the world names the real cause ("agent 3
//! crashed during start-up: process exited with code 1: cannot open service ...") instead
//! of an exit code, while the child's standard error still goes to the user's terminal.
//!
//! The world gives each child an in-memory file as descriptor [`FD`] and says so in
//! [`ENV`]; every error the child logs (see [`crate::logging`]) replaces what is there, so
//! the file holds the last one, the error the process exits with. A process started any
//! other way has no such file and says nothing.

use std::os::fd::{AsRawFd as _, RawFd};

/// The environment variable that gives the descriptor of the file, when there is one.
pub const ENV: &str = "UAVSIM_LAST_WORDS_FD";

/// The descriptor the world puts the file at in every child.
pub const FD: RawFd = 3;

/// The name of the in-memory file: a descriptor is written to only when it is this file, so
/// that a wrapper script that reused the number for something else loses nothing.
pub const NAME: &str = "uavsim-last-words";

/// The most that is kept, bytes: one line of an error and its causes.
pub const MAX_BYTES: usize = 2048;

/// Replaces this process's last words with `line` (cut to [`MAX_BYTES`] at a character
/// boundary); does nothing without the file. Never fails: a child that cannot say why it
/// failed still fails.
pub fn say(line: &str) {
    if let Some(fd) = std::env::var(ENV)
        .ok()
        .and_then(|v| v.parse::<RawFd>().ok())
    {
        say_to(fd, line);
    }
}

/// [`say`] to the descriptor `fd`, when it is the file.
fn say_to(fd: RawFd, line: &str) {
    if !is_last_words_file(fd) {
        return;
    }
    let mut end = line.len().min(MAX_BYTES);
    while !line.is_char_boundary(end) {
        end -= 1;
    }
    let bytes = &line.as_bytes()[..end];
    // SAFETY: pwrite and ftruncate on a descriptor this process holds, with a buffer of
    // `bytes.len()` valid bytes; neither keeps the pointer.
    unsafe {
        if libc::pwrite(fd, bytes.as_ptr().cast(), bytes.len(), 0) == bytes.len() as isize {
            libc::ftruncate(fd, bytes.len() as libc::off_t);
        }
    }
}

/// True when `fd` is the in-memory file [`NAME`].
fn is_last_words_file(fd: RawFd) -> bool {
    std::fs::read_link(format!("/proc/self/fd/{fd}")).is_ok_and(|target| {
        target
            .to_string_lossy()
            .starts_with(&format!("/memfd:{NAME}"))
    })
}

/// A fresh, empty file for a child's last words (closed on exec: the child gets it through
/// [`give_to_child`]).
pub fn create() -> std::io::Result<std::fs::File> {
    use std::os::fd::FromRawFd as _;
    let name = std::ffi::CString::new(NAME).map_err(std::io::Error::other)?;
    // SAFETY: memfd_create takes a NUL-terminated name and flags and returns a new fd or -1.
    let fd = unsafe { libc::memfd_create(name.as_ptr(), libc::MFD_CLOEXEC) };
    if fd < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: fd is a fresh descriptor that nothing else owns.
    Ok(unsafe { std::fs::File::from_raw_fd(fd) })
}

/// Which file `file` is (its device and inode), for [`give_to_child`] to recognise it.
pub fn identity(file: &std::fs::File) -> std::io::Result<(u64, u64)> {
    use std::os::unix::fs::MetadataExt as _;
    let meta = file.metadata()?;
    Ok((meta.dev(), meta.ino()))
}

/// In a forked child before exec: puts the descriptor `file`, whose [`identity`] the parent
/// took, at [`FD`], kept open across exec. Gives nothing, and fails nothing, when `file` is no
/// longer that file (the child's standard streams were set up over its number, in a parent
/// started without them) or when [`FD`] is a pipe (the one through which the parent learns
/// that exec failed, in a parent whose other threads freed the number): the child then
/// simply has no last words.
///
/// # Safety
/// Only between fork and exec (a `pre_exec` hook), where it calls only fstat, dup2 and fcntl,
/// which are async-signal-safe.
pub unsafe fn give_to_child(file: RawFd, identity: (u64, u64)) -> std::io::Result<()> {
    // SAFETY: fstat into zeroed stat buffers, dup2 and fcntl on descriptors of this process.
    unsafe {
        let mut stat: libc::stat = core::mem::zeroed();
        if libc::fstat(file, &mut stat) != 0 || (stat.st_dev, stat.st_ino) != identity {
            return Ok(());
        }
        let mut at_fd: libc::stat = core::mem::zeroed();
        if file != FD
            && libc::fstat(FD, &mut at_fd) == 0
            && at_fd.st_mode & libc::S_IFMT == libc::S_IFIFO
        {
            return Ok(());
        }
        if file == FD {
            // dup2 onto itself would keep close-on-exec.
            let flags = libc::fcntl(FD, libc::F_GETFD);
            if flags < 0 || libc::fcntl(FD, libc::F_SETFD, flags & !libc::FD_CLOEXEC) < 0 {
                return Err(std::io::Error::last_os_error());
            }
        } else if libc::dup2(file, FD) < 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// What a child left in `file`: its last error line, trimmed, or `None` when it said
/// nothing.
pub fn read(file: &std::fs::File) -> Option<String> {
    let mut buf = vec![0u8; MAX_BYTES];
    // SAFETY: pread into a buffer of `buf.len()` bytes this function owns.
    let n = unsafe { libc::pread(file.as_raw_fd(), buf.as_mut_ptr().cast(), buf.len(), 0) };
    let n = usize::try_from(n).ok()?;
    let text = String::from_utf8_lossy(&buf[..n]);
    // One line: the first of a message that spans several.
    let line = text.lines().map(str::trim).find(|l| !l.is_empty())?;
    Some(line.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_file_says_nothing_and_the_last_words_replace_the_earlier() {
        let file = create().unwrap();
        assert_eq!(read(&file), None);
        let fd = file.as_raw_fd();
        say_to(fd, "cannot open service a long name: too many open files");
        assert_eq!(
            read(&file).as_deref(),
            Some("cannot open service a long name: too many open files")
        );
        say_to(fd, "behaviour failed\nwith a second line");
        assert_eq!(read(&file).as_deref(), Some("behaviour failed"));
        let long = "é".repeat(MAX_BYTES);
        say_to(fd, &long);
        let kept = read(&file).unwrap();
        assert!(kept.len() <= MAX_BYTES && kept.chars().all(|c| c == 'é'));
        // A descriptor that is not the file is never written to.
        let other = tempfile_in_proc();
        say_to(other.as_raw_fd(), "not for this file");
        assert_eq!(other.metadata().unwrap().len(), 0);
    }

    /// An ordinary in-memory file of another name.
    fn tempfile_in_proc() -> std::fs::File {
        use std::os::fd::FromRawFd as _;
        // SAFETY: as in `create`.
        let fd = unsafe { libc::memfd_create(c"not-last-words".as_ptr(), libc::MFD_CLOEXEC) };
        assert!(fd >= 0);
        // SAFETY: a fresh descriptor.
        unsafe { std::fs::File::from_raw_fd(fd) }
    }
}
