// Densities and DFSPH factors (Bender & Koschier 2015/2017), the same sums as the CPU's
// neighbour build: ρ_i/ρ0 = V W(0) + Σ_j V W_ij + Σ_b Ψ_b W_ib and
// α_i = 1 / (|Σ_j V ∇W_ij + Σ_b Ψ_b ∇W_ib|² + Σ_j V² |∇W_ij|²).

@compute @workgroup_size(256)
fn density(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let i = gid.x;
    let n = live();
    var part = vec4<f32>(0.0, 0.0, -3.0e38, 0.0);
    if (i < n) {
        let xi = pos[i].xyz;
        let vol = volume();
        let h2 = h() * h();
        var rho = P.kern.w * vol;
        var grad_sum = vec3<f32>(0.0);
        var grad_sq = 0.0;
        var fluid = 0u;
        var boundary = 0u;
        let cap = P.lists.x;
        let base = i * cap;
        var listed = 0u;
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
                        rho = rho + vol * kernel_w(sqrt(r2));
                        let g = fluid_grad(i, j, x_ij, r2);
                        grad_sum = grad_sum + g * vol;
                        grad_sq = grad_sq + dot(g, g);
                        fluid = fluid + 1u;
                        if (listed < cap) {
                            nbr[base + listed] = j;
                        }
                        listed = listed + 1u;
                    }
                    let be = bstart[b + 1u];
                    for (var k = bstart[b]; k < be; k = k + 1u) {
                        let xb = bpos[k];
                        let x_ib = xi - xb.xyz;
                        let r2 = dot(x_ib, x_ib);
                        if (r2 >= h2 || any(cell_of(xb.xyz) != c)) {
                            continue;
                        }
                        let r = sqrt(r2);
                        rho = rho + xb.w * kernel_w(r);
                        grad_sum = grad_sum + kernel_grad(x_ib, r) * xb.w;
                        boundary = boundary + 1u;
                        if (listed < cap) {
                            nbr[base + listed] = k | BOUNDARY_BIT;
                        }
                        listed = listed + 1u;
                    }
                }
            }
        }
        let denom = dot(grad_sum, grad_sum) + vol * vol * grad_sq;
        var alpha = 0.0;
        if (denom > P.kern2.z) {
            alpha = 1.0 / denom;
        }
        fields[i] = vec4<f32>(rho, alpha, f32(fluid + boundary), f32(fluid));
        if (cap != 0u) {
            nbr_count[i] = select(LIST_OVERFLOW, listed, listed <= cap);
        }
        part = vec4<f32>(max(rho - 1.0, 0.0), 0.0, rho - 1.0, f32(fluid));
    }
    let r = reduce_workgroup(lid3.x, part);
    if (lid3.x == 0u) {
        partials[wid.x] = r;
    }
}

// Mean and largest compression and mean fluid neighbours at the start of the step.
@compute @workgroup_size(256)
fn finish_density(@builtin(local_invocation_id) lid3: vec3<u32>) {
    let r = reduce_partials(lid3.x, groups_of(n_start()));
    if (lid3.x == 0u) {
        let n = live();
        if (n > 0u) {
            store_f32(C_ERR_AVG, r.x / f32(n));
            store_f32(C_ERR_MAX, r.z);
            store_f32(C_NEIGHBORS, r.w / f32(n));
        }
    }
}
