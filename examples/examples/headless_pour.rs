//! Headless pour: a nozzle fills a cup made of boundary particles, with no window.
//!
//! ```text
//! cargo run --release -p examples --example headless_pour
//! ```
//! Prints, once a simulated second, how much water there is, how much of it is in the cup, and
//! what the step cost.

use sph::prelude::*;
use sph::scene::BoundarySpec;
use sph::shape::Shape;

fn main() {
    let cup_radius = 0.08;
    let scene = Scene {
        name: "headless pour".into(),
        settings: SimulationSettings {
            particle_radius: 0.008,
            max_particles: 8000,
            ..Default::default()
        },
        boundaries: vec![BoundarySpec {
            name: "cup".into(),
            shape: Shape::Cup {
                inner_radius: cup_radius,
                inner_height: 0.12,
                wall_thickness: 0.016,
            },
            motion: BoundaryMotion::Static,
            pose: Pose::default(),
            linear_velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            spacing: None,
        }],
        emitters: vec![NozzleEmitter {
            position: Vec3::new(0.02, 0.25, 0.0),
            direction: Vec3::new(-0.2, -1.0, 0.0),
            radius: 0.03,
            speed: 1.0,
            rate: None,
            enabled: true,
        }],
        colliders: vec![Collider::plane(Vec3::new(0.0, -0.05, 0.0), Vec3::Y)],
        ..Default::default()
    };
    let mut world = match scene.build() {
        Ok(w) => w,
        Err(e) => {
            eprintln!("scene refused: {e}");
            std::process::exit(1);
        }
    };
    println!("boundary particles: {}", world.boundaries.particle_count());
    for second in 1..=4 {
        let mut ms = 0.0;
        let mut substeps = 0;
        for _ in 0..60 {
            let f = world.advance(1.0 / 60.0);
            ms += f.times.total_ms();
            substeps += f.substeps;
        }
        let in_cup = world
            .positions()
            .iter()
            .filter(|p| p.y > -0.001 && (p.x * p.x + p.z * p.z).sqrt() < cup_radius)
            .count();
        println!(
            "t = {second} s: {} particles, {in_cup} in the cup; {substeps} substeps, {:.2} ms per substep, density error {:.3} %",
            world.len(),
            ms / substeps.max(1) as f64,
            100.0 * world.last_stats().density_error_avg
        );
    }
}
