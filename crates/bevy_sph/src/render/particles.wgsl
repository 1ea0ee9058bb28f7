// bevy_sph: one instanced draw of all fluid particles. Each instance is a sphere mesh moved to
// the particle's position, scaled to its radius, and shaded with a head light and a key light.
#import bevy_pbr::mesh_view_bindings::view

struct Vertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) i_position_radius: vec4<f32>,
    @location(4) i_color: vec4<f32>,
};

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) color: vec4<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) world_position: vec3<f32>,
};

@vertex
fn vertex(vertex: Vertex) -> VertexOutput {
    let world = vertex.position * vertex.i_position_radius.w + vertex.i_position_radius.xyz;
    var out: VertexOutput;
    out.clip_position = view.clip_from_world * vec4<f32>(world, 1.0);
    out.color = vertex.i_color;
    out.normal = vertex.normal;
    out.world_position = world;
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let to_eye = normalize(view.world_position - in.world_position);
    let key = normalize(vec3<f32>(0.4, 1.0, 0.3));
    let diffuse = 0.3 + 0.45 * max(dot(n, key), 0.0) + 0.25 * max(dot(n, to_eye), 0.0);
    let half_vector = normalize(key + to_eye);
    let specular = 0.35 * pow(max(dot(n, half_vector), 0.0), 40.0);
    return vec4<f32>(in.color.rgb * diffuse + vec3<f32>(specular), in.color.a);
}
