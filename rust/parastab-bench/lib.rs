//! Nothing but a home for the criterion benchmarks of `parastab-core` (`benches/core.rs`):
//! run them with `cargo bench -p parastab-bench`.
