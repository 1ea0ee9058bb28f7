//! Fixtures shared by the workspace's tests, benches and suites.
//!
//! Nothing here is part of a product: the plugin, the app and the core never depend on this
//! crate. It holds what more than one harness needs, so that no test copies another's helpers:
//!
//! | module | what it holds |
//! | --- | --- |
//! | [`counting_alloc`] | a global allocator that counts what a step allocates |
//! | [`rng`] | a seeded random generator for property tests and random clouds |
//! | [`tank`] | closed tanks of boundary particles, the dam's gate, the bulk's extent |
//! | [`reference`](mod@reference) | experimental reference data (the dam-break surge front) |
//! | [`hydrostatic`] | the pressure read-out of a tank at rest against ρ0 g h |

pub mod counting_alloc;
pub mod hydrostatic;
pub mod reference;
pub mod rng;
pub mod tank;
