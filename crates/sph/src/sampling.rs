//! Boundary-particle sampling: turns solid geometry into point samples on its surfaces.
//!
//! The samplers here produce the static *boundary particles* of Akinci et al. (2012) boundary
//! handling: each returned point later receives a volume `1 / Σ W` and takes part in the SPH sums
//! of nearby fluid particles. For that to work the points must
//!
//! * be spaced roughly uniformly at the requested `spacing` (typically twice the particle radius),
//! * leave no holes: no point of a sampled surface is further than about `0.75 · spacing` from a
//!   sample (a fluid particle of diameter `spacing` can never slip through), and
//! * contain no near-duplicates: no two samples are closer than about `0.5 · spacing`.
//!
//! All samplers return world-space points (y is up), are deterministic (same input, same output in
//! the same order) and refuse absurd inputs with [`SamplingError::TooManyPoints`] *before*
//! allocating anything large (see [`MAX_SAMPLES`]).
//!
//! Lengths are divided into equal steps no longer than `spacing` (so a face of length `L` gets
//! `ceil(L / spacing)` steps); features thinner than half a spacing collapse into a single layer of
//! points instead of producing near-duplicate samples.

use crate::error::ValidationError;
use std::cmp::Ordering;
use std::collections::HashMap;
use std::f64::consts::PI as PI_F64;
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};

use glam::{DVec3, Vec3};

/// Why sampling refused its input.
#[derive(Debug, Clone, PartialEq)]
pub enum SamplingError {
    /// A parameter was non-finite, zero or negative where it must be positive. `name` names it
    /// (e.g. "spacing", "radius"; "min" or "base" for a non-finite position, "size.x" for a box
    /// extent `max.x - min.x`).
    InvalidParameter {
        /// Name of the offending parameter.
        name: &'static str,
        /// The offending value (for a vector parameter: the offending component).
        value: f32,
    },
    /// The surface would need more points than `limit` (guards against absurd inputs: a 1 km box
    /// at 1 mm spacing).
    TooManyPoints {
        /// Estimated number of points the input would produce.
        estimated: u64,
        /// The limit that was exceeded ([`MAX_SAMPLES`]).
        limit: u64,
    },
    /// A triangle had a non-finite vertex (index of the triangle).
    NonFiniteTriangle {
        /// Index of the first offending triangle in the input slice.
        index: usize,
    },
}

impl fmt::Display for SamplingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidParameter { name, value } => write!(
                f,
                "invalid sampling parameter `{name}` = {value}: it must be finite \
                 (and positive for lengths and counts)"
            ),
            Self::TooManyPoints { estimated, limit } => write!(
                f,
                "sampling would produce about {estimated} boundary points, more than the limit \
                 of {limit}; use a larger spacing or a smaller surface"
            ),
            Self::NonFiniteTriangle { index } => {
                write!(
                    f,
                    "triangle {index} has a non-finite (NaN or infinite) vertex"
                )
            }
        }
    }
}

impl std::error::Error for SamplingError {}

/// A sampling error as the workspace's one input error: the path is the parameter
/// (`spacing`, `radius`, `size.x`), the triangle (`triangles[i]`), or empty for a surface that
/// needs too many points; the reason is the message. Callers that embed the shape in a larger
/// input prefix the path ([`ValidationError::within`]).
impl From<SamplingError> for ValidationError {
    fn from(e: SamplingError) -> Self {
        let path = match &e {
            SamplingError::InvalidParameter { name, .. } => (*name).to_string(),
            SamplingError::NonFiniteTriangle { index } => format!("triangles[{index}]"),
            SamplingError::TooManyPoints { .. } => String::new(),
        };
        ValidationError::new(path, e.to_string())
    }
}

/// Upper bound on points any sampler returns (estimate before allocating, refuse above it).
pub const MAX_SAMPLES: u64 = 20_000_000;

/// Relative slack when dividing a length into steps, so that a length of exactly `k · spacing`
/// (up to rounding) gets `k` steps and not `k + 1`.
const STEP_SLACK: f32 = 1e-3;

/// Points per `spacing²` of sphere area, relative to a square lattice (see [`sphere_surface`]).
const SPHERE_DENSITY: f64 = 1.1;

/// Samples closer than this (times `spacing`) are merged by [`triangle_mesh`]. Just under a half:
/// a triangle's own samples are at least half a spacing apart (up to rounding) and must not merge.
const MERGE_DISTANCE: f32 = 0.49;

/// Interior lattice points of a triangle keep at least this distance (times `spacing`) from the
/// triangle's edges, which are sampled separately. Half a spacing is the sweet spot: smaller
/// margins make interior points merge with edge samples (leaving holes), larger ones widen the
/// band that only the edge samples cover.
const INTERIOR_MARGIN: f32 = 0.5;

/// Gap, in spacings, between a single-layer sampled wall and the first lattice layer of fluid
/// at which that layer reads the rest density (measured with the default cubic-spline kernel,
/// h = 4r, and the Akinci boundary volumes: at 1.0 spacing a face particle reads ρ/ρ0 = 1.064,
/// an edge particle 1.110, a corner 1.148; at 1.1 spacings 0.999; at 1.15, 0.972).
///
/// Fill a tank's interior from `wall + WALL_REST_GAP · spacing` so the water starts at rest: a
/// compressed start makes the solver push the wall layer off in its first step (DFSPH throws
/// corner particles at several m/s). `tests/tests/hydrostatic.rs` checks the figure.
pub const WALL_REST_GAP: f32 = 1.1;

/// Closed box container (a tank): points on the six inner wall planes of the box [min, max],
/// plus `layers - 1` more layers *outward* (each `spacing` further out), so walls can be thicker
/// than one particle.
///
/// Points of one layer lie on a regular lattice on each face; edges/corners are not duplicated.
/// Along each axis the lattice divides the layer's extent into `ceil(extent / spacing)` equal
/// steps, so the lattice includes the box's edges and corners exactly. `layers >= 1` (0 is
/// `InvalidParameter` "layers"). An extent below half a spacing collapses that axis to a single
/// plane through the middle of the box.
pub fn box_container(
    min: Vec3,
    max: Vec3,
    spacing: f32,
    layers: u32,
) -> Result<Vec<Vec3>, SamplingError> {
    let spacing = positive("spacing", spacing)?;
    let size = box_size(min, max)?;
    if layers == 0 {
        return Err(SamplingError::InvalidParameter {
            name: "layers",
            value: 0.0,
        });
    }
    let mut estimate = 0.0;
    for layer in 0..layers {
        let grow = 2.0 * f64::from(layer) * f64::from(spacing);
        estimate += box_shell_estimate(size.as_dvec3() + DVec3::splat(grow), spacing);
        if estimate > MAX_SAMPLES as f64 {
            break; // every layer adds points: no need to add up a billion of them
        }
    }
    let capacity = check_count(estimate)?;

    let mut points = Vec::with_capacity(capacity);
    for layer in 0..layers {
        let offset = Vec3::splat(layer as f32 * spacing);
        push_box_shell(&mut points, min - offset, max + offset, spacing);
    }
    Ok(points)
}

/// Surface of a solid box obstacle [min, max] (points on its six outer faces).
///
/// Uses the same face lattice as a single-layer [`box_container`].
pub fn box_surface(min: Vec3, max: Vec3, spacing: f32) -> Result<Vec<Vec3>, SamplingError> {
    box_container(min, max, spacing, 1)
}

