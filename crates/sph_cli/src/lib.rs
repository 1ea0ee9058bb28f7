//! Headless runner for the bevy_sph core: scene files, and the peer benchmark's engine-neutral
//! dam-break spec, the stability suite, the accuracy bench. The `sph` binary is a thin command line over this library.

pub mod accuracy;
pub mod boundary_bench;
pub mod dambreak;
pub mod deep_bench;
pub mod effects_bench;
pub mod executor;
pub mod scene_file;
pub mod stability;
pub mod stability_deep;
pub mod system;
