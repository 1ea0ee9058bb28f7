// Bindings, parameters, kernels and the hashed cell grid shared by every pass.
// The host concatenates this file with the pass files into one module; every entry point runs
// with workgroup size WG and one invocation per particle (or per grid cell).

const WG: u32 = 256u;

// Slots of the control buffer (atomic u32; f32 values are stored as their bits).
const C_NON_FINITE: u32 = 0u;
const C_REMOVED: u32 = 1u;
const C_CLAMPED: u32 = 2u;
const C_DIV_ITER: u32 = 3u;
const C_DIV_DONE: u32 = 4u;
const C_DEN_ITER: u32 = 5u;
const C_DEN_DONE: u32 = 6u;
const C_DIV_ERR: u32 = 7u;
const C_DEN_ERR: u32 = 8u;
const C_ERR_AVG: u32 = 9u;
const C_ERR_MAX: u32 = 10u;
const C_NEIGHBORS: u32 = 11u;
const C_VMAX2: u32 = 12u;
const C_V2_SUM: u32 = 13u;
const C_LIVE: u32 = 14u;
const C_DIV_CAPPED: u32 = 15u;
const C_DEN_CAPPED: u32 = 16u;
const CONTROL_SLOTS: u32 = 32u;

// Fewer neighbours than this: free surface, no divergence correction (as the CPU solver).
const SURFACE_NEIGHBORS: f32 = 20.0;
// Share of last step's κ that a warm start reuses (as the CPU solver).
const WARM_START_SHARE: f32 = 0.5;

struct Params {
    // n (particles at the start of the step), table size T (power of two), boundary count, kernel kind
    counts: vec4<u32>,
    // h, 1/h, fluid rest volume V, W(0)
    kern: vec4<f32>,
    // kernel constants k, l; DFSPH factor epsilon; coincident distance
    kern2: vec4<f32>,
    // dt, rest density, standard viscosity 10 ν V (0: off), 0.01 h²
    step: vec4<f32>,
    // gravity, max separation speed (0: off)
    gravity: vec4<f32>,
    domain_min: vec4<f32>,
    domain_max: vec4<f32>,
    // tolerance density, tolerance divergence, WCSPH stiffness B, WCSPH exponent γ
    solve: vec4<f32>,
    // min density iterations, max density iterations, max divergence iterations, kill volumes
    iters: vec4<u32>,
    // kill volumes: min (xyz) at 2k, max at 2k + 1
    kill: array<vec4<f32>, 16>,
    // neighbour list entries per particle (0: no lists, every pass walks the grid)
    lists: vec4<u32>,
    // surface tension γ (0: off), adhesion β (0: off), cohesion weight λ V, friction 10 ν_b (0: off)
    effects: vec4<f32>,
    // cohesion kernel 32/(π h⁹) and h⁶/64, adhesion kernel 0.007/h^3.25, λ
    effect_kernels: vec4<f32>,
    // XSPH ε V (0: off), unused ×3
    xsph: vec4<f32>,
};

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read_write> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> kappa: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> ids: array<u32>;
@group(0) @binding(5) var<storage, read_write> spos: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> svel: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> skappa: array<vec2<f32>>;
@group(0) @binding(8) var<storage, read_write> sids: array<u32>;
@group(0) @binding(9) var<storage, read_write> cell_count: array<atomic<u32>>;
@group(0) @binding(10) var<storage, read_write> cell_start: array<u32>;
@group(0) @binding(11) var<storage, read_write> pkey: array<vec2<u32>>;
// density ρ/ρ0, DFSPH factor α, neighbours (fluid + boundary), fluid neighbours
@group(0) @binding(12) var<storage, read_write> fields: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> delta: array<f32>;
@group(0) @binding(14) var<storage, read_write> vtmp: array<vec4<f32>>;
// boundary particles sorted by grid bucket: position and Akinci volume Ψ in w
@group(0) @binding(15) var<storage, read_write> bpos: array<vec4<f32>>;
@group(0) @binding(16) var<storage, read_write> bvel: array<vec4<f32>>;
@group(0) @binding(17) var<storage, read_write> bstart: array<u32>;
@group(0) @binding(18) var<storage, read_write> partials: array<vec4<f32>>;
@group(0) @binding(19) var<storage, read_write> control: array<atomic<u32>>;
@group(0) @binding(20) var<storage, read_write> scan_sums: array<u32>;
// Neighbour lists built by the density pass: fluid indices, boundary indices with BOUNDARY_BIT.
@group(0) @binding(21) var<storage, read_write> nbr: array<u32>;
// Entries in each list, or LIST_OVERFLOW (that particle walks the grid instead).
@group(0) @binding(22) var<storage, read_write> nbr_count: array<u32>;
// Scaled surface normals n_i = h Σ_j V/ρ̂_j ∇W_ij (xyz), written when surface tension is on
// (one entry otherwise).
@group(0) @binding(23) var<storage, read_write> normal: array<vec4<f32>>;

const BOUNDARY_BIT: u32 = 0x80000000u;
const LIST_OVERFLOW: u32 = 0xffffffffu;

// True if particle i has a complete neighbour list for this step.
fn has_list(i: u32) -> bool {
    return P.lists.x != 0u && nbr_count[i] != LIST_OVERFLOW;
}

var<workgroup> shared_a: array<vec4<f32>, WG>;
var<workgroup> shared_flag: u32;