/// Sphere surface (roughly uniform golden-spiral / Fibonacci points).
///
/// The point count is `round(1.1 · 4π radius² / spacing²)`: the spiral is a little less regular
/// than a square lattice, and the extra 10 % keeps every surface point within about
/// `0.73 · spacing` of a sample (neighbours stay about `0.83 · spacing` apart). A sphere so small
/// that this is a single point is represented by its centre.
pub fn sphere_surface(center: Vec3, radius: f32, spacing: f32) -> Result<Vec<Vec3>, SamplingError> {
    let center = finite("center", center)?;
    let radius = positive("radius", radius)?;
    let spacing = positive("spacing", spacing)?;
    let ratio = f64::from(radius) / f64::from(spacing);
    let count = (SPHERE_DENSITY * 4.0 * PI_F64 * ratio * ratio)
        .round()
        .max(1.0);
    let count = check_count(count)?;
    if count == 1 {
        return Ok(vec![center]);
    }

    let golden_angle = PI_F64 * (3.0 - 5f64.sqrt());
    let n = count as f64;
    let points = (0..count)
        .map(|i| {
            let i = i as f64;
            let y = 1.0 - (2.0 * i + 1.0) / n;
            let ring = (1.0 - y * y).max(0.0).sqrt();
            let (sin, cos) = (golden_angle * i).sin_cos();
            let direction = DVec3::new(ring * cos, y, ring * sin).normalize();
            center + direction.as_vec3() * radius
        })
        .collect();
    Ok(points)
}

/// Closed capped cylinder surface, axis along +y, centre `center`, `radius`, total `height`.
///
/// The side is a stack of rings (alternate rings rotated by half a step); each cap is a centre
/// point plus concentric rings, sharing its outer ring with the side. A cylinder shorter than half
/// a spacing collapses into a single disc at `center.y`.
pub fn cylinder_surface(
    center: Vec3,
    radius: f32,
    height: f32,
    spacing: f32,
) -> Result<Vec<Vec3>, SamplingError> {
    let center = finite("center", center)?;
    let radius = positive("radius", radius)?;
    let height = positive("height", height)?;
    let spacing = positive("spacing", spacing)?;
    let estimate = wall_estimate(radius, height, spacing) + 2.0 * disc_estimate(radius, spacing);
    let capacity = check_count(estimate)?;

    let mut points = Vec::with_capacity(capacity);
    if steps(height, spacing) == 0 {
        push_ring(
            &mut points,
            center,
            radius,
            ring_count(radius, spacing),
            0.0,
        );
        push_disc_interior(&mut points, center, radius, spacing);
        return Ok(points);
    }
    let bottom = center - Vec3::Y * (0.5 * height);
    let top = center + Vec3::Y * (0.5 * height);
    push_wall(&mut points, bottom, radius, height, spacing);
    push_disc_interior(&mut points, bottom, radius, spacing);
    push_disc_interior(&mut points, top, radius, spacing);
    Ok(points)
}

/// An open-top cup, axis +y: the inside floor of the cup is the disc at `base` (centre of inner
/// bottom) with `inner_radius`; inner wall goes from base.y up to base.y + `inner_height`; the wall
/// is `wall_thickness` thick (radially, and the bottom below the floor is as thick), and the rim
/// (top annulus) is closed.
///
/// The solid is sampled as nested cup-shaped layers: layer `k` is offset `d_k` into the solid
/// (radius `inner_radius + d_k`, floor at `base.y - d_k`, wall up to the rim), with the offsets
/// dividing `wall_thickness` into `ceil(wall_thickness / spacing)` equal steps. Layer 0 is the
/// inner wall and floor, the last layer the outer wall and bottom, and the top rings of all layers
/// together sample the rim. A wall thinner than `spacing` is a single layer at the inner surface.
pub fn cup(
    base: Vec3,
    inner_radius: f32,
    inner_height: f32,
    wall_thickness: f32,
    spacing: f32,
) -> Result<Vec<Vec3>, SamplingError> {
    let base = finite("base", base)?;
    let inner_radius = positive("inner_radius", inner_radius)?;
    let inner_height = positive("inner_height", inner_height)?;
    let wall_thickness = positive("wall_thickness", wall_thickness)?;
    let spacing = positive("spacing", spacing)?;

    let outer_radius = inner_radius + wall_thickness;
    let per_layer = wall_estimate(outer_radius, inner_height + wall_thickness, spacing)
        + disc_estimate(outer_radius, spacing);
    let thick = wall_thickness >= spacing;
    let layer_estimate = if thick {
        steps_estimate(f64::from(wall_thickness), f64::from(spacing)) + 1.0
    } else {
        1.0
    };
    let capacity = check_count(layer_estimate * per_layer)?;
    let layer_steps = if thick {
        steps(wall_thickness, spacing)
    } else {
        0
    };

    let mut points = Vec::with_capacity(capacity);
    let rim_y = base.y + inner_height;
    for layer in 0..=layer_steps {
        let offset = if layer == layer_steps {
            if layer_steps == 0 {
                0.0
            } else {
                wall_thickness
            }
        } else {
            wall_thickness * layer as f32 / layer_steps as f32
        };
        let floor = base - Vec3::Y * offset;
        let radius = inner_radius + offset;
        push_disc_interior(&mut points, floor, radius, spacing);
        push_wall(&mut points, floor, radius, rim_y - floor.y, spacing);
    }
    Ok(points)
}

/// Arbitrary triangle mesh, world-space triangles in (each [a, b, c]), boundary particles out.
///
/// Every triangle contributes its vertices, samples along its edges (each edge is divided into
/// `ceil(length / spacing)` equal steps, walked from its lexicographically smaller end so that a
/// shared edge yields bit-identical samples for both of its triangles), and an interior lattice of
/// rows parallel to its longest edge that keeps half a spacing away from the edges. Samples are
/// then merged greedily with a hash grid: a candidate closer than `0.49 · spacing` to an already
/// accepted sample is dropped. Candidates are visited in a fixed order (all vertices, then all edge
/// samples, then all interior samples, each in triangle order), so mesh vertices and edges win over
/// interior points and the output is deterministic.
///
/// Degenerate (zero-area) triangles are skipped, not errors; triangles smaller than `spacing`
/// still contribute their vertices, so a finely tessellated mesh is covered (then more densely
/// than one sample per spacing², since the merge keeps vertices about half a spacing apart).
///
/// Every point of a triangle is within about `0.75 · spacing` of a sample (up to `0.8 · spacing`
/// near the corners of slivers with angles below ~15°).
pub fn triangle_mesh(triangles: &[[Vec3; 3]], spacing: f32) -> Result<Vec<Vec3>, SamplingError> {
    let spacing = positive("spacing", spacing)?;
    if let Some(index) = triangles
        .iter()
        .position(|triangle| !triangle.iter().all(|vertex| vertex.is_finite()))
    {
        return Err(SamplingError::NonFiniteTriangle { index });
    }
    let estimate: f64 = triangles
        .iter()
        .filter(|triangle| !is_degenerate(triangle))
        .map(|triangle| triangle_estimate(triangle, spacing))
        .sum();
    let capacity = check_count(estimate)?;

    let solid = || triangles.iter().filter(|triangle| !is_degenerate(triangle));
    let mut merged = MergedPoints::new(MERGE_DISTANCE * spacing, capacity);
    for triangle in solid() {
        for &vertex in triangle {
            merged.insert(vertex);
        }
    }
    for triangle in solid() {
        for (i, &start) in triangle.iter().enumerate() {
            let end = triangle[(i + 1) % 3];
            for_each_edge_sample(start, end, spacing, |p| merged.insert(p));
        }
    }
    for triangle in solid() {
        for_each_interior_sample(triangle, spacing, |p| merged.insert(p));
    }
    Ok(merged.into_points())
}

