//! The GPU backend of the SPH core: the same scenes as [`sph::world::FluidWorld`], stepped by
//! wgpu compute shaders (WGSL), without Bevy.
//!
//! ```no_run
//! use sph_gpu::{GpuContext, GpuWorld};
//! # fn run(world: &sph::world::FluidWorld) -> Result<(), sph_gpu::GpuError> {
//! let ctx = GpuContext::headless()?; // or GpuContext::from_device(device, queue, info)
//! let mut gpu = GpuWorld::from_world(&ctx, world)?; // or GpuWorld::from_scene(&ctx, &scene)
//! let frame = gpu.advance(1.0 / 60.0)?; // FrameStats, as FluidWorld::advance
//! let positions = gpu.positions()?; // read back on request, not every step
//! # Ok(()) }
//! ```
//!
//! # One description, two executors
//!
//! [`GpuWorld::from_world`] uploads a CPU world: its particles (positions, velocities,
//! warm-start pressures, ids), settings, step guards, emitters and kill volumes, and its
//! boundary particles with the Akinci volumes the core computes for them
//! (`sph::boundary::Boundaries::prepare`). Static boundary sets are uploaded once; kinematic
//! sets move with their pose and velocities as on the CPU (at the end of each step; moved by
//! the host through [`GpuWorld::boundary_mut`]), and the host places and uploads them again
//! in each step after one moved (with the static ones: a host-side cost proportional to the
//! boundary particles; their velocities enter the solves).
//! [`GpuWorld::from_scene`] builds the world with the core's scene builder first, so both
//! backends take the same scene. [`GpuWorld::write_to`] hands the particles back to a CPU
//! world, so a host that loses its device continues on the CPU with the same particles.
//!
//! The physics is the CPU's, term by term: the cubic spline or Wendland C2 kernel with
//! h = `support_factor` · r, the densities and DFSPH factors of the neighbour build (same
//! factor guard, same coincident-particle gradient rule with a 32-bit pair hash), the DFSPH
//! divergence and density solves in the Jacobi form of Bender & Koschier (non-negative
//! increments, half of last step's κ reused where a particle is compressed or compressing,
//! free-surface threshold of 20 neighbours in the divergence solve), the standard explicit
//! viscosity (the core's default `ViscosityModel::Standard`), the opt-in effects
//! `SurfaceTension` (Akinci et al. 2013: cohesion, curvature from the scaled normals, and
//! adhesion to the boundary particles), `BoundaryFriction` (Akinci et al. 2012) and `Xsph`
//! (Monaghan 1989) with the core's formulation and constants (`EffectSpec::GAME_WATER`
//! declares the viscosity, surface tension and friction), gravity, WCSPH's Tait pressure,
//! the separation-speed guard around each pressure solve, and the time-step control of
//! `FluidWorld::advance` (fixed steps split by the advective and viscous bounds, or CFL steps
//! clamped to [dt_min, dt_max], with the acoustic bound for WCSPH). Statistics go to the same
//! [`sph::stats::StepStats`] and [`sph::stats::FrameStats`] fields; non-finite particles are
//! quarantined and counted in `non_finite`, particles outside the domain or in a kill volume
//! in `removed`. Emitters run on the host (the same `EmitterState::emit` as the CPU) and their
//! particles are appended to the device buffers; the buffers hold the particle budget.
//!
//! # The step on the device
//!
//! 1. **Grid**: a counting sort rebuilt every step. Cells of size h are hashed into T buckets
//!    (T a power of two ≥ 2 × capacity); atomic counts per bucket, an exclusive prefix sum in
//!    three passes (blocks of 1024, block sums, offsets), a scatter that reorders the particles
//!    by bucket. Dead particles (non-finite, outside the domain, in a kill volume) go to an
//!    extra bucket after the last one, so the live count is the prefix sum's last entry and
//!    removal costs nothing more. Neighbour loops check each candidate's cell, so hash
//!    collisions never count a neighbour twice. Boundary particles are sorted into the same
//!    buckets on the host when they are uploaded.
//! 2. **Densities and factors**, which also write each particle's neighbour list (64 entries,
//!    fluid and boundary): the solver passes read the lists instead of walking 27 cells.
//!    A particle with more neighbours (a compressed start) walks the grid in every pass of
//!    that step; on a device whose storage bindings cannot hold the lists every particle
//!    does. On lavapipe the lists made the dam-break step 3.2 times faster (68.5 → 21.7 ms at
//!    840 particles). Each pass writes its own 27-cell walk: one shared walker (a
//!    `walk_next` state machine over the cells or the list, used by every pass) made the
//!    8,192-particle dam-break step 1.2–2.0 times slower on lavapipe (two interleaved
//!    rounds of `sph bench gpu --no-cpu`), so the loops stay written out.
//! 3. **Divergence solve**, 4. **non-pressure forces**: with surface tension, a pass that
//!    writes the scaled normals n_i = h Σ_j V/ρ̂_j ∇W_ij (a buffer of one `vec4` per particle,
//!    allocated only when surface tension is declared); then one pass adds gravity, the
//!    viscosity, cohesion and curvature, adhesion, wall friction and XSPH from the same
//!    neighbour lists, each sum scaled as the CPU's effect scales it (where the CPU runs its
//!    effects: after the divergence solve, from its velocities), 5. **density solve** (or the
//!    WCSPH pressure), each solve followed by the separation guard, 6. **integration** and the
//!    step's statistics (workgroup reductions, then one workgroup over the partial sums).
//!    The wall friction's ν_b bounds the step as on the CPU (`StepLimits::viscous`).
//!
//! # Convergence checks
//!
//! An iteration is three dispatches: residuals and increments with a workgroup sum of the
//! error, one workgroup that finishes the sum, applies the CPU's stop rule
//! (`error ≤ tolerance` and at least the minimum iterations, or the cap) and counts the
//! iteration, and the velocity/κ update. Once the stop rule fires, the remaining dispatches of
//! an encoded batch return at once, so the host may encode several iterations between two
//! read-backs without changing the result: the iteration counts, errors and velocities are
//! those of a check after every iteration. The host checks after as many iterations as the
//! same solve needed in the previous step, then every [`world::CHECK_EVERY`] (4) iterations
//! ([`GpuWorld::set_check_every`] changes both).
//!
//! Measured on lavapipe (Mesa 22.3.6, 2 CPU cores shared with other builds, load about 5, so
//! the times are noisy and the waits are the robust figure): a 1536-particle block thrown
//! down at 2 m/s in a tank, DFSPH at 0.01 %, 30 steps of 2 ms, 5.7 density and 1.5
//! divergence iterations per step in every row (the same counts and errors whatever the
//! schedule):
//!
//! | first check after | then every | ms/step | waits/step |
//! | --- | ---: | ---: | ---: |
//! | the minimum | 1 iteration | 44.6 | 7.23 |
//! | the previous step's count | 1 | 44.1 | 3.70 |
//! | the minimum | 4 | 45.5 | 4.70 |
//! | the previous step's count | 2 | 36.6 | 3.57 |
//! | the previous step's count | 4 (default) | 30.6 | 3.57 |
//! | the previous step's count | 8 | 33.7 | 3.57 |
//!
//! Three waits per step is the floor (one per solve and one for the step's statistics).
//! A wait costs a submission and a round trip; an iteration encoded after convergence costs
//! three near-empty dispatches. On a real GPU the round trip (tens of microseconds) is large
//! against an iteration at small particle counts and small at large ones; the default keeps
//! both costs low. Real-GPU figures are pending.
//!
//! # Not implemented (refused by name, see [`check_supported`])
//!
//! Opt-in effects other than a `Viscosity` effect of the standard model (which runs as the
//! settings' viscosity with its ν), `SurfaceTension`, `BoundaryFriction` and `Xsph`, that is
//! `ImplicitViscosity`, `VorticityConfinement` and a `Viscosity` effect of the
//! `MullerLaplacian` model, unless switched off ([`GpuError::UnsupportedEffect`] with the
//! effect's name), custom forces, the Müller 2003
//! solver ([`GpuError::UnsupportedSolver`]), the Müller 2003 kernel set, the `MullerLaplacian`
//! viscosity, analytic colliders and more than
//! [`params::MAX_KILL_VOLUMES`] kill volumes ([`GpuError::Unsupported`]). The CPU's
//! conjugate-gradient and projected-Jacobi DFSPH variants are not run: the GPU runs the
//! Jacobi scheme whatever the CPU world's DFSPH method is.
//!
//! # Read-back and latency
//!
//! [`GpuWorld::step`] waits for the device at each convergence check and once at its end
//! (for the statistics the CFL control needs); positions, velocities, densities and pressures
//! are read back only when asked for ([`GpuWorld::positions`], [`GpuWorld::read_state`]),
//! each read a copy into a staging buffer and one more wait, in the device's cell-sorted
//! order (ids in [`GpuState::ids`]). [`GpuWorld::request_positions`] starts a read-back
//! without waiting and [`GpuWorld::take_positions`] collects it: a gameplay query answered
//! with one step of latency (the next step's wait completes it). Phase times in
//! `StepStats::times` are host wall times between those waits (see [`GpuWorld::step`]);
//! `boundary_active` and the effects' `effect_ms` are not measured (0; the effects run inside
//! `pressure_ms`).
//!
//! # Devices
//!
//! [`GpuContext::headless`] takes the highest-performance adapter with its own limits; Mesa's
//! lavapipe (Vulkan on the CPU, `apt-get install mesa-vulkan-drivers`) is enough for the
//! tests. A scene beyond the device's limits (storage binding size, buffer size, storage
//! buffers per stage, workgroup counts) is refused with [`GpuError::LimitExceeded`], naming
//! the limit and the particle count. The pipelines bind 23 storage buffers per shader stage,
//! more than WebGPU's default limit of 8: a host device must be created with the adapter's
//! limits, as Bevy's default `WgpuSettingsPriority::Functionality` does. The tests fail without an adapter, saying how to install
//! lavapipe, unless `SPH_SKIP_GPU_TESTS=1` is set.

mod buffers;
pub mod context;
pub mod error;
mod grid;
pub mod params;
mod pipelines;
pub mod select;
pub mod world;

pub use buffers::LIST_ENTRIES;
pub use context::GpuContext;
pub use error::GpuError;
pub use select::{BackendChoice, select_backend, select_backend_on};
pub use world::{
    GpuSnapshot, GpuState, GpuWorld, PendingPositions, PendingSnapshot, check_limits,
    check_supported,
};
