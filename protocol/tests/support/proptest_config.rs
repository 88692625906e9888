//! The proptest settings of every crate's property tests (each includes this file with
//! `#[path]`).

use proptest::test_runner::Config as ProptestConfig;

/// `cases` cases (or `PROPTEST_CASES`), with shrinking kept short.
pub fn config(cases: u32) -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(cases);
    ProptestConfig {
        cases,
        // Shrinking a failure of these fast properties takes seconds; keep it short anyway.
        max_shrink_iters: 2048,
        ..ProptestConfig::default()
    }
}