// ---------------------------------------------------------------------------------------------
// Validation and size estimates
// ---------------------------------------------------------------------------------------------

/// `value` if it is finite and positive, otherwise `InvalidParameter { name, value }`.
fn positive(name: &'static str, value: f32) -> Result<f32, SamplingError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SamplingError::InvalidParameter { name, value })
    }
}

/// `value` if all its components are finite, otherwise `InvalidParameter` with the first bad one.
fn finite(name: &'static str, value: Vec3) -> Result<Vec3, SamplingError> {
    match value.to_array().into_iter().find(|c| !c.is_finite()) {
        Some(bad) => Err(SamplingError::InvalidParameter { name, value: bad }),
        None => Ok(value),
    }
}

/// Validates a box's corners and returns its (positive) size `max - min`.
fn box_size(min: Vec3, max: Vec3) -> Result<Vec3, SamplingError> {
    let min = finite("min", min)?;
    let max = finite("max", max)?;
    let size = max - min;
    positive("size.x", size.x)?;
    positive("size.y", size.y)?;
    positive("size.z", size.z)?;
    Ok(size)
}

/// Refuses an estimated point count above [`MAX_SAMPLES`]; otherwise returns it as a capacity.
fn check_count(estimate: f64) -> Result<usize, SamplingError> {
    if estimate <= MAX_SAMPLES as f64 {
        Ok(estimate.max(0.0) as usize)
    } else {
        Err(SamplingError::TooManyPoints {
            // `as` saturates; NaN (impossible with validated inputs) is reported as the maximum.
            estimated: if estimate.is_nan() {
                u64::MAX
            } else {
                estimate.ceil() as u64
            },
            limit: MAX_SAMPLES,
        })
    }
}

/// Number of equal steps, each at most `spacing` long, that divide `length`; 0 when `length` is
/// below half a spacing (the feature collapses to a single sample position).
///
/// Callers must have bounded `length / spacing` (via [`check_count`]); the cast saturates anyway.
fn steps(length: f32, spacing: f32) -> u32 {
    if length < 0.5 * spacing {
        0
    } else {
        (length / spacing - STEP_SLACK).ceil().max(1.0) as u32
    }
}

/// `f64` upper bound of [`steps`] for estimates, safe for absurd ratios.
fn steps_estimate(length: f64, spacing: f64) -> f64 {
    (length / spacing).ceil().max(1.0)
}

/// Exact point count of one [`push_box_shell`] lattice, computed in `f64` for huge boxes.
fn box_shell_estimate(size: DVec3, spacing: f32) -> f64 {
    let n = size
        .to_array()
        .map(|extent| steps_estimate(extent, f64::from(spacing)));
    let all: f64 = n.iter().map(|steps| steps + 1.0).product();
    let inner: f64 = n.iter().map(|steps| steps - 1.0).product();
    all - inner
}

/// Upper bound of the points [`push_wall`] emits.
fn wall_estimate(radius: f32, height: f32, spacing: f32) -> f64 {
    let (r, h, s) = (f64::from(radius), f64::from(height), f64::from(spacing));
    (steps_estimate(h, s) + 1.0) * (2.0 * PI_F64 * r / s + 2.0)
}

/// Upper bound of the points [`push_disc_interior`] emits.
fn disc_estimate(radius: f32, spacing: f32) -> f64 {
    let ratio = f64::from(radius) / f64::from(spacing);
    PI_F64 * ratio * ratio + 2.0 * ratio + 2.0
}

/// Rough number of output points one triangle accounts for: its area at one point per spacing²
/// plus its edge samples and vertices, each shared with a neighbour in a closed mesh.
fn triangle_estimate(triangle: &[Vec3; 3], spacing: f32) -> f64 {
    let [a, b, c] = triangle.map(|v| v.as_dvec3());
    let s = f64::from(spacing);
    let area = 0.5 * (b - a).cross(c - a).length();
    let perimeter = (b - a).length() + (c - b).length() + (a - c).length();
    area / (s * s) + 0.5 * perimeter / s + 1.5
}

// ---------------------------------------------------------------------------------------------
// Analytic shapes
// ---------------------------------------------------------------------------------------------

/// Pushes the boundary of the lattice spanning [min, max]: every lattice point with at least one
/// index on the first or last plane of its axis, so edges and corners appear once.
fn push_box_shell(points: &mut Vec<Vec3>, min: Vec3, max: Vec3, spacing: f32) {
    let axis = |lo: f32, hi: f32| -> Vec<f32> {
        let n = steps(hi - lo, spacing);
        if n == 0 {
            return vec![0.5 * (lo + hi)];
        }
        (0..=n)
            .map(|i| match i {
                0 => lo,
                _ if i == n => hi,
                _ => lo + (hi - lo) * (i as f32 / n as f32),
            })
            .collect()
    };
    let (xs, ys, zs) = (axis(min.x, max.x), axis(min.y, max.y), axis(min.z, max.z));
    let on_rim = |i: usize, len: usize| i == 0 || i + 1 == len;
    for (i, &x) in xs.iter().enumerate() {
        for (j, &y) in ys.iter().enumerate() {
            if on_rim(i, xs.len()) || on_rim(j, ys.len()) {
                points.extend(zs.iter().map(|&z| Vec3::new(x, y, z)));
            } else {
                points.push(Vec3::new(x, y, zs[0]));
                if zs.len() > 1 {
                    points.push(Vec3::new(x, y, zs[zs.len() - 1]));
                }
            }
        }
    }
}

/// Number of points on a circle of `radius` so that neighbouring points are at most `spacing`
/// apart (as chords) and, for all but the tiniest circles, at least half a spacing apart.
fn ring_count(radius: f32, spacing: f32) -> u32 {
    if radius <= 0.25 * spacing {
        1
    } else if 2.0 * radius <= spacing {
        2
    } else {
        let max_angle = (spacing / (2.0 * radius)).asin(); // half the angle of a chord `spacing`
        (std::f32::consts::PI / max_angle - STEP_SLACK)
            .ceil()
            .max(3.0) as u32
    }
}

/// Pushes `count` points on the horizontal circle of `radius` around `center`, the first at angle
/// `phase` steps (a step being `2π / count`) from +x towards +z.
fn push_ring(points: &mut Vec<Vec3>, center: Vec3, radius: f32, count: u32, phase: f32) {
    let step = std::f32::consts::TAU / count as f32;
    points.extend((0..count).map(|j| {
        let (sin, cos) = ((j as f32 + phase) * step).sin_cos();
        center + Vec3::new(radius * cos, 0.0, radius * sin)
    }));
}

/// Pushes a horizontal disc without its outer ring (which the adjoining wall samples): the centre
/// and concentric rings at radii dividing `radius` into equal steps of at most `spacing`. A disc
/// smaller than half a spacing needs nothing beyond its outer ring.
fn push_disc_interior(points: &mut Vec<Vec3>, center: Vec3, radius: f32, spacing: f32) {
    let n = steps(radius, spacing);
    if n == 0 {
        return;
    }
    points.push(center);
    for k in 1..n {
        let r = radius * (k as f32 / n as f32);
        push_ring(points, center, r, ring_count(r, spacing), 0.0);
    }
}

/// Pushes a vertical cylindrical wall of `radius` whose bottom ring is centred on `bottom` and
/// which rises `height`: rings at heights dividing `height` into equal steps of at most `spacing`,
/// alternate rings rotated by half a step. Both end rings are included (a wall lower than half a
/// spacing is just its bottom ring).
fn push_wall(points: &mut Vec<Vec3>, bottom: Vec3, radius: f32, height: f32, spacing: f32) {
    let n = steps(height, spacing);
    let count = ring_count(radius, spacing);
    for j in 0..=n {
        let rise = match j {
            0 => 0.0,
            _ if j == n => height,
            _ => height * (j as f32 / n as f32),
        };
        let phase = if j % 2 == 1 { 0.5 } else { 0.0 };
        push_ring(points, bottom + Vec3::Y * rise, radius, count, phase);
    }
}

