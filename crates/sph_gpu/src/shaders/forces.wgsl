// Gravity, the standard explicit viscosity (the core's base viscosity) and the effects of
// `effects.wgsl`, the separation-speed guard, the position update and the end-of-step statistics.

// vtmp = v + dt (g + a_visc + a_effects): the standard explicit viscosity
// a_visc = 2(d+2) ν Σ_j V/ρ̂_j (v_ij·x_ij)/(|x_ij|² + 0.01h²) ∇W_ij, d = 3 (Monaghan 2005; the
// CPU's `ViscosityModel::Standard`), then surface tension, adhesion, boundary friction and
// XSPH (`effects.wgsl`), each sum scaled as the CPU scales it.
@compute @workgroup_size(256)
fn non_pressure(@builtin(global_invocation_id) gid: vec3<u32>) {
    non_pressure_update(gid.x, ALL_TERMS);
}

// A step beyond the explicit viscous terms' bound (the CPU's `Effects::run` in parts):
// vtmp = v + dt (g + the other effects) first, then `P.xsph.y` times
// vtmp = v + (dt / P.xsph.y) (a_visc + a_friction), each from the velocities the last left.
@compute @workgroup_size(256)
fn non_pressure_other(@builtin(global_invocation_id) gid: vec3<u32>) {
    non_pressure_update(gid.x, OTHER_TERMS);
}

@compute @workgroup_size(256)
fn viscous_part(@builtin(global_invocation_id) gid: vec3<u32>) {
    non_pressure_update(gid.x, VISCOUS_TERMS);
}

const ALL_TERMS: u32 = 0u;
const OTHER_TERMS: u32 = 1u;
const VISCOUS_TERMS: u32 = 2u;

fn non_pressure_update(i: u32, terms: u32) {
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
    let other = terms != VISCOUS_TERMS;
    let viscous = terms != OTHER_TERMS;
    var acc = vec3<f32>(0.0);
    if (other) {
        acc = P.gravity.xyz;
    }
    if (viscous && P.step.z > 0.0) {
        acc = acc + t.viscosity * P.step.z;
    }
    if (other && tension_on()) {
        acc = acc - t.tension * P.effects.x;
    }
    if (other && adhesion_on()) {
        acc = acc - t.adhesion * P.effects.y;
    }
    if (viscous && friction_on()) {
        acc = acc + t.friction * (P.effects.w / rho_i);
    }
    if (other && xsph_on()) {
        acc = acc + t.xsph * (P.xsph.x / dt());
    }
    var step = dt();
    if (terms == VISCOUS_TERMS) {
        step = dt() / P.xsph.y;
    }
    vtmp[i] = vec4<f32>(me.v + acc * step, vi4.w);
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
