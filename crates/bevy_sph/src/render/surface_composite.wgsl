// bevy_sph surface mode, the composite: shades the smoothed water surface into the main
// colour target. Normals come from the smoothed eye depth (of the two neighbours on each axis,
// the one with the smaller depth step, so that silhouettes do not bend them); the refracted
// opaque colour behind is attenuated by Beer–Lambert absorption over the splatted thickness;
// Schlick's Fresnel (F0 = 0.02, water) blends in the reflection: of the camera's environment
// map where it has one (its specular cubemap along the reflected view ray, at roughness 0,
// as Bevy's light probes sample it), of a sky gradient otherwise; a Blinn–Phong highlight
// shows the sun. Where the water is thin (a sphere's chord or less) it fades out: the
// coverage 1 − exp(−thickness / r) blends the shaded water over the unrefracted background,
// so thin streams and the rim are transparent at their edges instead of cut out.
#import bevy_render::view::View
#import bevy_sph::fluid_uniform::Fluid
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput


@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<uniform> fluid: Fluid;
@group(0) @binding(2) var fluid_depth: texture_2d<f32>;
@group(0) @binding(3) var thickness: texture_2d<f32>;
@group(0) @binding(4) var scene: texture_2d<f32>;
#ifdef MULTISAMPLED
@group(0) @binding(5) var opaque_depth: texture_depth_multisampled_2d;
#else
@group(0) @binding(5) var opaque_depth: texture_depth_2d;
#endif
@group(0) @binding(6) var linear_sampler: sampler;
@group(0) @binding(7) var env_map: texture_cube<f32>;

const F0: f32 = 0.02;

fn load_depth(p: vec2<i32>) -> f32 {
    let size = vec2<i32>(textureDimensions(fluid_depth));
    if any(p < vec2<i32>(0)) || any(p >= size) {
        return 0.0;
    }
    return textureLoad(fluid_depth, p, 0).r;
}

fn opaque_at(pixel: vec2<f32>) -> f32 {
    let size = vec2<i32>(textureDimensions(opaque_depth));
    let p = clamp(vec2<i32>(pixel), vec2<i32>(0), size - 1);
    return textureLoad(opaque_depth, p, 0);
}

// `v` rotated by the unit quaternion `q` (xyzw).
fn quat_rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

// What the water reflects along the world direction `r`: the environment map's radiance
// (times its intensity and the view's exposure, as Bevy's lit materials see it), or the sky.
fn reflected(r: vec3<f32>) -> vec3<f32> {
    if fluid.env_intensity > 0.0 {
        var dir = quat_rotate(fluid.env_rotation, r);
        // cubemaps are left-handed
        dir.z = -dir.z;
        let radiance = textureSampleLevel(env_map, linear_sampler, dir, 0.0).rgb;
        return radiance * fluid.env_intensity * view.exposure;
    }
    return mix(fluid.sky_horizon.rgb, fluid.sky_zenith.rgb, sqrt(clamp(r.y, 0.0, 1.0)));
}

// The splatted thickness at a full-resolution pixel.
fn thickness_at(pixel: vec2<f32>, size: vec2<f32>) -> f32 {
    return textureSampleLevel(thickness, linear_sampler, pixel / size, 0.0).r;
}

// The thickness of the water at `pixel` (eye depth `d`), averaged over a 3 × 3 grid of
// `spacing` px around it, counting only the taps on the same water (the smoothed depth within
// `range` of `d`): the pattern of the particles (a stream's rings, the lumps of a rim) averages
// out, a thin stream keeps its thickness (the empty taps beside it do not count), and a
// pixel the closing filled between two pieces of water takes theirs.
// Also returns (y) the share of the kernel's weight that fell on that water: 1 inside, about
// a half on a straight silhouette, less at a corner or on a stream narrower than the grid.
fn water_thickness(pixel: vec2<f32>, d: f32, size: vec2<f32>, spacing: f32, range: f32) -> vec2<f32> {
    var sum = 0.0;
    var weight = 0.0;
    for (var j = -1; j <= 1; j++) {
        for (var i = -1; i <= 1; i++) {
            let q = pixel + vec2<f32>(f32(i), f32(j)) * spacing;
            let z = load_depth(vec2<i32>(q));
            if z <= 0.0 || abs(z - d) > range {
                continue;
            }
            // a binomial 3 × 3 kernel: 4 at the centre, 2 on the axes, 1 at the corners
            let w = f32((2 - abs(i)) * (2 - abs(j)));
            sum += thickness_at(q, size) * w;
            weight += w;
        }
    }
    return vec2<f32>(sum / max(weight, 1.0), weight / 16.0);
}

// clip w at eye depth d (perspective: d, orthographic: 1)
fn clip_w(d: f32) -> f32 {
    return view.clip_from_view[2][3] * -d + view.clip_from_view[3][3];
}

// View-space position of the pixel centre `pixel` at eye depth `d` (any projection).
fn view_position(pixel: vec2<f32>, d: f32) -> vec3<f32> {
    let ndc = vec2<f32>(
        (pixel.x - view.viewport.x) / view.viewport.z * 2.0 - 1.0,
        1.0 - (pixel.y - view.viewport.y) / view.viewport.w * 2.0,
    );
    let m = view.clip_from_view;
    let z = -d;
    let w = m[2][3] * z + m[3][3];
    let x = (ndc.x * w - m[2][0] * z - m[3][0]) / m[0][0];
    let y = (ndc.y * w - m[2][1] * z - m[3][1]) / m[1][1];
    return vec3<f32>(x, y, z);
}