// ---------------------------------------------------------------------------------------------
// Triangle meshes
// ---------------------------------------------------------------------------------------------

/// Whether a triangle has (numerically) zero area: its height is below 1e-6 of its longest edge.
fn is_degenerate(triangle: &[Vec3; 3]) -> bool {
    let [a, b, c] = triangle.map(|v| v.as_dvec3());
    let longest_sq = (b - a)
        .length_squared()
        .max((c - b).length_squared())
        .max((a - c).length_squared());
    let double_area = (b - a).cross(c - a).length();
    // NaN (from overflowing coordinates) compares as not greater: degenerate.
    let solid = double_area > 1e-6 * longest_sq;
    !solid
}

/// Lexicographic order of points, used to walk every edge from the same end.
fn lexicographic(a: Vec3, b: Vec3) -> Ordering {
    a.x.total_cmp(&b.x)
        .then(a.y.total_cmp(&b.y))
        .then(a.z.total_cmp(&b.z))
}

/// Calls `emit` for the samples strictly between the edge's ends (the ends are the triangle's
/// vertices), dividing the edge into equal steps of at most `spacing`. The result depends only on
/// the unordered pair of ends.
fn for_each_edge_sample(a: Vec3, b: Vec3, spacing: f32, mut emit: impl FnMut(Vec3)) {
    let (start, end) = if lexicographic(a, b) == Ordering::Greater {
        (b, a)
    } else {
        (a, b)
    };
    let delta = end - start;
    let n = (delta.length() / spacing - STEP_SLACK).ceil().max(1.0) as u32;
    for i in 1..n {
        emit(start + delta * (i as f32 / n as f32));
    }
}

/// Calls `emit` for the interior lattice of a (non-degenerate) triangle.
///
/// With `A B` the longest edge and `C` the opposite vertex, rows run parallel to `A B` at heights
/// dividing the triangle's height into equal steps of at most `spacing` (the rows at `A B` and at
/// `C` belong to the edges). On each row the part at least [`INTERIOR_MARGIN`] · `spacing` away
/// from the edges `A C` and `B C` is divided into equal steps of at most `spacing`, ends included.
fn for_each_interior_sample(triangle: &[Vec3; 3], spacing: f32, mut emit: impl FnMut(Vec3)) {
    let longest = (0..3)
        .max_by(|&i, &j| {
            let length = |k: usize| (triangle[(k + 1) % 3] - triangle[k]).length_squared();
            length(i).total_cmp(&length(j)).then(j.cmp(&i)) // first index wins ties
        })
        .unwrap_or(0);
    let a = triangle[longest];
    let b = triangle[(longest + 1) % 3];
    let c = triangle[(longest + 2) % 3];

    let base_length = (b - a).length();
    let along = (b - a) / base_length;
    let apex = (c - a).dot(along); // in [0, base_length]: A and B are acute
    let up = c - a - along * apex;
    let height = up.length();
    let rows = (height / spacing - STEP_SLACK).ceil().max(1.0) as u32;
    if rows < 2 || !height.is_finite() {
        return;
    }
    let up = up / height;
    let margin = INTERIOR_MARGIN * spacing;
    // Along a row, staying `margin` away from an edge through the apex costs margin / sin(angle).
    let inset_left = margin * (c - a).length() / height;
    let inset_right = margin * (c - b).length() / height;

    for k in 1..rows {
        let t = k as f32 / rows as f32;
        let left = apex * t + inset_left;
        let right = base_length + (apex - base_length) * t - inset_right;
        if right < left {
            break; // rows only get shorter towards the apex
        }
        let row_origin = a + up * (height * t);
        let length = right - left;
        match steps(length, spacing) {
            0 => emit(row_origin + along * (0.5 * (left + right))),
            n => {
                for j in 0..=n {
                    let x = if j == n {
                        right
                    } else {
                        left + length * (j as f32 / n as f32)
                    };
                    emit(row_origin + along * x);
                }
            }
        }
    }
}

/// Sentinel "no point" index in [`MergedPoints`]' linked lists.
const NONE: u32 = u32::MAX;

/// Accepted samples plus a hash grid for the greedy merge of near-duplicates.
///
/// The grid's cells are twice the merge distance wide, so a query ball touches at most two cells
/// per axis (eight in all). Each cell stores the head of a linked list through `next`.
struct MergedPoints {
    points: Vec<Vec3>,
    next: Vec<u32>,
    heads: HashMap<(i32, i32, i32), u32, BuildHasherDefault<CellHasher>>,
    inv_cell: f32,
    min_distance_sq: f32,
}

impl MergedPoints {
    fn new(min_distance: f32, capacity: usize) -> Self {
        Self {
            points: Vec::with_capacity(capacity),
            next: Vec::with_capacity(capacity),
            heads: HashMap::with_capacity_and_hasher(capacity, BuildHasherDefault::default()),
            inv_cell: 1.0 / (2.0 * min_distance),
            min_distance_sq: min_distance * min_distance,
        }
    }

    /// Accepts `p` unless an accepted point is closer than the merge distance.
    fn insert(&mut self, p: Vec3) {
        let grid = p * self.inv_cell;
        let floor = grid.floor();
        let frac = grid - floor;
        // Float-to-int `as` saturates, which keeps neighbouring cells adjacent even far out.
        let cell = (floor.x as i32, floor.y as i32, floor.z as i32);
        let side = |f: f32| if f < 0.5 { -1 } else { 1 };
        let (dx, dy, dz) = (side(frac.x), side(frac.y), side(frac.z));
        let neighbours = [
            (0, 0, 0),
            (dx, 0, 0),
            (0, dy, 0),
            (0, 0, dz),
            (dx, dy, 0),
            (dx, 0, dz),
            (0, dy, dz),
            (dx, dy, dz),
        ];
        for (ox, oy, oz) in neighbours {
            let key = (
                cell.0.saturating_add(ox),
                cell.1.saturating_add(oy),
                cell.2.saturating_add(oz),
            );
            let Some(&head) = self.heads.get(&key) else {
                continue;
            };
            let mut index = head;
            while index != NONE {
                let i = index as usize;
                if self.points[i].distance_squared(p) < self.min_distance_sq {
                    return;
                }
                index = self.next[i];
            }
        }
        let index = u32::try_from(self.points.len()).expect("sample count is bounded");
        let head = self.heads.entry(cell).or_insert(NONE);
        self.next.push(*head);
        *head = index;
        self.points.push(p);
    }

    fn into_points(self) -> Vec<Vec3> {
        self.points
    }
}

/// Small, fast hasher for grid cell keys (multiply-rotate mixing with a final avalanche).
#[derive(Default)]
struct CellHasher(u64);

