// bevy_sph: the fluid uniform every water shader reads (`FluidUniform` in `surface.rs`, the
// same layout field for field).
#define_import_path bevy_sph::fluid_uniform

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
    env_intensity: f32,
    env_rotation: vec4<f32>,
};
