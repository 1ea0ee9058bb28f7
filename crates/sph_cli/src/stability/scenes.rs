//! Building blocks of the cases: settings for a solver and a flow speed, tanks, blocks, cups,
//! and running until a condition.

use super::*;

/// Settings for particle radius `r`, the solver set up for `v_ref`, CFL stepping.
pub(super) fn settings(solver: SolverKind, r: f32, v_ref: f32) -> SimulationSettings {
    SimulationSettings {
        particle_radius: r,
        solver: solver.settings(v_ref),
        ..Default::default()
    }
}

/// Adds a lattice block (spacing 2r) starting at `first`; returns how many were added.
pub(super) fn add_block(
    world: &mut FluidWorld,
    first: Vec3,
    counts: [u32; 3],
    velocity: Vec3,
) -> usize {
    let d = world.settings().spacing();
    world.add_particles(lattice(first, counts, d).into_iter().map(|p| (p, velocity)))
}

/// The closed 30 × 30 × 14 cm tank of cases 4, 7c and 12 (r = 1 cm).
pub(super) const SMALL_TANK: Vec3 = Vec3::new(0.3, 0.3, 0.14);

/// Cases 4, 7c and 12: [`SMALL_TANK`] with a resting 10 × 5 × 4 block in it (see
/// [`add_resting_block`]), set up for free fall across the tank; returns the world, its
/// monitor and the block's particle count.
pub(super) fn block_in_tank(solver: SolverKind) -> (FluidWorld, Monitor, usize) {
    let v_ref = (2.0 * G * SMALL_TANK.y).sqrt();
    let mut world = tank_world(settings(solver, 0.01, v_ref), SMALL_TANK);
    let n = add_resting_block(&mut world);
    (world, Monitor::closed(v_ref), n)
}

/// Adds the 10 × 5 × 4 block at rest two spacings from the corner of the tank.
pub(super) fn add_resting_block(world: &mut FluidWorld) -> usize {
    let d = world.settings().spacing();
    add_block(world, Vec3::splat(2.0 * d), [10, 5, 4], Vec3::ZERO)
}

/// Inside / outside a closed box [0, size].
pub(super) fn in_box(size: Vec3) -> impl Fn(Vec3) -> Region {
    move |p| {
        if p.cmpge(Vec3::ZERO).all() && p.cmple(size).all() {
            Region::Inside
        } else {
            Region::Outside
        }
    }
}

/// A cup of boundary particles: axis y, inner floor centred at the local origin.
#[derive(Debug, Clone, Copy)]
pub(super) struct CupShape {
    pub(super) radius: f32,
    pub(super) height: f32,
}

impl CupShape {
    /// The cup of cases 2 and 3.
    pub(super) const TEST: CupShape = CupShape {
        radius: 0.1,
        height: 0.14,
    };

    /// A single layer of boundary particles on the inner surface: a wall one particle diameter
    /// thick (the sampler makes a wall thinner than a spacing a single layer).
    pub(super) fn sample(&self, spacing: f32) -> Vec<Vec3> {
        sampling::cup(Vec3::ZERO, self.radius, self.height, 0.5 * spacing, spacing).expect("cup")
    }

    /// Region of a point given in the cup's frame: inside the cavity, on the far side of its
    /// wall or floor, or neutral (at or above the rim, or the band a spacing below the rim
    /// outside the wall, which water spilling over the rim passes through).
    pub(super) fn region(&self, local: Vec3, spacing: f32) -> Region {
        let radial = (local.x * local.x + local.z * local.z).sqrt();
        if local.y >= self.height {
            Region::Neutral
        } else if radial < self.radius && local.y > 0.0 {
            Region::Inside
        } else if local.y < self.height - spacing {
            Region::Outside
        } else {
            Region::Neutral
        }
    }

    /// Lattice points filling the cup from 2 spacings above the floor to `fill` of its height,
    /// at least 1.5 spacings from the wall (centre to wall).
    pub(super) fn fill(&self, spacing: f32, fill: f32) -> Vec<Vec3> {
        let n = (self.radius / spacing).ceil() as i32;
        let mut out = Vec::new();
        let mut y = 2.0 * spacing;
        while y <= fill * self.height {
            for i in -n..=n {
                for k in -n..=n {
                    let x = (i as f32 + 0.5) * spacing;
                    let z = (k as f32 + 0.5) * spacing;
                    if (x * x + z * z).sqrt() <= self.radius - 1.5 * spacing {
                        out.push(Vec3::new(x, y, z));
                    }
                }
            }
            y += spacing;
        }
        out
    }
}

/// Advances until `until` in frames of `frame` seconds, observing each with `region`.
pub(super) fn run_until(
    world: &mut FluidWorld,
    m: &mut Monitor,
    until: f64,
    frame: f32,
    region: &impl Fn(Vec3) -> Region,
) {
    if m.epoch == 0 {
        m.begin(world, region);
    }
    while world.time() < until - 1e-9 {
        let f = world.advance(frame);
        m.observe(world, &f, region);
        if f.substeps == 0
            && f.simulated == 0.0
            && !matches!(world.settings().time_step, TimeStepMode::Fixed { .. })
        {
            m.check(false, "a frame took no substep");
            break;
        }
    }
}

/// Kinetic energy per particle (J) and centre of mass.
pub(super) fn energy_and_centre(world: &FluidWorld) -> (f64, Vec3) {
    let n = world.len().max(1) as f64;
    let m = world.settings().particle_mass() as f64;
    let ke: f64 = world
        .velocities()
        .iter()
        .map(|v| 0.5 * m * v.length_squared() as f64)
        .sum();
    let c = world
        .positions()
        .iter()
        .fold(sph::glam::DVec3::ZERO, |a, p| a + p.as_dvec3())
        / n;
    (ke / n, c.as_vec3())
}