impl CellHasher {
    fn mix(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(23) ^ word).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

impl Hasher for CellHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.mix(u64::from_le_bytes(word));
        }
    }

    fn write_i32(&mut self, value: i32) {
        self.mix(u64::from(value as u32));
    }

    fn finish(&self) -> u64 {
        let mut h = self.0;
        h ^= h >> 32;
        h = h.wrapping_mul(0xd6e8_feb8_6659_fd93);
        h ^ (h >> 32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::{PI, TAU};

    /// Deterministic pseudo-random numbers in [0, 1) for test geometry.
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }

        fn unit_vector(&mut self) -> Vec3 {
            loop {
                let v = Vec3::new(self.next(), self.next(), self.next()) * 2.0 - Vec3::ONE;
                if (0.01..=1.0).contains(&v.length_squared()) {
                    return v.normalize();
                }
            }
        }
    }

    /// Hash grid over sample points for nearest-distance queries in tests.
    struct Lookup<'a> {
        points: &'a [Vec3],
        cell: f32,
        cells: HashMap<(i32, i32, i32), Vec<usize>>,
    }

    impl<'a> Lookup<'a> {
        fn new(points: &'a [Vec3], cell: f32) -> Self {
            let mut cells: HashMap<_, Vec<usize>> = HashMap::new();
            for (i, &p) in points.iter().enumerate() {
                cells.entry(Self::key(p, cell)).or_default().push(i);
            }
            Self {
                points,
                cell,
                cells,
            }
        }

        fn key(p: Vec3, cell: f32) -> (i32, i32, i32) {
            let g = (p / cell).floor();
            (g.x as i32, g.y as i32, g.z as i32)
        }

        /// Indices of the samples in the 27 cells around `p`.
        fn near(&self, p: Vec3) -> impl Iterator<Item = usize> + '_ {
            let (x, y, z) = Self::key(p, self.cell);
            (-1..=1)
                .flat_map(move |dx| {
                    (-1..=1).flat_map(move |dy| (-1..=1).map(move |dz| (dx, dy, dz)))
                })
                .filter_map(move |(dx, dy, dz)| self.cells.get(&(x + dx, y + dy, z + dz)))
                .flatten()
                .copied()
        }

        /// Distance from `p` to the nearest sample, or infinity if none is within one cell.
        fn nearest(&self, p: Vec3) -> f32 {
            let best = self
                .near(p)
                .map(|i| self.points[i].distance(p))
                .fold(f32::INFINITY, f32::min);
            if best <= self.cell {
                best
            } else {
                f32::INFINITY
            }
        }

        /// Largest nearest-sample distance over the probes.
        fn max_gap(&self, probes: impl IntoIterator<Item = Vec3>) -> f32 {
            probes
                .into_iter()
                .map(|p| self.nearest(p))
                .fold(0.0, f32::max)
        }

        /// Smallest distance between two samples (infinity if none are within one cell).
        fn min_pair_distance(&self) -> f32 {
            let mut best = f32::INFINITY;
            for (i, &p) in self.points.iter().enumerate() {
                for j in self.near(p).filter(|&j| j != i) {
                    best = best.min(self.points[j].distance(p));
                }
            }
            best
        }
    }

    /// Smallest pairwise distance by brute force.
    fn brute_min_distance(points: &[Vec3]) -> f32 {
        let mut best = f32::INFINITY;
        for (i, a) in points.iter().enumerate() {
            for b in &points[i + 1..] {
                best = best.min(a.distance(*b));
            }
        }
        best
    }

    /// `n × n` probe points on the parallelogram `origin + u·[0,1] + v·[0,1]`.
    fn grid_probes(origin: Vec3, u: Vec3, v: Vec3, n: usize) -> Vec<Vec3> {
        let mut probes = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (i as f32 / (n - 1) as f32, j as f32 / (n - 1) as f32);
                probes.push(origin + u * a + v * b);
            }
        }
        probes
    }

    /// Probe points on the six faces of the box [min, max].
    fn box_face_probes(min: Vec3, max: Vec3, n: usize) -> Vec<Vec3> {
        let size = max - min;
        let (x, y, z) = (Vec3::X * size.x, Vec3::Y * size.y, Vec3::Z * size.z);
        let mut probes = Vec::new();
        for (origin, u, v) in [
            (min, y, z),
            (min + x, y, z),
            (min, x, z),
            (min + y, x, z),
            (min, x, y),
            (min + z, x, y),
        ] {
            probes.extend(grid_probes(origin, u, v, n));
        }
        probes
    }

    /// Probe points inside a triangle on a barycentric grid.
    fn triangle_probes(t: &[Vec3; 3], n: usize) -> Vec<Vec3> {
        let mut probes = Vec::new();
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (a, b) = (i as f32 / n as f32, j as f32 / n as f32);
                probes.push(t[0] + (t[1] - t[0]) * a + (t[2] - t[0]) * b);
            }
        }
        probes
    }

    /// The 12 triangles of the box [min, max], two per face.
    fn box_triangles(min: Vec3, max: Vec3) -> Vec<[Vec3; 3]> {
        let corner = |i: usize| {
            Vec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            )
        };
        let quads = [
            [0, 2, 6, 4],
            [1, 5, 7, 3],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 1, 3, 2],
            [4, 6, 7, 5],
        ];
        quads
            .iter()
            .flat_map(|q| {
                let [a, b, c, d] = q.map(corner);
                [[a, b, c], [a, c, d]]
            })
            .collect()
    }

    /// `n × n` quads (two triangles each) covering the square [0, size]² in the plane z = 0.
    fn tessellated_square(size: f32, n: usize) -> Vec<[Vec3; 3]> {
        let vertex = |i: usize, j: usize| {
            Vec3::new(size * i as f32 / n as f32, size * j as f32 / n as f32, 0.0)
        };
        let mut triangles = Vec::with_capacity(2 * n * n);
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (vertex(i, j), vertex(i + 1, j));
                let (c, d) = (vertex(i + 1, j + 1), vertex(i, j + 1));
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
        triangles
    }

    /// A UV sphere of radius 1 at the origin with `2 · stacks · slices` triangles (minus the
    /// degenerate ones at the poles, which are kept as zero-area triangles).
    fn uv_sphere(stacks: usize, slices: usize) -> Vec<[Vec3; 3]> {
        let vertex = |i: usize, j: usize| {
            let polar = PI * i as f32 / stacks as f32;
            let azimuth = TAU * j as f32 / slices as f32;
            Vec3::new(
                polar.sin() * azimuth.cos(),
                polar.cos(),
                polar.sin() * azimuth.sin(),
            )
        };
        let mut triangles = Vec::with_capacity(2 * stacks * slices);
        for i in 0..stacks {
            for j in 0..slices {
                let (a, b) = (vertex(i, j), vertex(i + 1, j));
                let (c, d) = (vertex(i + 1, j + 1), vertex(i, j + 1));
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
        triangles
    }

    fn invalid(name: &'static str) -> impl Fn(&SamplingError) -> bool {
        move |e| matches!(e, SamplingError::InvalidParameter { name: n, .. } if *n == name)
    }

    fn too_many(result: Result<Vec<Vec3>, SamplingError>) -> bool {
        matches!(
            result,
            Err(SamplingError::TooManyPoints { estimated, limit })
                if estimated > limit && limit == MAX_SAMPLES
        )
    }

    // -- box_container / box_surface -------------------------------------------------------

    #[test]
    fn box_container_count_matches_lattice_formula() {
        // Steps per axis 10 × 5 × 7: (11·6·8) lattice points minus the (9·4·6) inside.
        let one = box_container(Vec3::ZERO, Vec3::new(1.0, 0.5, 0.7), 0.1, 1).unwrap();
        assert_eq!(one.len(), 11 * 6 * 8 - 9 * 4 * 6);
        // The second layer is the box grown by 0.1: steps 12 × 7 × 9.
        let two = box_container(Vec3::ZERO, Vec3::new(1.0, 0.5, 0.7), 0.1, 2).unwrap();
        assert_eq!(two.len(), one.len() + 13 * 8 * 10 - 11 * 6 * 8);
        assert_eq!(&two[..one.len()], &one[..]);
        // Sizes that are not multiples of the spacing round the step count up: 11 × 5 × 8.
        let odd = box_container(Vec3::ZERO, Vec3::new(1.05, 0.5, 0.73), 0.1, 1).unwrap();
        assert_eq!(odd.len(), 12 * 6 * 9 - 10 * 4 * 7);
        // A box obstacle's surface is the same lattice.
        let min = Vec3::new(-0.3, 0.2, 1.0);
        let max = Vec3::new(0.4, 0.9, 1.35);
        assert_eq!(
            box_surface(min, max, 0.07).unwrap(),
            box_container(min, max, 0.07, 1).unwrap()
        );
    }

    #[test]
    fn box_container_points_lie_on_wall_planes() {
        let (min, max) = (Vec3::new(-0.5, 0.0, 0.25), Vec3::new(0.55, 0.8, 0.9));
        let points = box_container(min, max, 0.1, 1).unwrap();
        assert!(!points.is_empty());
        for p in &points {
            let inside = p.cmpge(min - 1e-5).all() && p.cmple(max + 1e-5).all();
            let on_plane =
                (0..3).any(|a| (p[a] - min[a]).abs() <= 1e-5 || (p[a] - max[a]).abs() <= 1e-5);
            assert!(inside && on_plane, "{p} is not on a wall of the box");
        }
    }

    #[test]
    fn box_container_outer_layer_is_one_spacing_outside() {
        let (min, max, s) = (Vec3::ZERO, Vec3::new(0.6, 0.4, 0.5), 0.1);
        let inner = box_container(min, max, s, 1).unwrap();
        let both = box_container(min, max, s, 2).unwrap();
        let outer = &both[inner.len()..];
        assert!(!outer.is_empty());
        for p in outer {
            // Distance outside the box along each axis; the largest is the distance to the box.
            let outside = (min - *p).max(*p - max).max(Vec3::ZERO);
            let out = outside.max_element();
            assert!((out - s).abs() <= 1e-5, "{p} is {out} outside, not {s}");
            let distance = inner
                .iter()
                .map(|q| q.distance(*p))
                .fold(f32::MAX, f32::min);
            assert!(
                distance >= s - 1e-5,
                "{p} is {distance} from the inner layer"
            );
        }
    }

    #[test]
    fn box_container_has_no_near_duplicates() {
        for (max, s, layers) in [
            (Vec3::new(0.6, 0.4, 0.5), 0.1, 1),
            (Vec3::new(0.63, 0.41, 0.27), 0.1, 3),
            (Vec3::new(0.3, 0.04, 0.3), 0.1, 1), // y collapses to one plane
            (Vec3::new(0.3, 0.06, 0.3), 0.1, 1), // two planes 0.6 spacing apart
        ] {
            let points = box_container(Vec3::ZERO, max, s, layers).unwrap();
            let d = brute_min_distance(&points);
            assert!(d >= 0.5 * s - 1e-6, "{max} x{layers}: min distance {d}");
        }
    }

    #[test]
    fn box_container_has_no_holes() {
        let (min, max, s) = (Vec3::new(0.1, 0.0, -0.2), Vec3::new(1.13, 0.77, 0.5), 0.1);
        let points = box_container(min, max, s, 2).unwrap();
        let lookup = Lookup::new(&points, s);
        for (lo, hi) in [(min, max), (min - s, max + s)] {
            let gap = lookup.max_gap(box_face_probes(lo, hi, 60));
            assert!(gap <= 0.75 * s, "hole of {gap} in the box wall");
        }
    }

    // -- sphere_surface ---------------------------------------------------------------------

    #[test]
    fn sphere_points_are_on_the_sphere_and_cover_it() {
        let mut rng = Lcg(11);
        for (center, radius, s) in [
            (Vec3::new(1.0, -2.0, 0.5), 1.0, 0.1),
            (Vec3::ZERO, 0.3, 0.1),
            (Vec3::new(0.0, 3.0, 0.0), 2.0, 0.13),
        ] {
            let points = sphere_surface(center, radius, s).unwrap();
            for p in &points {
                let r = p.distance(center);
                assert!((r - radius).abs() <= 1e-4 * radius.max(1.0), "{p} at {r}");
            }
            let expected = 4.0 * PI * radius * radius / (s * s);
            let ratio = points.len() as f32 / expected;
            assert!((0.75..=1.25).contains(&ratio), "{} points", points.len());

            let lookup = Lookup::new(&points, s);
            let probes = (0..20_000).map(|_| center + rng.unit_vector() * radius);
            let gap = lookup.max_gap(probes);
            assert!(gap <= 0.75 * s, "hole of {gap} on the sphere");
            let d = lookup.min_pair_distance();
            assert!(d >= 0.5 * s, "min distance {d}");
        }
    }

    #[test]
    fn tiny_sphere_is_its_centre() {
        let center = Vec3::new(1.0, 2.0, 3.0);
        assert_eq!(sphere_surface(center, 0.01, 0.1).unwrap(), vec![center]);
    }

    // -- cylinder_surface -------------------------------------------------------------------

    #[test]
    fn cylinder_points_are_on_the_surface_cover_it_and_are_spaced() {
        let mut rng = Lcg(5);
        for (center, radius, height, s) in [
            (Vec3::new(0.5, 1.0, -0.5), 0.4, 0.9, 0.1),
            (Vec3::ZERO, 0.07, 0.33, 0.1),
            (Vec3::ZERO, 1.3, 0.26, 0.12),
        ] {
            let points = cylinder_surface(center, radius, height, s).unwrap();
            let half = 0.5 * height;
            for p in &points {
                let local = *p - center;
                let rho = local.x.hypot(local.z);
                let on_side = (rho - radius).abs() <= 1e-4 && local.y.abs() <= half + 1e-4;
                let on_cap = (local.y.abs() - half).abs() <= 1e-4 && rho <= radius + 1e-4;
                assert!(on_side || on_cap, "{p} is not on the cylinder");
            }
            let lookup = Lookup::new(&points, s);
            let probes = (0..20_000).map(|_| {
                let angle = TAU * rng.next();
                let (sin, cos) = angle.sin_cos();
                if rng.next() < 0.5 {
                    let y = height * (rng.next() - 0.5);
                    center + Vec3::new(radius * cos, y, radius * sin)
                } else {
                    let r = radius * rng.next().sqrt();
                    let y = if rng.next() < 0.5 { -half } else { half };
                    center + Vec3::new(r * cos, y, r * sin)
                }
            });
            let gap = lookup.max_gap(probes);
            assert!(gap <= 0.75 * s, "hole of {gap} on cylinder r={radius}");
            let d = brute_min_distance(&points);
            assert!(d >= 0.5 * s, "min distance {d} on cylinder r={radius}");
        }
    }

    // -- cup --------------------------------------------------------------------------------

    /// Whether `p` is in the solid of the cup (with tolerance `tol`).
    fn in_cup_solid(p: Vec3, base: Vec3, ri: f32, hi: f32, t: f32, tol: f32) -> bool {
        let local = p - base;
        let rho = local.x.hypot(local.z);
        let wall = rho >= ri - tol && rho <= ri + t + tol && local.y >= -tol && local.y <= hi + tol;
        let bottom = rho <= ri + t + tol && local.y >= -t - tol && local.y <= tol;
        wall || bottom
    }

    /// Probe points on the cylinder wall of `radius` from `y0` to `y1`, and on the disc of
    /// `disc_radius` at `disc_y` (relative to `base`).
    fn cup_probes(
        base: Vec3,
        radius: f32,
        y0: f32,
        y1: f32,
        disc_radius: f32,
        disc_y: f32,
    ) -> Vec<Vec3> {
        let mut probes = Vec::new();
        for i in 0..=200 {
            let angle = TAU * i as f32 / 200.0;
            let (sin, cos) = angle.sin_cos();
            for j in 0..=40 {
                let y = y0 + (y1 - y0) * j as f32 / 40.0;
                probes.push(base + Vec3::new(radius * cos, y, radius * sin));
                let r = disc_radius * j as f32 / 40.0;
                probes.push(base + Vec3::new(r * cos, disc_y, r * sin));
            }
        }
        probes
    }

    #[test]
    fn cup_points_are_in_the_wall_and_leave_no_holes() {
        let base = Vec3::new(0.2, 0.5, -0.1);
        let (ri, hi, s) = (0.3, 0.4, 0.1);
        // Thinner than a spacing (one layer), exactly one, in between, and several spacings.
        for t in [0.05, 0.1, 0.15, 0.25, 0.3] {
            let points = cup(base, ri, hi, t, s).unwrap();
            for p in &points {
                assert!(
                    in_cup_solid(*p, base, ri, hi, t, 1e-4),
                    "t={t}: {p} outside the wall"
                );
            }
            let lookup = Lookup::new(&points, s);
            let inner = lookup.max_gap(cup_probes(base, ri, 0.0, hi, ri, 0.0));
            assert!(
                inner <= 0.75 * s,
                "t={t}: hole of {inner} on the inner surface"
            );
            let d = brute_min_distance(&points);
            assert!(d >= 0.5 * s - 1e-6, "t={t}: min distance {d}");

            if t >= s {
                // The outer wall, the outer bottom and the rim annulus are covered as well.
                let ro = ri + t;
                let outer = lookup.max_gap(cup_probes(base, ro, -t, hi, ro, -t));
                assert!(
                    outer <= 0.75 * s,
                    "t={t}: hole of {outer} on the outer surface"
                );
                let rim: Vec<Vec3> = (0..=400)
                    .flat_map(|i| {
                        let (sin, cos) = (TAU * i as f32 / 400.0).sin_cos();
                        (0..=10).map(move |j| {
                            let r = ri + t * j as f32 / 10.0;
                            base + Vec3::new(r * cos, hi, r * sin)
                        })
                    })
                    .collect();
                let rim_gap = lookup.max_gap(rim);
                assert!(rim_gap <= 0.75 * s, "t={t}: hole of {rim_gap} on the rim");
            }
        }
    }

    #[test]
    fn thick_cup_wall_is_filled_through_its_thickness() {
        let (base, ri, hi, t, s) = (Vec3::ZERO, 0.25, 0.3, 0.32, 0.1);
        let points = cup(base, ri, hi, t, s).unwrap();
        let lookup = Lookup::new(&points, s);
        let mut rng = Lcg(9);
        let mut probes = Vec::new();
        while probes.len() < 20_000 {
            let p = Vec3::new(
                (2.0 * rng.next() - 1.0) * (ri + t),
                -t + (hi + t) * rng.next(),
                (2.0 * rng.next() - 1.0) * (ri + t),
            );
            if in_cup_solid(p, base, ri, hi, t, 0.0) {
                probes.push(p);
            }
        }
        // Layers at most a spacing apart, each covered to ~0.71 spacing: √(0.5² + 0.71²) ≈ 0.87.
        let gap = lookup.max_gap(probes);
        assert!(gap <= 0.9 * s, "void of {gap} inside the cup wall");
    }

    // -- triangle_mesh ----------------------------------------------------------------------

    #[test]
    fn mesh_cube_is_covered_once() {
        let (min, max) = (Vec3::ZERO, Vec3::ONE);
        let triangles = box_triangles(min, max);
        for s in [0.1, 0.13, 0.27] {
            let points = triangle_mesh(&triangles, s).unwrap();
            for p in &points {
                let inside = p.cmpge(min - 1e-5).all() && p.cmple(max + 1e-5).all();
                let on_face =
                    (0..3).any(|a| (p[a] - min[a]).abs() <= 1e-5 || (p[a] - max[a]).abs() <= 1e-5);
                assert!(inside && on_face, "{p} is not on the cube");
            }
            let lookup = Lookup::new(&points, s);
            let gap = lookup.max_gap(box_face_probes(min, max, 80));
            assert!(gap <= 0.75 * s, "s={s}: hole of {gap}");
            let d = brute_min_distance(&points);
            assert!(d >= 0.45 * s, "s={s}: near-duplicates {d} apart");
            let ratio = points.len() as f32 * s * s / 6.0;
            if s < 0.2 {
                // Coarser spacings are dominated by the cube's edges and corners.
                assert!(
                    (0.8..=1.5).contains(&ratio),
                    "s={s}: {} points",
                    points.len()
                );
            }
        }
    }

    #[test]
    fn mesh_skips_degenerate_triangles() {
        let cube = box_triangles(Vec3::ZERO, Vec3::ONE);
        let expected = triangle_mesh(&cube, 0.1).unwrap();
        let collinear = [Vec3::ZERO, Vec3::new(0.5, 0.5, 0.5), Vec3::ONE];
        let point = [Vec3::splat(3.0); 3];
        let mut with_degenerate = vec![collinear];
        with_degenerate.extend_from_slice(&cube[..5]);
        with_degenerate.push(point);
        with_degenerate.extend_from_slice(&cube[5..]);
        assert_eq!(triangle_mesh(&with_degenerate, 0.1).unwrap(), expected);
        assert!(triangle_mesh(&[collinear, point], 0.1).unwrap().is_empty());
        assert!(triangle_mesh(&[], 0.1).unwrap().is_empty());
    }

    #[test]
    fn mesh_rejects_non_finite_vertices() {
        let mut triangles = box_triangles(Vec3::ZERO, Vec3::ONE);
        triangles[2][1].y = f32::NAN;
        triangles[7][0].x = f32::INFINITY;
        assert_eq!(
            triangle_mesh(&triangles, 0.1),
            Err(SamplingError::NonFiniteTriangle { index: 2 })
        );
    }

    #[test]
    fn mesh_flat_square_has_one_point_per_spacing_squared() {
        let s = 0.1;
        let square = [
            [
                Vec3::ZERO,
                Vec3::new(10.0, 0.0, 0.0),
                Vec3::new(10.0, 10.0, 0.0),
            ],
            [
                Vec3::ZERO,
                Vec3::new(10.0, 10.0, 0.0),
                Vec3::new(0.0, 10.0, 0.0),
            ],
        ];
        let points = triangle_mesh(&square, s).unwrap();
        let expected = 100.0 / (s * s);
        let ratio = points.len() as f32 / expected;
        assert!((0.8..=1.2).contains(&ratio), "{} points", points.len());
        assert!(points.iter().all(|p| p.z == 0.0));
    }

    #[test]
    fn mesh_finer_than_spacing_is_covered_by_its_vertices() {
        let s = 0.1;
        let triangles = tessellated_square(1.0, 50); // edges of 0.2 spacing
        let points = triangle_mesh(&triangles, s).unwrap();
        let lookup = Lookup::new(&points, s);
        let probes = grid_probes(Vec3::ZERO, Vec3::X, Vec3::Y, 101);
        let gap = lookup.max_gap(probes);
        assert!(gap <= 0.75 * s, "hole of {gap}");
        let d = lookup.min_pair_distance();
        assert!(d >= 0.45 * s, "near-duplicates {d} apart");
        // Every sample is a mesh vertex.
        let on_grid = |c: f32| ((c * 50.0).round() - c * 50.0).abs() < 1e-3;
        assert!(points.iter().all(|p| on_grid(p.x) && on_grid(p.y)));
    }

    #[test]
    fn mesh_single_triangles_of_any_shape_have_no_holes() {
        let mut rng = Lcg(7);
        let s = 0.1;
        for _ in 0..200 {
            let scale = 0.05 + 3.0 * rng.next();
            let normal = rng.unit_vector();
            let u = normal.any_orthonormal_vector();
            let v = normal.cross(u);
            let mut corner = || (u * rng.next() + v * rng.next()) * scale;
            let t = [corner(), corner(), corner()];
            let points = triangle_mesh(&[t], s).unwrap();
            if is_degenerate(&t) {
                continue;
            }
            let lookup = Lookup::new(&points, s);
            let gap = lookup.max_gap(triangle_probes(&t, 120));
            assert!(gap <= 0.82 * s, "hole of {gap} in {t:?}");
            let d = lookup.min_pair_distance();
            assert!(d >= 0.45 * s, "near-duplicates {d} apart in {t:?}");
            for p in &points {
                assert!((*p - t[0]).dot(normal).abs() <= 1e-4, "{p} off the plane");
            }
        }
    }

    #[test]
    fn mesh_100k_triangles_is_deterministic_and_covered() {
        // (its speed, about 40 ms in release, is a benchmark matter, not asserted here)
        let triangles = uv_sphere(158, 316); // 99_856 triangles, edges ≈ 0.02
        let s = 0.02;
        let points = triangle_mesh(&triangles, s).unwrap();
        assert_eq!(triangle_mesh(&triangles, s).unwrap(), points);

        let area_count = 4.0 * PI / (s * s);
        let ratio = points.len() as f32 / area_count;
        assert!((0.9..=2.5).contains(&ratio), "{} points", points.len());
        let lookup = Lookup::new(&points, s);
        let mut rng = Lcg(13);
        // Probes on the sphere are within the chord sagitta (≈ 1e-4) of the mesh.
        let gap = lookup.max_gap((0..20_000).map(|_| rng.unit_vector()));
        assert!(gap <= 0.8 * s, "hole of {gap}");
        let d = lookup.min_pair_distance();
        assert!(d >= 0.45 * s, "near-duplicates {d} apart");
    }

    // -- errors -----------------------------------------------------------------------------

    #[test]
    fn bad_parameters_are_named() {
        let (o, one) = (Vec3::ZERO, Vec3::ONE);
        for s in [0.0, -0.1, f32::NAN, f32::INFINITY] {
            let spacing = invalid("spacing");
            assert!(spacing(&box_container(o, one, s, 1).unwrap_err()));
            assert!(spacing(&box_surface(o, one, s).unwrap_err()));
            assert!(spacing(&sphere_surface(o, 1.0, s).unwrap_err()));
            assert!(spacing(&cylinder_surface(o, 1.0, 1.0, s).unwrap_err()));
            assert!(spacing(&cup(o, 1.0, 1.0, 0.1, s).unwrap_err()));
            assert!(spacing(&triangle_mesh(&[], s).unwrap_err()));
        }
        let err = sphere_surface(o, -1.0, 0.1).unwrap_err();
        assert_eq!(
            err,
            SamplingError::InvalidParameter {
                name: "radius",
                value: -1.0
            }
        );
        assert!(invalid("radius")(
            &cylinder_surface(o, -1.0, 1.0, 0.1).unwrap_err()
        ));
        assert!(invalid("height")(
            &cylinder_surface(o, 1.0, 0.0, 0.1).unwrap_err()
        ));
        assert!(invalid("inner_radius")(
            &cup(o, -1.0, 1.0, 0.1, 0.1).unwrap_err()
        ));
        assert!(invalid("inner_height")(
            &cup(o, 1.0, f32::NAN, 0.1, 0.1).unwrap_err()
        ));
        assert!(invalid("wall_thickness")(
            &cup(o, 1.0, 1.0, 0.0, 0.1).unwrap_err()
        ));
        assert!(invalid("base")(
            &cup(Vec3::NAN, 1.0, 1.0, 0.1, 0.1).unwrap_err()
        ));
        assert!(invalid("center")(
            &sphere_surface(Vec3::INFINITY, 1.0, 0.1).unwrap_err()
        ));
        assert!(invalid("layers")(
            &box_container(o, one, 0.1, 0).unwrap_err()
        ));
        assert!(invalid("min")(
            &box_container(Vec3::NAN, one, 0.1, 1).unwrap_err()
        ));
        assert!(invalid("size.y")(
            &box_surface(o, Vec3::new(1.0, 0.0, 1.0), 0.1).unwrap_err()
        ));
        assert!(invalid("size.x")(&box_surface(one, o, 0.1).unwrap_err()));
    }

    #[test]
    fn absurd_sizes_are_refused_before_allocating() {
        // each of these would need gigabytes if it were attempted
        let km = Vec3::splat(1000.0);
        let mm = 0.001;
        assert!(too_many(box_container(Vec3::ZERO, km, mm, 1)));
        assert!(too_many(box_container(
            Vec3::ZERO,
            Vec3::ONE,
            0.1,
            u32::MAX
        )));
        assert!(too_many(box_surface(Vec3::ZERO, km, mm)));
        assert!(too_many(sphere_surface(Vec3::ZERO, 1000.0, mm)));
        assert!(too_many(cylinder_surface(Vec3::ZERO, 1000.0, 1000.0, mm)));
        assert!(too_many(cylinder_surface(Vec3::ZERO, 0.01, 1e9, mm)));
        assert!(too_many(cup(Vec3::ZERO, 1000.0, 1000.0, 1.0, mm)));
        assert!(too_many(cup(Vec3::ZERO, 0.1, 0.1, 1e9, mm)));
        assert!(too_many(triangle_mesh(&box_triangles(Vec3::ZERO, km), mm)));
        assert!(too_many(sphere_surface(
            Vec3::ZERO,
            f32::MAX,
            f32::MIN_POSITIVE
        )));
    }

    #[test]
    fn errors_display_the_offending_field() {
        let message = SamplingError::InvalidParameter {
            name: "spacing",
            value: -2.0,
        }
        .to_string();
        assert!(
            message.contains("spacing") && message.contains("-2"),
            "{message}"
        );
        let message = SamplingError::TooManyPoints {
            estimated: 123,
            limit: 45,
        }
        .to_string();
        assert!(
            message.contains("123") && message.contains("45"),
            "{message}"
        );
        let message = SamplingError::NonFiniteTriangle { index: 17 }.to_string();
        assert!(message.contains("17"), "{message}");
        let e = ValidationError::from(SamplingError::NonFiniteTriangle { index: 17 });
        assert_eq!(e.path, "triangles[17]");
        let e = ValidationError::from(SamplingError::InvalidParameter {
            name: "radius",
            value: -1.0,
        })
        .within("shape");
        assert_eq!(e.path, "shape.radius");
        assert!(e.reason.contains("-1"), "{e}");
    }

    #[test]
    fn samplers_are_deterministic() {
        let c = Vec3::new(0.1, 0.2, 0.3);
        assert_eq!(
            cup(c, 0.3, 0.4, 0.2, 0.07).unwrap(),
            cup(c, 0.3, 0.4, 0.2, 0.07).unwrap()
        );
        assert_eq!(
            sphere_surface(c, 0.5, 0.05).unwrap(),
            sphere_surface(c, 0.5, 0.05).unwrap()
        );
        let cube = box_triangles(c, c + 1.0);
        assert_eq!(
            triangle_mesh(&cube, 0.09).unwrap(),
            triangle_mesh(&cube, 0.09).unwrap()
        );
    }
}
