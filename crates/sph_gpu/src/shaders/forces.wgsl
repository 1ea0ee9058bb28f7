// Gravity, the standard explicit viscosity (the core's base viscosity) and the effects of
// `effects.wgsl`, the separation-speed guard, the position update and the end-of-step statistics.

// vtmp = v + dt (g + a_visc + a_effects): the standard explicit viscosity
// a_visc = 2(d+2) ν Σ_j V/ρ̂_j (v_ij·x_ij)/(|x_ij|² + 0.01h²) ∇W_ij, d = 3 (Monaghan 2005; the
// CPU's `ViscosityModel::Standard`), then surface tension, adhesion, boundary friction and
// XSPH (`effects.wgsl`), each sum scaled as the CPU scales it.
@compute @workgroup_size(256)
fn non_pressure(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= live()) {
        return;
    }
    let vi4 = vel[i];
    var n_i = vec3<f32>(0.0);
    if (tension_on()) {
        n_i = normal[i].xyz;
    }
    let rho_i = fields[i].x;
    let me = Own(pos[i].xyz, vi4.xyz, rho_i, n_i);
    let t = non_pressure_terms(i, me);
    var acc = P.gravity.xyz;
    if (P.step.z > 0.0) {
        acc = acc + t.viscosity * P.step.z;
    }
    if (tension_on()) {
        acc = acc - t.tension * P.effects.x;
    }
    if (adhesion_on()) {
        acc = acc - t.adhesion * P.effects.y;
    }
    if (friction_on()) {
        acc = acc + t.friction * (P.effects.w / rho_i);
    }
    if (xsph_on()) {
        acc = acc + t.xsph * (P.xsph.x / dt());
    }
    vtmp[i] = vec4<f32>(me.v + acc * dt(), vi4.w);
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