fn n_start() -> u32 { return P.counts.x; }
fn table_size() -> u32 { return P.counts.y; }
fn kernel_kind() -> u32 { return P.counts.w; }
fn h() -> f32 { return P.kern.x; }
fn inv_h() -> f32 { return P.kern.y; }
fn volume() -> f32 { return P.kern.z; }
fn dt() -> f32 { return P.step.x; }

// Fluid particles alive after this step's removal (set by the grid build).
fn live() -> u32 { return cell_start[table_size()]; }

fn is_finite3(v: vec3<f32>) -> bool {
    let b = bitcast<vec3<u32>>(v) & vec3<u32>(0x7f800000u);
    return all(b != vec3<u32>(0x7f800000u));
}

fn is_finite1(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

fn cell_of(x: vec3<f32>) -> vec3<i32> {
    return vec3<i32>(floor(x * inv_h()));
}

fn bucket_of(c: vec3<i32>) -> u32 {
    let u = bitcast<vec3<u32>>(c);
    let k = (u.x * 73856093u) ^ (u.y * 19349663u) ^ (u.z * 83492791u);
    return k & (table_size() - 1u);
}

// Kernel value W(r): cubic B-spline (kind 0) or Wendland C2 (kind 1), support h.
fn kernel_w(r: f32) -> f32 {
    let q = r * inv_h();
    if (q >= 1.0) {
        return 0.0;
    }
    let k = P.kern2.x;
    if (kernel_kind() == 0u) {
        if (q <= 0.5) {
            return k * (6.0 * q * q * (q - 1.0) + 1.0);
        }
        let f = 1.0 - q;
        return 2.0 * k * f * f * f;
    }
    let f = 1.0 - q;
    let f2 = f * f;
    return k * f2 * f2 * (1.0 + 4.0 * q);
}

// ∇W(x_ij) for r = |x_ij|; zero at r ≤ 1e-9 and r ≥ h.
fn kernel_grad(x_ij: vec3<f32>, r: f32) -> vec3<f32> {
    if (r <= 1.0e-9 || r >= h()) {
        return vec3<f32>(0.0);
    }
    let q = r * inv_h();
    let ih = inv_h();
    if (kernel_kind() == 0u) {
        let l = P.kern2.y;
        var dw: f32;
        if (q <= 0.5) {
            dw = l * q * (3.0 * q - 2.0) * ih;
        } else {
            let f = 1.0 - q;
            dw = -l * f * f * ih;
        }
        return x_ij * (dw / r);
    }
    let f = 1.0 - q;
    return x_ij * (-20.0 * P.kern2.x * f * f * f * ih * ih);
}

// Gradient between fluid particles i and j (sorted indices): the kernel gradient, or, for
// particles closer than the coincident distance, the gradient at that distance along a
// direction hashed from the pair, antisymmetric in (i, j), so pressure can separate them.
fn fluid_grad(i: u32, j: u32, x_ij: vec3<f32>, r2: f32) -> vec3<f32> {
    let c = P.kern2.w;
    if (r2 > c * c) {
        return kernel_grad(x_ij, sqrt(r2));
    }
    var lo = i;
    var hi = j;
    var sign = 1.0;
    if (i > j) {
        lo = j;
        hi = i;
        sign = -1.0;
    }
    var x = lo * 0x9e3779b9u ^ (hi + 0x7f4a7c15u);
    x = x ^ (x >> 16u);
    x = x * 0x85ebca6bu;
    x = x ^ (x >> 13u);
    x = x * 0xc2b2ae35u;
    x = x ^ (x >> 16u);
    let a = f32(x & 0xffffu) / 65536.0 * 6.2831853;
    let z = f32((x >> 16u) & 0xffffu) / 32768.0 - 1.0;
    let s = sqrt(max(1.0 - z * z, 0.0));
    let dir = vec3<f32>(s * cos(a), s * sin(a), z) * sign;
    return kernel_grad(dir * c, c);
}

// Workgroup sum (x, y, w) and max (z) of `v`; the result is valid in invocation 0.
fn reduce_workgroup(lid: u32, v: vec4<f32>) -> vec4<f32> {
    shared_a[lid] = v;
    workgroupBarrier();
    for (var off = WG / 2u; off > 0u; off = off >> 1u) {
        if (lid < off) {
            let a = shared_a[lid];
            let b = shared_a[lid + off];
            shared_a[lid] = vec4<f32>(a.x + b.x, a.y + b.y, max(a.z, b.z), a.w + b.w);
        }
        workgroupBarrier();
    }
    return shared_a[0];
}

fn store_f32(slot: u32, x: f32) {
    atomicStore(&control[slot], bitcast<u32>(x));
}

fn load_f32(slot: u32) -> f32 {
    return bitcast<f32>(atomicLoad(&control[slot]));
}

// Sums the partials of the first `groups` workgroups in one workgroup: (x, y, w) summed, z max.
fn reduce_partials(lid: u32, groups: u32) -> vec4<f32> {
    var acc = vec4<f32>(0.0, 0.0, -3.0e38, 0.0);
    for (var g = lid; g < groups; g = g + WG) {
        let p = partials[g];
        acc = vec4<f32>(acc.x + p.x, acc.y + p.y, max(acc.z, p.z), acc.w + p.w);
    }
    return reduce_workgroup(lid, acc);
}

fn groups_of(n: u32) -> u32 {
    return (n + WG - 1u) / WG;
}