// The derivative of the surface along one screen axis over `k` pixels, from the neighbour
// with the smaller depth step (a missing neighbour never wins); zero when both are missing.
fn one_sided(pixel: vec2<i32>, p: vec3<f32>, step: vec2<i32>, k: i32) -> vec3<f32> {
    let a = pixel + step * k;
    let b = pixel - step * k;
    let da = load_depth(a);
    let db = load_depth(b);
    if da <= 0.0 && db <= 0.0 {
        return vec3<f32>(0.0);
    }
    let pa = view_position(vec2<f32>(a) + 0.5, da) - p;
    let pb = p - view_position(vec2<f32>(b) + 0.5, db);
    if db <= 0.0 || (da > 0.0 && abs(pa.z) < abs(pb.z)) {
        return pa / f32(k);
    }
    return pb / f32(k);
}

// The derivative of the surface along one screen axis (a flat step where both neighbours are
// missing).
fn axis_derivative(pixel: vec2<i32>, p: vec3<f32>, step: vec2<i32>) -> vec3<f32> {
    let near = one_sided(pixel, p, step, 1);
    if all(near == vec3<f32>(0.0)) {
        return vec3<f32>(vec2<f32>(step), 0.0);
    }
    return near;
}

// The view-space normal of the smoothed surface at `pixel` (view-space position `p`), facing
// the camera.
fn normal_at(pixel: vec2<i32>, p: vec3<f32>) -> vec3<f32> {
    let ddx = axis_derivative(pixel, p, vec2<i32>(1, 0));
    let ddy = axis_derivative(pixel, p, vec2<i32>(0, 1));
    // screen y runs down: cross(down, right) faces the camera
    let n = normalize(cross(ddy, ddx));
    if n.z < 0.0 {
        return -n;
    }
    return n;
}

@fragment
fn composite(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.position.xy);
    let d = load_depth(pixel);
    if d <= 0.0 {
        discard;
    }
    let p = view_position(in.position.xy, d);
    var n = normal_at(pixel, p);

    let size = vec2<f32>(textureDimensions(scene));
    let pixels_per_metre = view.clip_from_view[1][1] * 0.5 * view.viewport.w / clip_w(d);
    let gap = min(fluid.smoothing_radius * pixels_per_metre, fluid.max_filter_pixels * 0.5);
    let around = water_thickness(in.position.xy, d, size, max(gap * 0.5, 1.0), 2.0 * fluid.depth_range);
    let thick = around.x;
    let coverage = 1.0 - exp(-thick / fluid.particle_radius);
    // the sun's highlight needs a normal from water all around: at a silhouette the normal
    // comes from one side, a pixel-scale staircase, and a sharp highlight would glint on it
    let interior = smoothstep(0.55, 0.95, around.y);
    // the normal is averaged with its four neighbours' on the same water: the pixel-scale
    // noise of the smoothed depth (a staircase at silhouettes, the odd sphere peeking
    // through) would otherwise glint, in the Fresnel reflection and the highlight
    var neighbours = 0.0;
    {
        var sum = n;
        for (var k = 0; k < 4; k++) {
            let e = vec2<i32>(select(0, 1 - 2 * (k & 1), k < 2), select(0, 1 - 2 * (k & 1), k >= 2));
            let q = pixel + e;
            let z = load_depth(q);
            if z <= 0.0 || abs(z - d) > fluid.depth_range {
                continue;
            }
            sum += normal_at(q, view_position(vec2<f32>(q) + 0.5, z));
            neighbours += 1.0;
        }
        n = normalize(sum);
    }
    // a pixel with few neighbours on its water (a lone pixel of a sphere behind, a spike of
    // the outline) has no normal worth reflecting along: it reflects as if facing the camera
    let reliable = smoothstep(1.0, 3.0, neighbours);

    let world_n = normalize((view.world_from_view * vec4<f32>(n, 0.0)).xyz);
    let world_p = (view.world_from_view * vec4<f32>(p, 1.0)).xyz;
    let orthographic = view.clip_from_view[3][3] == 1.0;
    var to_eye = normalize(view.world_position - world_p);
    if orthographic {
        to_eye = normalize(view.world_from_view[2].xyz);
    }
    let cos_theta = clamp(dot(world_n, to_eye), 0.0, 1.0);
    let fresnel = F0 + (1.0 - F0) * pow(1.0 - cos_theta, 5.0) * reliable;

    // the environment (or the sky), reflected
    let sky = reflected(reflect(-to_eye, world_n));

    // the opaque scene behind, refracted: shifted along the normal's screen tilt, more where
    // the water is thick; not where that would pick up something in front of the water
    let body = clamp(thick / (4.0 * fluid.particle_radius), 0.0, 1.0);
    let shift = vec2<f32>(n.x, -n.y) * fluid.refraction * view.viewport.w * body;
    let clip = view.clip_from_view * vec4<f32>(p, 1.0);
    var behind = in.position.xy + shift;
    if opaque_at(behind) > clip.z / clip.w {
        behind = in.position.xy;
    }
    let background = textureSampleLevel(scene, linear_sampler, behind / size, 0.0).rgb;
    let transmitted = background * exp(-fluid.absorption.rgb * thick);

    let h = normalize(fluid.sun.xyz + to_eye);
    let highlight = fluid.sun.w * interior * reliable * pow(max(dot(world_n, h), 0.0), 200.0);

    let water = mix(transmitted, sky, fresnel) + vec3<f32>(highlight);
    let plain = textureSampleLevel(scene, linear_sampler, in.position.xy / size, 0.0).rgb;
    return vec4<f32>(mix(plain, water, coverage), 1.0);
}
