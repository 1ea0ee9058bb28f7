// bevy_sph surface mode, depth smoothing: one direction of a separable narrow-range filter
// (after Truong & Yuksel 2018, "A narrow-range filter for screen-space fluid rendering").
// Around the centre's eye depth z0 only a narrow range of depths counts: neighbours more than
// δ behind belong to water behind and are left out, more than δ in front are clamped to δ, so
// silhouettes stay sharp while the bumps of the spheres are smoothed away. The range is taken
// around the plane through z0 with the local slope (estimated from two neighbours), so that a
// surface seen at a grazing angle is smoothed as a surface and not cut into terraces. The
// filter's pixel radius is the world smoothing radius projected at z0.
//
// `close_x` / `close_y`, run once before the smoothing: a depth-aware closing of the splat.
// An empty pixel between two pieces of water on the same row (column), nearer to each other
// than the smoothing radius and at depths within the narrow range of each other, takes the
// depth interpolated between them: the gaps between the spheres of a thin stream and the
// notches between them on a silhouette fill, while nothing grows outward (an empty pixel with
// water on one side only stays empty).
//
// Also `write_depth`: the smoothed water's depth into the view's depth buffer.
#import bevy_render::view::View
#import bevy_sph::fluid_uniform::Fluid
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput


@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<uniform> fluid: Fluid;
@group(0) @binding(2) var fluid_depth: texture_2d<f32>;

fn load_depth(p: vec2<i32>) -> f32 {
    let size = vec2<i32>(textureDimensions(fluid_depth));
    if any(p < vec2<i32>(0)) || any(p >= size) {
        return 0.0;
    }
    return textureLoad(fluid_depth, p, 0).r;
}

// clip w at eye depth d (perspective: d, orthographic: 1)
fn clip_w(d: f32) -> f32 {
    return view.clip_from_view[2][3] * -d + view.clip_from_view[3][3];
}

fn smooth_along(pixel: vec2<i32>, step: vec2<i32>) -> f32 {
    let z0 = load_depth(pixel);
    if z0 <= 0.0 {
        return 0.0;
    }
    let pixels_per_metre = view.clip_from_view[1][1] * 0.5 * view.viewport.w / clip_w(z0);
    let radius = min(fluid.smoothing_radius * pixels_per_metre, fluid.max_filter_pixels);
    let taps = i32(radius);
    if taps < 1 {
        return z0;
    }
    let range = fluid.depth_range;
    // the surface's slope along this axis (depth per pixel), from the neighbours at ±h: a
    // slanted surface is a plane, not a discontinuity, so the range follows the plane
    let h = max(taps / 3, 1);
    let za = load_depth(pixel + step * h);
    let zb = load_depth(pixel - step * h);
    let reach = range * f32(h);
    let a_ok = za > 0.0 && abs(za - z0) < reach;
    let b_ok = zb > 0.0 && abs(zb - z0) < reach;
    var slope = 0.0;
    if a_ok && b_ok {
        slope = (za - zb) / f32(2 * h);
    } else if a_ok {
        slope = (za - z0) / f32(h);
    } else if b_ok {
        slope = (z0 - zb) / f32(h);
    }
    let sigma = max(radius * 0.5, 0.5);
    let inv = 1.0 / (2.0 * sigma * sigma);
    var sum = 0.0;
    var weight = 0.0;
    for (var i = -taps; i <= taps; i++) {
        let z = load_depth(pixel + step * i);
        if z <= 0.0 {
            continue;
        }
        // narrow range around the plane: behind it by more than the range is other water,
        // in front of it by more is clamped to the range
        let residual = z - (z0 + slope * f32(i));
        if residual > range {
            continue;
        }
        let w = exp(-f32(i * i) * inv);
        sum += max(residual, -range) * w;
        weight += w;
    }
    return z0 + sum / weight;
}

// The first water within `reach` pixels of `pixel` along `step` (`x`: its distance, 0 when
// none; `y`: its depth).
fn first_water(pixel: vec2<i32>, step: vec2<i32>, reach: i32) -> vec2<f32> {
    for (var i = 1; i <= reach; i++) {
        let z = load_depth(pixel + step * i);
        if z > 0.0 {
            return vec2<f32>(f32(i), z);
        }
    }
    return vec2<f32>(0.0);
}

fn close_along(pixel: vec2<i32>, step: vec2<i32>) -> f32 {
    let z0 = load_depth(pixel);
    if z0 > 0.0 {
        return z0;
    }
    let reach = i32(fluid.max_filter_pixels * 0.5);
    let a = first_water(pixel, step, reach);
    if a.x == 0.0 {
        return 0.0;
    }
    let b = first_water(pixel, -step, reach);
    if b.x == 0.0 {
        return 0.0;
    }
    // the gap, against the smoothing radius projected at the nearer side's depth
    let z = min(a.y, b.y);
    let pixels_per_metre = view.clip_from_view[1][1] * 0.5 * view.viewport.w / clip_w(z);
    let gap = a.x + b.x - 1.0;
    if gap > fluid.smoothing_radius * pixels_per_metre || abs(a.y - b.y) > fluid.depth_range {
        return 0.0;
    }
    return mix(a.y, b.y, a.x / (a.x + b.x));
}

@fragment
fn close_x(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    return vec4<f32>(close_along(vec2<i32>(in.position.xy), vec2<i32>(1, 0)), 0.0, 0.0, 1.0);
}

@fragment
fn close_y(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    return vec4<f32>(close_along(vec2<i32>(in.position.xy), vec2<i32>(0, 1)), 0.0, 0.0, 1.0);
}

@fragment
fn smooth_x(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    return vec4<f32>(smooth_along(vec2<i32>(in.position.xy), vec2<i32>(1, 0)), 0.0, 0.0, 1.0);
}

@fragment
fn smooth_y(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    return vec4<f32>(smooth_along(vec2<i32>(in.position.xy), vec2<i32>(0, 1)), 0.0, 0.0, 1.0);
}

@fragment
fn write_depth(in: FullscreenVertexOutput) -> @builtin(frag_depth) f32 {
    let d = load_depth(vec2<i32>(in.position.xy));
    if d <= 0.0 {
        discard;
    }
    let clip = view.clip_from_view * vec4<f32>(0.0, 0.0, -d, 1.0);
    return clip.z / clip.w;
}
