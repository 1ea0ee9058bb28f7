// bevy_sph particles mode: one instanced draw of sphere impostors. Each instance is a
// camera-facing quad around the particle; the fragment turns it into the sphere (normal and
// depth) and shades it with a head light and a key light.
#import bevy_render::view::View
#import bevy_sph::fluid_uniform::Fluid

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<uniform> fluid: Fluid;

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) center: vec3<f32>,
    @location(2) radius: f32,
    @location(3) color: vec4<f32>,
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
    out.color = color;
    return out;
}

struct FragmentOutput {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
};

@fragment
fn fragment(in: VertexOutput) -> FragmentOutput {
    let r2 = dot(in.uv, in.uv);
    if r2 > 1.0 {
        discard;
    }
    // view space: the camera looks down -z, so the visible half has n.z > 0
    let n = vec3<f32>(in.uv, sqrt(1.0 - r2));
    let p = in.center + n * in.radius;
    let clip = view.clip_from_view * vec4<f32>(p, 1.0);
    let to_eye = normalize(-p);
    let key = normalize((view.view_from_world * vec4<f32>(0.4, 1.0, 0.3, 0.0)).xyz);
    let diffuse = 0.3 + 0.45 * max(dot(n, key), 0.0) + 0.25 * max(dot(n, to_eye), 0.0);
    let half_vector = normalize(key + to_eye);
    let specular = 0.35 * pow(max(dot(n, half_vector), 0.0), 40.0);
    var out: FragmentOutput;
    out.color = vec4<f32>(in.color.rgb * diffuse + vec3<f32>(specular), in.color.a);
    out.depth = clip.z / clip.w;
    return out;
}
