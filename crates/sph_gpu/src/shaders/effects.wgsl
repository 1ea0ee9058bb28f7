// The opt-in effects the GPU runs besides the standard viscosity, term by term as the CPU's
// `sph::effects`:
//
// - surface tension and adhesion (Akinci, Akinci & Teschner 2013, with the core's per-volume
//   weights and σ in N/m): a_i = −γ Σ_j K_ij (n_i − n_j + λ V C(r_ij) x̂_ij)
//   − β Σ_b λ Ψ_b A(r_ib) x̂_ib, K_ij = 2/(ρ̂_i + ρ̂_j), with the scaled normals
//   n_i = h Σ_j V/ρ̂_j ∇W_ij of `surface_normals`;
// - boundary friction (Akinci et al. 2012, the fluid's standard viscosity against boundary
//   particles of mass ρ0 Ψ_b): a_i = 10 ν_b / ρ̂_i Σ_b Ψ_b (v_ib·x_ib)/(|x_ib|² + 0.01h²) ∇W_ib;
// - XSPH velocity smoothing (Monaghan 1989) as an acceleration:
//   a_i = (ε V/dt) Σ_j (v_j − v_i) 2 W_ij/(ρ̂_i + ρ̂_j).
//
// The sums are accumulated per term (`Terms`) and scaled once, in `non_pressure`, as the CPU
// scales each effect's sum.

fn tension_on() -> bool { return P.effects.x > 0.0; }
fn adhesion_on() -> bool { return P.effects.y > 0.0; }
fn friction_on() -> bool { return P.effects.w > 0.0; }
fn xsph_on() -> bool { return P.xsph.x > 0.0; }

// Cohesion kernel C(r) (Akinci et al. 2013, eq. 2): attractive for h/2 < r ≤ h, repulsive below.
fn cohesion_c(r: f32) -> f32 {
    if (r > h() || r <= 0.0) {
        return 0.0;
    }
    let a = (h() - r) * r;
    let a3 = a * a * a;
    let k = P.effect_kernels.x;
    if (2.0 * r > h()) {
        return k * a3;
    }
    return k * (2.0 * a3 - P.effect_kernels.y);
}

// Adhesion kernel A(r) (Akinci et al. 2013, eq. 7): non-zero for h/2 < r ≤ h only.
fn adhesion_a(r: f32) -> f32 {
    if (r > h() || 2.0 * r <= h()) {
        return 0.0;
    }
    let s = -4.0 * r * r / h() + 6.0 * r - 2.0 * h();
    return P.effect_kernels.z * sqrt(sqrt(max(s, 0.0)));
}

// normal = h V Σ_j ∇W_ij / ρ̂_j over the fluid neighbours (zero inside the fluid).
@compute @workgroup_size(256)
fn surface_normals(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= live()) {
        return;
    }
    let xi = pos[i].xyz;
    var sum = vec3<f32>(0.0);
    if (has_list(i)) {
        let base = i * P.lists.x;
        let count = nbr_count[i];
        for (var k = 0u; k < count; k = k + 1u) {
            let j = nbr[base + k];
            if ((j & BOUNDARY_BIT) != 0u) {
                continue;
            }
            let x_ij = xi - pos[j].xyz;
            sum = sum + fluid_grad(i, j, x_ij, dot(x_ij, x_ij)) / fields[j].x;
        }
    } else {
        let h2 = h() * h();
        let ci = cell_of(xi);
        for (var dz = -1; dz <= 1; dz = dz + 1) {
            for (var dy = -1; dy <= 1; dy = dy + 1) {
                for (var dx = -1; dx <= 1; dx = dx + 1) {
                    let c = ci + vec3<i32>(dx, dy, dz);
                    let b = bucket_of(c);
                    let e = cell_start[b + 1u];
                    for (var j = cell_start[b]; j < e; j = j + 1u) {
                        let xj = pos[j].xyz;
                        let x_ij = xi - xj;
                        let r2 = dot(x_ij, x_ij);
                        if (r2 >= h2 || j == i || any(cell_of(xj) != c)) {
                            continue;
                        }
                        sum = sum + fluid_grad(i, j, x_ij, r2) / fields[j].x;
                    }
                }
            }
        }
    }
    normal[i] = vec4<f32>(sum * (h() * volume()), 0.0);
}

// The unscaled sums of the non-pressure terms of one particle.
struct Terms {
    // Σ_j (v_ij·x_ij)/((|x_ij|² + 0.01h²) ρ̂_j) ∇W_ij (standard viscosity)
    viscosity: vec3<f32>,
    // Σ_j K_ij (n_i − n_j + λ V C(r) x_ij / r) (surface tension)
    tension: vec3<f32>,
    // Σ_b λ Ψ_b A(r) x_ib / r (adhesion)
    adhesion: vec3<f32>,
    // Σ_b Ψ_b (v_ib·x_ib)/(|x_ib|² + 0.01h²) ∇W_ib (boundary friction)
    friction: vec3<f32>,
    // Σ_j (v_j − v_i) 2 W_ij/(ρ̂_i + ρ̂_j) (XSPH)
    xsph: vec3<f32>,
};

