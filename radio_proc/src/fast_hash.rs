//! A hash for the radio's memo tables, whose keys are small integers the radio makes itself.

use std::hash::{BuildHasherDefault, Hasher};

/// A multiply-and-rotate hash of integer keys (FxHash's): the standard SipHash
/// costs more than the lookup it serves, and no key here comes from outside.
#[derive(Default)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(u64::from(*b));
        }
    }
    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(5) ^ n).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_i64(&mut self, n: i64) {
        self.write_u64(n as u64);
    }
}

/// Builds [`KeyHasher`]s for a `HashMap`.
pub type FastHash = BuildHasherDefault<KeyHasher>;
