//! The files of an iceoryx2 prefix in `/dev/shm`: what a run leaves there, for cleanup and
//! for the tests that show it left nothing.

use std::path::{Path, PathBuf};

/// Where iceoryx2 keeps shared memory on Linux.
pub const SHM_DIR: &str = "/dev/shm";

/// Files in `/dev/shm` that belong to `prefix`, iceoryx2's one `global_mgmt` file aside.
/// Tests use it to show that a run left nothing behind.
pub fn shm_files(prefix: &str) -> Vec<PathBuf> {
    shm_files_in(Path::new(SHM_DIR), prefix)
}

fn shm_files_in(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name();
            let name = name.to_string_lossy();
            name.starts_with(prefix) && !name.ends_with("global_mgmt")
        })
        .map(|e| e.path())
        .collect();
    files.sort();
    files
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shm_listing_skips_global_mgmt_and_other_prefixes() {
        let dir = std::env::temp_dir().join(format!("uavsim-shm-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["p_a.data", "p_node.global_mgmt", "q_b.data"] {
            std::fs::write(dir.join(f), b"").unwrap();
        }
        let found = shm_files_in(&dir, "p_");
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(found, vec![dir.join("p_a.data")]);
    }
}
