// The DFSPH solves (Bender & Koschier 2015, 2017) as the CPU runs them: Jacobi iterations on
// the pressure variable κ = ρ0 p / ρ² with non-negative increments Δκ_i = e_i α_i / dt²
// (density) or d_i α_i / dt (divergence), and the same warm start. Mode 0 is the density
// solve (κ in kappa.x), mode 1 the divergence solve (κ in kappa.y).
//
// One iteration is three dispatches: `residual_*` (errors and increments, workgroup partial
// sums), `reduce_*` (one workgroup: mean error, stop test, iteration count), `apply_*`
// (velocities and κ). Once `reduce_*` has stopped the solve, the remaining dispatches of an
// encoded batch return at once, so the host may encode several iterations between checks.

const DENSITY: u32 = 0u;
const DIVERGENCE: u32 = 1u;

fn iter_slot(mode: u32) -> u32 { return select(C_DEN_ITER, C_DIV_ITER, mode == DIVERGENCE); }
fn done_slot(mode: u32) -> u32 { return select(C_DEN_DONE, C_DIV_DONE, mode == DIVERGENCE); }
fn err_slot(mode: u32) -> u32 { return select(C_DEN_ERR, C_DIV_ERR, mode == DIVERGENCE); }
fn capped_slot(mode: u32) -> u32 { return select(C_DEN_CAPPED, C_DIV_CAPPED, mode == DIVERGENCE); }

fn get_kappa(i: u32, mode: u32) -> f32 {
    let k = kappa[i];
    return select(k.x, k.y, mode == DIVERGENCE);
}

fn set_kappa(i: u32, mode: u32, value: f32) {
    if (mode == DIVERGENCE) {
        kappa[i].y = value;
    } else {
        kappa[i].x = value;
    }
}

// Rate of density change Σ_j V (v_i − v_j)·∇W_ij + Σ_b Ψ_b (v_i − v_b)·∇W_ib.
fn density_rate(i: u32) -> f32 {
    if (has_list(i)) {
        return density_rate_list(i);
    }
    let xi = pos[i].xyz;
    let vi = vel[i].xyz;
    let h2 = h() * h();
    var fluid = 0.0;
    var boundary = 0.0;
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
                    fluid = fluid + dot(vi - vel[j].xyz, fluid_grad(i, j, x_ij, r2));
                }
                let be = bstart[b + 1u];
                for (var k = bstart[b]; k < be; k = k + 1u) {
                    let xb = bpos[k];
                    let x_ib = xi - xb.xyz;
                    let r2 = dot(x_ib, x_ib);
                    if (r2 >= h2 || any(cell_of(xb.xyz) != c)) {
                        continue;
                    }
                    boundary = boundary + xb.w * dot(vi - bvel[k].xyz, kernel_grad(x_ib, sqrt(r2)));
                }
            }
        }
    }
    return fluid * volume() + boundary;
}

// v_i −= dt (Σ_j V (Δκ_i + Δκ_j) ∇W_ij + Σ_b Ψ_b Δκ_i ∇W_ib) with Δκ from `delta`.
fn apply_delta(i: u32) {
    if (has_list(i)) {
        apply_delta_list(i);
        return;
    }
    let xi = pos[i].xyz;
    let di = delta[i];
    let h2 = h() * h();
    var a = vec3<f32>(0.0);
    var ab = vec3<f32>(0.0);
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
                    a = a + fluid_grad(i, j, x_ij, r2) * (di + delta[j]);
                }
                if (di != 0.0) {
                    let be = bstart[b + 1u];
                    for (var k = bstart[b]; k < be; k = k + 1u) {
                        let xb = bpos[k];
                        let x_ib = xi - xb.xyz;
                        let r2 = dot(x_ib, x_ib);
                        if (r2 >= h2 || any(cell_of(xb.xyz) != c)) {
                            continue;
                        }
                        ab = ab + kernel_grad(x_ib, sqrt(r2)) * (xb.w * di);
                    }
                }
            }
        }
    }
    let acc = a * volume() + ab;
    let v = vel[i];
    vel[i] = vec4<f32>(v.xyz - acc * dt(), v.w);
}

// `density_rate` over the particle's neighbour list.
fn density_rate_list(i: u32) -> f32 {
    let xi = pos[i].xyz;
    let vi = vel[i].xyz;
    let base = i * P.lists.x;
    let count = nbr_count[i];
    var fluid = 0.0;
    var boundary = 0.0;
    for (var k = 0u; k < count; k = k + 1u) {
        let e = nbr[base + k];
        if ((e & BOUNDARY_BIT) == 0u) {
            let x_ij = xi - pos[e].xyz;
            fluid = fluid + dot(vi - vel[e].xyz, fluid_grad(i, e, x_ij, dot(x_ij, x_ij)));
        } else {
            let b = e & ~BOUNDARY_BIT;
            let xb = bpos[b];
            let x_ib = xi - xb.xyz;
            boundary = boundary + xb.w * dot(vi - bvel[b].xyz, kernel_grad(x_ib, sqrt(dot(x_ib, x_ib))));
        }
    }
    return fluid * volume() + boundary;
}

// `apply_delta` over the particle's neighbour list.
fn apply_delta_list(i: u32) {
    let xi = pos[i].xyz;
    let di = delta[i];
    let base = i * P.lists.x;
    let count = nbr_count[i];
    var a = vec3<f32>(0.0);
    var ab = vec3<f32>(0.0);
    for (var k = 0u; k < count; k = k + 1u) {
        let e = nbr[base + k];
        if ((e & BOUNDARY_BIT) == 0u) {
            let x_ij = xi - pos[e].xyz;
            a = a + fluid_grad(i, e, x_ij, dot(x_ij, x_ij)) * (di + delta[e]);
        } else if (di != 0.0) {
            let b = e & ~BOUNDARY_BIT;
            let xb = bpos[b];
            let x_ib = xi - xb.xyz;
            ab = ab + kernel_grad(x_ib, sqrt(dot(x_ib, x_ib))) * (xb.w * di);
        }
    }
    let acc = a * volume() + ab;
    let v = vel[i];
    vel[i] = vec4<f32>(v.xyz - acc * dt(), v.w);
}

