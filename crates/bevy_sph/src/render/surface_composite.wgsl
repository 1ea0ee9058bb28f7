// bevy_sph surface mode, the composite: shades the smoothed water surface into the main
// colour target. Normals come from the smoothed eye depth (of the two neighbours on each axis,
// the one with the smaller depth step, so that silhouettes do not bend them); the refracted
// opaque colour behind is attenuated by Beer–Lambert absorption over the splatted thickness;
// Schlick's Fresnel (F0 = 0.02, water) blends in the reflected sky; a Blinn–Phong highlight
// shows the sun.
#import bevy_render::view::View
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput

struct Fluid {
    absorption: vec4<f32>,
    sky_zenith: vec4<f32>,
    sky_horizon: vec4<f32>,
    sun: vec4<f32>,
    radius_scale: f32,
    smoothing_radius: f32,
    depth_range: f32,
    refraction: f32,
    max_filter_pixels: f32,
    thickness_scale_factor: f32,
    particle_radius: f32,
    _pad: f32,
};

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

// The derivative of the surface along one screen axis, from the neighbour with the smaller
// depth step (a missing neighbour never wins).
fn axis_derivative(pixel: vec2<i32>, p: vec3<f32>, step: vec2<i32>) -> vec3<f32> {
    let a = pixel + step;
    let b = pixel - step;
    let da = load_depth(a);
    let db = load_depth(b);
    let pa = view_position(vec2<f32>(a) + 0.5, da) - p;
    let pb = p - view_position(vec2<f32>(b) + 0.5, db);
    if da <= 0.0 && db <= 0.0 {
        return vec3<f32>(vec2<f32>(step), 0.0);
    }
    if db <= 0.0 || (da > 0.0 && abs(pa.z) < abs(pb.z)) {
        return pa;
    }
    return pb;
}

@fragment
fn composite(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(in.position.xy);
    let d = load_depth(pixel);
    if d <= 0.0 {
        discard;
    }
    let p = view_position(in.position.xy, d);
    let ddx = axis_derivative(pixel, p, vec2<i32>(1, 0));
    let ddy = axis_derivative(pixel, p, vec2<i32>(0, 1));
    // screen y runs down: cross(down, right) faces the camera
    var n = normalize(cross(ddy, ddx));
    if n.z < 0.0 {
        n = -n;
    }

    let size = vec2<f32>(textureDimensions(scene));
    let thick = textureSampleLevel(thickness, linear_sampler, in.position.xy / size, 0.0).r;

    let world_n = normalize((view.world_from_view * vec4<f32>(n, 0.0)).xyz);
    let world_p = (view.world_from_view * vec4<f32>(p, 1.0)).xyz;
    let orthographic = view.clip_from_view[3][3] == 1.0;
    var to_eye = normalize(view.world_position - world_p);
    if orthographic {
        to_eye = normalize(view.world_from_view[2].xyz);
    }
    let cos_theta = clamp(dot(world_n, to_eye), 0.0, 1.0);
    let fresnel = F0 + (1.0 - F0) * pow(1.0 - cos_theta, 5.0);

    // the sky, reflected
    let r = reflect(-to_eye, world_n);
    let sky = mix(fluid.sky_horizon.rgb, fluid.sky_zenith.rgb, sqrt(clamp(r.y, 0.0, 1.0)));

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
    let highlight = fluid.sun.w * pow(max(dot(world_n, h), 0.0), 400.0);

    let color = mix(transmitted, sky, fresnel) + vec3<f32>(highlight);
    return vec4<f32>(color, 1.0);
}