// What particle i's state contributes to every pair term.
struct Own {
    x: vec3<f32>,
    v: vec3<f32>,
    rho: f32,
    n: vec3<f32>,
};

// Adds fluid neighbour j of particle i (x_ij = x_i − x_j, r2 = |x_ij|²) to the sums.
fn add_fluid(t: ptr<function, Terms>, i: u32, me: Own, j: u32, x_ij: vec3<f32>, r2: f32) {
    let rho_j = fields[j].x;
    if (P.step.z > 0.0) {
        let v_ij = me.v - vel[j].xyz;
        let g = fluid_grad(i, j, x_ij, r2);
        (*t).viscosity = (*t).viscosity + g * (dot(v_ij, x_ij) / ((r2 + P.step.w) * rho_j));
    }
    if (tension_on()) {
        let r = sqrt(r2);
        var f = me.n - normal[j].xyz;
        if (r > 1.0e-9) {
            f = f + x_ij * (P.effects.z * cohesion_c(r) / r);
        }
        (*t).tension = (*t).tension + f * (2.0 / (me.rho + rho_j));
    }
    if (xsph_on()) {
        let w = kernel_w(sqrt(r2));
        (*t).xsph = (*t).xsph + (vel[j].xyz - me.v) * (2.0 * w / (me.rho + rho_j));
    }
}

// Adds boundary neighbour k of particle i (x_ib = x_i − x_b, r2 = |x_ib|²) to the sums.
fn add_boundary(t: ptr<function, Terms>, me: Own, k: u32, x_ib: vec3<f32>, r2: f32) {
    let psi = bpos[k].w;
    let r = sqrt(r2);
    if (adhesion_on() && r > 1.0e-9) {
        (*t).adhesion = (*t).adhesion + x_ib * (P.effect_kernels.w * psi * adhesion_a(r) / r);
    }
    if (friction_on()) {
        let v_ib = me.v - bvel[k].xyz;
        (*t).friction = (*t).friction + kernel_grad(x_ib, r) * (psi * dot(v_ib, x_ib) / (r2 + P.step.w));
    }
}

// The non-pressure sums of particle i, over its neighbour list or the grid.
fn non_pressure_terms(i: u32, me: Own) -> Terms {
    let zero = vec3<f32>(0.0);
    var t = Terms(zero, zero, zero, zero, zero);
    let fluid = P.step.z > 0.0 || tension_on() || xsph_on();
    let boundary = adhesion_on() || friction_on();
    if (!fluid && !boundary) {
        return t;
    }
    if (has_list(i)) {
        let base = i * P.lists.x;
        let count = nbr_count[i];
        for (var k = 0u; k < count; k = k + 1u) {
            let e = nbr[base + k];
            if ((e & BOUNDARY_BIT) == 0u) {
                if (fluid) {
                    let x_ij = me.x - pos[e].xyz;
                    add_fluid(&t, i, me, e, x_ij, dot(x_ij, x_ij));
                }
            } else if (boundary) {
                let b = e & ~BOUNDARY_BIT;
                let x_ib = me.x - bpos[b].xyz;
                add_boundary(&t, me, b, x_ib, dot(x_ib, x_ib));
            }
        }
        return t;
    }
    let h2 = h() * h();
    let ci = cell_of(me.x);
    for (var dz = -1; dz <= 1; dz = dz + 1) {
        for (var dy = -1; dy <= 1; dy = dy + 1) {
            for (var dx = -1; dx <= 1; dx = dx + 1) {
                let c = ci + vec3<i32>(dx, dy, dz);
                let b = bucket_of(c);
                if (fluid) {
                    let e = cell_start[b + 1u];
                    for (var j = cell_start[b]; j < e; j = j + 1u) {
                        let xj = pos[j].xyz;
                        let x_ij = me.x - xj;
                        let r2 = dot(x_ij, x_ij);
                        if (r2 >= h2 || j == i || any(cell_of(xj) != c)) {
                            continue;
                        }
                        add_fluid(&t, i, me, j, x_ij, r2);
                    }
                }
                if (boundary) {
                    let be = bstart[b + 1u];
                    for (var k = bstart[b]; k < be; k = k + 1u) {
                        let xb = bpos[k].xyz;
                        let x_ib = me.x - xb;
                        let r2 = dot(x_ib, x_ib);
                        if (r2 >= h2 || any(cell_of(xb) != c)) {
                            continue;
                        }
                        add_boundary(&t, me, k, x_ib, r2);
                    }
                }
            }
        }
    }
    return t;
}
