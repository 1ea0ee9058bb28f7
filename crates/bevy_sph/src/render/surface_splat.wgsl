// bevy_sph surface mode, the particle splats: every particle as a camera-facing quad turned
// into a sphere in the fragment. `depth` writes the eye depth of the nearest sphere (the
// pipeline's own depth buffer keeps the nearest); `thickness` adds the chord length of every
// sphere (additive blending, reduced resolution). Both discard what the opaque scene hides.
#import bevy_render::view::View
#import bevy_sph::fluid_uniform::Fluid

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<uniform> fluid: Fluid;
#ifdef MULTISAMPLED
@group(0) @binding(2) var opaque_depth: texture_depth_multisampled_2d;
#else
@group(0) @binding(2) var opaque_depth: texture_depth_2d;
#endif

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) center: vec3<f32>,
    @location(2) radius: f32,
};

@vertex
fn vertex(
    @builtin(vertex_index) index: u32,
    @location(0) position_radius: vec4<f32>,
    @location(1) color: vec4<f32>,
) -> VertexOutput {
    let corner = vec2<f32>(f32(index & 1u), f32(index >> 1u)) * 2.0 - 1.0;
    let radius = position_radius.w * fluid.radius_scale;
    let center = (view.view_from_world * vec4<f32>(position_radius.xyz, 1.0)).xyz;
    var out: VertexOutput;
    out.clip_position = view.clip_from_view * vec4<f32>(center + vec3<f32>(corner * radius, 0.0), 1.0);
    out.uv = corner;
    out.center = center;
    out.radius = radius;
    return out;
}

// The opaque scene's depth (reverse z: larger is nearer) at a full-resolution pixel.
fn opaque_at(pixel: vec2<f32>) -> f32 {
    let size = vec2<i32>(textureDimensions(opaque_depth));
    let p = clamp(vec2<i32>(pixel), vec2<i32>(0), size - 1);
    return textureLoad(opaque_depth, p, 0);
}

// The front point of the sphere under this fragment (view space), or discard.
fn sphere_front(in: VertexOutput) -> vec4<f32> {
    let r2 = dot(in.uv, in.uv);
    if r2 > 1.0 {
        discard;
    }
    let h = sqrt(1.0 - r2);
    return vec4<f32>(in.center + vec3<f32>(in.uv, h) * in.radius, h);
}

fn ndc_depth(p: vec3<f32>) -> f32 {
    let clip = view.clip_from_view * vec4<f32>(p, 1.0);
    return clip.z / clip.w;
}

struct DepthOutput {
    @location(0) eye_depth: f32,
    @builtin(frag_depth) depth: f32,
};

@fragment
fn depth(in: VertexOutput) -> DepthOutput {
    let front = sphere_front(in);
    let d = ndc_depth(front.xyz);
    if d < opaque_at(in.clip_position.xy) {
        discard;
    }
    var out: DepthOutput;
    out.eye_depth = -front.z;
    out.depth = d;
    return out;
}

@fragment
fn thickness(in: VertexOutput) -> @location(0) vec4<f32> {
    let front = sphere_front(in);
    let full = in.clip_position.xy / fluid.thickness_scale_factor;
    if ndc_depth(front.xyz) < opaque_at(full) {
        discard;
    }
    return vec4<f32>(2.0 * front.w * in.radius, 0.0, 0.0, 1.0);
}
