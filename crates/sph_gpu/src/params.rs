//! The uniform block every pass reads (`Params` in `shaders/common.wgsl`) and the slots of
//! the control buffer the passes write their counts and reductions to.

use bytemuck::{Pod, Zeroable};

/// Most kill volumes the GPU world takes (the uniform block holds their corners).
pub const MAX_KILL_VOLUMES: usize = 8;

/// The uniform block, laid out as `Params` in `common.wgsl` (vec4 fields only).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct Params {
    /// n, table size, boundary particles, kernel kind (0 cubic, 1 Wendland C2).
    pub counts: [u32; 4],
    /// h, 1/h, V, W(0).
    pub kern: [f32; 4],
    /// Kernel constants k and l, DFSPH factor epsilon, coincident distance.
    pub kern2: [f32; 4],
    /// dt, ρ0, 10 ν V (0: no viscosity), 0.01 h².
    pub step: [f32; 4],
    /// Gravity and the separation speed (0: guard off).
    pub gravity: [f32; 4],
    pub domain_min: [f32; 4],
    pub domain_max: [f32; 4],
    /// Density tolerance, divergence tolerance, WCSPH stiffness, WCSPH exponent.
    pub solve: [f32; 4],
    /// Min and max density iterations, max divergence iterations, kill volumes.
    pub iters: [u32; 4],
    /// Kill volume corners (min, max) per volume.
    pub kill: [[f32; 4]; 2 * MAX_KILL_VOLUMES],
    /// Neighbour list entries per particle (0: no lists), unused ×3.
    pub lists: [u32; 4],
    /// Surface tension γ (m/s², 0: off), adhesion β (m/s², 0: off), cohesion weight λ V,
    /// boundary friction 10 ν_b (0: off).
    pub effects: [f32; 4],
    /// Cohesion kernel 32/(π h⁹) and h⁶/64, adhesion kernel 0.007/h^3.25, λ.
    pub effect_kernels: [f32; 4],
    /// XSPH ε V (0: off), unused ×3.
    pub xsph: [f32; 4],
}

/// Slots of the control buffer (`C_*` in `common.wgsl`).
pub(crate) mod slot {
    pub const NON_FINITE: usize = 0;
    pub const REMOVED: usize = 1;
    pub const CLAMPED: usize = 2;
    pub const DIV_ITER: usize = 3;
    pub const DIV_DONE: usize = 4;
    pub const DEN_ITER: usize = 5;
    pub const DEN_DONE: usize = 6;
    // 7: the divergence solve's last mean error (C_DIV_ERR), kept on the device only
    pub const DEN_ERR: usize = 8;
    pub const ERR_AVG: usize = 9;
    pub const ERR_MAX: usize = 10;
    pub const NEIGHBORS: usize = 11;
    pub const VMAX2: usize = 12;
    pub const V2_SUM: usize = 13;
    pub const LIVE: usize = 14;
    pub const DIV_CAPPED: usize = 15;
    pub const DEN_CAPPED: usize = 16;
    /// Slots in the buffer (`CONTROL_SLOTS`).
    pub const COUNT: usize = 32;
}
