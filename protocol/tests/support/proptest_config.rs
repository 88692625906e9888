//! The proptest settings of every crate's property tests (each includes this file with
//! `#[path]`).
//!
//! A failure seen once can be replayed: proptest records the seed of every failing case in
//! the crate's `proptest-regressions/` (commit that file with the fix) and runs those cases
//! first on every later run. Where the cases come from:
//! - `PROPTEST_RNG_SEED=N`: from seed N, anywhere (to replay a run whose seed was printed);
//! - in CI (`CI` set, as `.ci/run` runs): from [`CI_SEED`], so that every clean clone draws the
//!   same cases and whether a submission lands does not depend on where it runs;
//! - otherwise a random seed each run, so that local runs keep exploring new cases.

use proptest::test_runner::{Config as ProptestConfig, FileFailurePersistence, RngSeed};

/// The seed of every property's cases in CI.
pub const CI_SEED: u64 = 0x75a7_5132;

/// `cases` cases (or `PROPTEST_CASES`), with shrinking kept short and failures recorded.
pub fn config(cases: u32) -> ProptestConfig {
    // The default reads PROPTEST_CASES and PROPTEST_RNG_SEED from the environment.
    let default = ProptestConfig::default();
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(cases);
    ProptestConfig {
        cases,
        // Shrinking a failure of these fast properties takes seconds; keep it short anyway.
        max_shrink_iters: 2048,
        rng_seed: seed(default.rng_seed, std::env::var_os("CI").is_some()),
        failure_persistence: Some(Box::new(FileFailurePersistence::SourceParallel(
            "proptest-regressions",
        ))),
        ..default
    }
}

/// The seed asked for in the environment, else [`CI_SEED`] in CI, else a random one.
fn seed(from_environment: RngSeed, in_ci: bool) -> RngSeed {
    match from_environment {
        RngSeed::Random if in_ci => RngSeed::Fixed(CI_SEED),
        asked => asked,
    }
}
