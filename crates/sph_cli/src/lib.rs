//! Headless runner for the bevy_sph core: scene files, the peer benchmark's dam-break spec.
pub mod dambreak;
