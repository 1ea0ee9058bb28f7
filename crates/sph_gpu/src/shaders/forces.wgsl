// Gravity and the standard explicit viscosity (the core's base viscosity), the
// separation-speed guard, the position update and the end-of-step statistics.

// vtmp = v + dt (g + 2(d+2) ν Σ_j V/ρ̂_j (v_ij·x_ij)/(|x_ij|² + 0.01h²) ∇W_ij), d = 3
// (Monaghan 2005; the CPU's `ViscosityModel::Standard`).
@compute @workgroup_size(256)
fn non_pressure(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= live()) {
        return;
    }
    let xi = pos[i].xyz;
    let vi4 = vel[i];
    let vi = vi4.xyz;
    var acc = P.gravity.xyz;
    let scale = P.step.z;
    if (scale > 0.0 && has_list(i)) {
        let eps = P.step.w;
        let base = i * P.lists.x;
        let count = nbr_count[i];
        var sum = vec3<f32>(0.0);
        for (var k = 0u; k < count; k = k + 1u) {
            let j = nbr[base + k];
            if ((j & BOUNDARY_BIT) != 0u) {
                continue;
            }
            let x_ij = xi - pos[j].xyz;
            let r2 = dot(x_ij, x_ij);
            let v_ij = vi - vel[j].xyz;
            let g = fluid_grad(i, j, x_ij, r2);
            sum = sum + g * (dot(v_ij, x_ij) / ((r2 + eps) * fields[j].x));
        }
        acc = acc + sum * scale;
    } else if (scale > 0.0) {
        let eps = P.step.w;
        let h2 = h() * h();
        var sum = vec3<f32>(0.0);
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
                        let v_ij = vi - vel[j].xyz;
                        let g = fluid_grad(i, j, x_ij, r2);
                        sum = sum + g * (dot(v_ij, x_ij) / ((r2 + eps) * fields[j].x));
                    }
                }
            }
        }
        acc = acc + sum * scale;
    }
    vtmp[i] = vec4<f32>(vi + acc * dt(), vi4.w);
}

// The separation-speed guard: a velocity the solve made faster than both the limit and the
// speed before the solve (in vtmp) is scaled back to the larger of the two.
@compute @workgroup_size(256)
fn limit_separation(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= live()) {
        return;
    }
    let limit = P.gravity.w;
    let v0 = vtmp[i].xyz;
    let v4 = vel[i];
    let v = v4.xyz;
    let cap2 = max(dot(v0, v0), limit * limit);
    let v2 = dot(v, v);
    if (v2 > cap2 && is_finite1(v2)) {
        vel[i] = vec4<f32>(v * sqrt(cap2 / v2), v4.w);
        atomicAdd(&control[C_CLAMPED], 1u);
    }
}

@compute @workgroup_size(256)
fn integrate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let i = gid.x;
    var part = vec4<f32>(0.0, 0.0, 0.0, 0.0);
    if (i < live()) {
        let v = vel[i].xyz;
        let x = pos[i];
        pos[i] = vec4<f32>(x.xyz + v * dt(), x.w);
        let v2 = dot(v, v);
        if (is_finite1(v2)) {
            part = vec4<f32>(v2, 0.0, v2, 0.0);
        }
    }
    let r = reduce_workgroup(lid3.x, part);
    if (lid3.x == 0u) {
        partials[wid.x] = r;
    }
}

@compute @workgroup_size(256)
fn finish_speed(@builtin(local_invocation_id) lid3: vec3<u32>) {
    let r = reduce_partials(lid3.x, groups_of(n_start()));
    if (lid3.x == 0u) {
        store_f32(C_VMAX2, r.z);
        store_f32(C_V2_SUM, r.x);
        atomicStore(&control[C_LIVE], live());
    }
}
