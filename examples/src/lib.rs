//! The examples are in `examples/`; run one with `cargo run --release -p examples --example NAME`.
