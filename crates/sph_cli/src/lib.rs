//! Headless runner for the bevy_sph core: scene files, and the peer benchmark's engine-neutral
//! dam-break spec. The `sph` binary is a thin command line over this library.

pub mod dambreak;
pub mod scene_file;
pub mod system;
