// bevy_sph, GPU backend: the renderers' instance buffer filled on the device from the
// simulation's own buffers (`GpuWorld::position_buffer` / `velocity_buffer`: vec4<f32> per
// particle, cell-sorted order), one invocation per particle. The same instance as the CPU
// path builds (`ParticleInstance` in `mod.rs`: position, radius, linear RGBA), with the same
// colour ramp (`ramp` in `mod.rs`).

struct Instance {
    position: vec3<f32>,
    radius: f32,
    color: vec4<f32>,
};

// `FillParams` in `gpu_source.rs`, field for field.
struct Params {
    // live particles (the GPU world's count)
    count: u32,
    // 0: no colour (the surface does not read it), 1: speed, 2: `constant_t` for every particle
    color_mode: u32,
    // the particle radius (m)
    radius: f32,
    // the speed (m/s) at the top of the ramp
    speed_range: f32,
    constant_t: f32,
    // invocations per row of the dispatch grid (workgroups in x times 64)
    row: u32,
};

@group(0) @binding(0) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> velocities: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> instances: array<Instance>;
@group(0) @binding(3) var<uniform> params: Params;

// A blue → cyan → white ramp for t in [0, 1] (`ramp` in `mod.rs`).
fn ramp(t_in: f32) -> vec4<f32> {
    let t = clamp(t_in, 0.0, 1.0);
    let deep = vec3<f32>(0.02, 0.12, 0.55);
    let mid = vec3<f32>(0.05, 0.55, 0.95);
    let top = vec3<f32>(0.9, 0.97, 1.0);
    var c: vec3<f32>;
    if t < 0.5 {
        c = mix(deep, mid, t * 2.0);
    } else {
        c = mix(mid, top, (t - 0.5) * 2.0);
    }
    return vec4<f32>(c, 1.0);
}

@compute @workgroup_size(64)
fn fill(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x + id.y * params.row;
    if i >= params.count {
        return;
    }
    var color = vec4<f32>(0.0);
    if params.color_mode == 1u {
        color = ramp(length(velocities[i].xyz) / params.speed_range);
    } else if params.color_mode == 2u {
        color = ramp(params.constant_t);
    }
    instances[i] = Instance(positions[i].xyz, params.radius, color);
}