// Warm start: particles compressed (or compressing) now start from a share of last step's κ.
fn warm(i: u32, mode: u32) {
    if (i >= live()) {
        return;
    }
    let rate = density_rate(i);
    var compressing: bool;
    if (mode == DENSITY) {
        compressing = fields[i].x + dt() * rate > 1.0;
    } else {
        compressing = rate > 0.0 && fields[i].z >= SURFACE_NEIGHBORS;
    }
    var k = 0.0;
    if (compressing) {
        k = WARM_START_SHARE * max(get_kappa(i, mode), 0.0);
    }
    set_kappa(i, mode, k);
    delta[i] = k;
}

fn residual(i: u32, lid: u32, wid: u32, mode: u32) {
    if (lid == 0u) {
        shared_flag = atomicLoad(&control[done_slot(mode)]);
    }
    if (workgroupUniformLoad(&shared_flag) != 0u) {
        return;
    }
    var res = 0.0;
    if (i < live()) {
        let rate = density_rate(i);
        let f = fields[i];
        let inv_dt = 1.0 / dt();
        var inc = 0.0;
        if (mode == DENSITY) {
            res = f.x + dt() * rate - 1.0;
            inc = max(res, 0.0) * f.y * inv_dt * inv_dt;
        } else if (f.z >= SURFACE_NEIGHBORS) {
            res = rate * dt();
            inc = max(rate, 0.0) * f.y * inv_dt;
        }
        delta[i] = max(inc, 0.0);
    }
    let r = reduce_workgroup(lid, vec4<f32>(max(res, 0.0), 0.0, 0.0, 0.0));
    if (lid == 0u) {
        partials[wid] = r;
    }
}

fn reduce(lid: u32, mode: u32) {
    if (lid == 0u) {
        shared_flag = atomicLoad(&control[done_slot(mode)]);
    }
    if (workgroupUniformLoad(&shared_flag) != 0u) {
        return;
    }
    let r = reduce_partials(lid, groups_of(n_start()));
    if (lid != 0u) {
        return;
    }
    let n = live();
    var err = 0.0;
    if (n > 0u) {
        err = r.x / f32(n);
    }
    let iter = atomicLoad(&control[iter_slot(mode)]);
    var tol = P.solve.x;
    var min_iter = P.iters.x;
    var max_iter = P.iters.y;
    if (mode == DIVERGENCE) {
        tol = P.solve.y;
        min_iter = 1u;
        max_iter = P.iters.z;
    }
    store_f32(err_slot(mode), err);
    if (n == 0u || (err <= tol && iter >= min_iter) || iter >= max_iter) {
        atomicStore(&control[done_slot(mode)], 1u);
        atomicStore(&control[capped_slot(mode)], select(0u, 1u, err > tol));
    } else {
        atomicStore(&control[iter_slot(mode)], iter + 1u);
    }
}

fn apply_iteration(i: u32, mode: u32) {
    if (atomicLoad(&control[done_slot(mode)]) != 0u || i >= live()) {
        return;
    }
    apply_delta(i);
    set_kappa(i, mode, get_kappa(i, mode) + delta[i]);
}

@compute @workgroup_size(256)
fn warm_density(@builtin(global_invocation_id) gid: vec3<u32>) { warm(gid.x, DENSITY); }

@compute @workgroup_size(256)
fn warm_divergence(@builtin(global_invocation_id) gid: vec3<u32>) { warm(gid.x, DIVERGENCE); }

// Applies `delta` to the velocities without adding it to κ (warm starts, WCSPH pressure).
@compute @workgroup_size(256)
fn apply_start(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x < live()) {
        apply_delta(gid.x);
    }
}

@compute @workgroup_size(256)
fn residual_density(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    residual(gid.x, lid.x, wid.x, DENSITY);
}

@compute @workgroup_size(256)
fn residual_divergence(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    residual(gid.x, lid.x, wid.x, DIVERGENCE);
}

@compute @workgroup_size(256)
fn reduce_density(@builtin(local_invocation_id) lid: vec3<u32>) { reduce(lid.x, DENSITY); }

@compute @workgroup_size(256)
fn reduce_divergence(@builtin(local_invocation_id) lid: vec3<u32>) { reduce(lid.x, DIVERGENCE); }

@compute @workgroup_size(256)
fn apply_density(@builtin(global_invocation_id) gid: vec3<u32>) { apply_iteration(gid.x, DENSITY); }

@compute @workgroup_size(256)
fn apply_divergence(@builtin(global_invocation_id) gid: vec3<u32>) { apply_iteration(gid.x, DIVERGENCE); }

// WCSPH (Becker & Teschner 2007): κ = B((ρ/ρ0)^γ − 1)/(ρ0 ρ̂²), negative pressures clamped;
// `apply_start` then applies it.
@compute @workgroup_size(256)
fn wcsph_pressure(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= live()) {
        return;
    }
    let rho = fields[i].x;
    let p = P.solve.z * (pow(max(rho, 1.0), P.solve.w) - 1.0);
    let k = p / (P.step.y * rho * rho);
    kappa[i] = vec2<f32>(k, 0.0);
    delta[i] = k;
}
