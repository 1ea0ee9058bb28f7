//! Where particles come from and where they go: nozzle emitters, lattice fills, kill volumes.

use crate::error::ValidationError;
use crate::settings::{Aabb, check, positive};
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// A nozzle that shoots a round stream.
///
/// The stream is made of discs of particles on a hexagonal lattice of spacing 2r; a new disc
/// leaves the nozzle every time the previous one has moved 2r, so the stream enters at rest
/// density. `rate` can thin it out (fewer discs); it never makes it denser.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NozzleEmitter {
    /// Centre of the nozzle's opening (m).
    pub position: Vec3,
    /// Direction of the stream (normalised on use).
    pub direction: Vec3,
    /// Radius of the opening (m).
    pub radius: f32,
    /// Exit speed (m/s).
    pub speed: f32,
    /// Particles per second at most; `None` = a full stream (π R² · speed / (2r)³).
    pub rate: Option<f32>,
    /// Emitting or not.
    pub enabled: bool,
}

impl Default for NozzleEmitter {
    fn default() -> Self {
        Self {
            position: Vec3::ZERO,
            direction: Vec3::NEG_Y,
            radius: 0.05,
            speed: 1.0,
            rate: None,
            enabled: true,
        }
    }
}

impl NozzleEmitter {
    /// Checks the parameters; `field` prefixes the names in errors.
    pub fn validate(&self, field: &str) -> Result<(), ValidationError> {
        check(
            self.position.is_finite(),
            &format!("{field}.position"),
            "must be finite",
        )?;
        check(
            self.direction.is_finite() && self.direction.length() > 1e-6,
            &format!("{field}.direction"),
            "must be a finite, non-zero vector",
        )?;
        positive(self.radius, &format!("{field}.radius"))?;
        positive(self.speed, &format!("{field}.speed"))?;
        check(
            self.speed <= 100.0,
            &format!("{field}.speed"),
            "must be at most 100 m/s",
        )?;
        if let Some(rate) = self.rate {
            check(
                rate.is_finite() && rate >= 0.0,
                &format!("{field}.rate"),
                format!("must be finite and ≥ 0 (got {rate})"),
            )?;
        }
        Ok(())
    }

    /// Particles per second of a full stream with spacing `spacing`.
    pub fn full_rate(&self, spacing: f32) -> f32 {
        disc_pattern(self.radius, spacing).len() as f32 * self.speed / spacing
    }
}

/// Offsets of a disc of radius `radius` filled with a hexagonal lattice of spacing `spacing`,
/// in the plane z = 0. Always holds at least the centre.
pub fn disc_pattern(radius: f32, spacing: f32) -> Vec<Vec3> {
    let mut out = Vec::new();
    let row = spacing * 3f32.sqrt() * 0.5;
    let rows = (radius / row).floor() as i32;
    for j in -rows..=rows {
        let y = j as f32 * row;
        let shift = if j.rem_euclid(2) == 1 {
            0.5 * spacing
        } else {
            0.0
        };
        let cols = ((radius + spacing) / spacing).ceil() as i32;
        for i in -cols..=cols {
            let x = i as f32 * spacing + shift;
            if x * x + y * y <= radius * radius + 1e-9 {
                out.push(Vec3::new(x, y, 0.0));
            }
        }
    }
    if out.is_empty() {
        out.push(Vec3::ZERO);
    }
    out
}

/// Running state of one emitter.
#[derive(Debug, Clone, Default)]
pub struct EmitterState {
    /// The emitter.
    pub emitter: NozzleEmitter,
    pattern: Vec<Vec3>,
    pattern_for: (f32, f32),
    travelled: f32,
    credit: f32,
    /// Particles emitted so far.
    pub emitted: u64,
    /// True if the budget stopped it during the last step.
    pub budget_limited: bool,
}

impl EmitterState {
    /// State for an emitter.
    pub fn new(emitter: NozzleEmitter) -> Self {
        Self {
            emitter,
            ..Default::default()
        }
    }

    /// Advances by `dt` and pushes new particles through `spawn(position, velocity)`;
    /// `room` is how many more particles the budget allows. Returns how many were spawned.
    pub fn emit(
        &mut self,
        dt: f32,
        spacing: f32,
        room: usize,
        mut spawn: impl FnMut(Vec3, Vec3),
    ) -> usize {
        let e = self.emitter;
        self.budget_limited = false;
        if !e.enabled || dt <= 0.0 {
            return 0;
        }
        if self.pattern_for != (e.radius, spacing) {
            self.pattern = disc_pattern(e.radius, spacing);
            self.pattern_for = (e.radius, spacing);
        }
        let dir = e.direction.normalize();
        let rotation = Quat::from_rotation_arc(Vec3::Z, dir);
        let velocity = dir * e.speed;
        let layer = self.pattern.len() as f32;
        self.credit += e.rate.unwrap_or(f32::INFINITY).min(1.0e9) * dt;
        // never bank more than one full layer's worth
        self.credit = self.credit.min(2.0 * layer);
        self.travelled += e.speed * dt;
        let mut spawned = 0;
        while self.travelled >= spacing {
            self.travelled -= spacing;
            if e.rate.is_some() && self.credit < layer {
                continue;
            }
            self.credit -= layer;
            let ahead = dir * self.travelled;
            for p in &self.pattern {
                if spawned >= room {
                    self.budget_limited = true;
                    break;
                }
                spawn(e.position + rotation * *p + ahead, velocity);
                spawned += 1;
            }
        }
        if e.rate.is_none() {
            self.credit = 0.0;
        }
        self.emitted += spawned as u64;
        spawned
    }
}

/// A box filled with fluid on a cubic lattice of spacing 2r.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    /// Lower corner of the region (m).
    pub min: Vec3,
    /// Upper corner (m).
    pub max: Vec3,
    /// Initial velocity (m/s).
    #[serde(default)]
    pub velocity: Vec3,
}

impl FluidBlock {
    /// Lattice points: particle centres r inside the region's faces, spacing 2r.
    pub fn lattice(&self, particle_radius: f32) -> Vec<Vec3> {
        let d = 2.0 * particle_radius;
        let counts = ((self.max - self.min) / d)
            .floor()
            .max(Vec3::ZERO)
            .as_uvec3();
        lattice(
            self.min + Vec3::splat(particle_radius),
            counts.to_array(),
            d,
        )
    }

    /// Number of lattice points, without building them.
    pub fn count(&self, particle_radius: f32) -> u64 {
        let d = 2.0 * particle_radius;
        let c = ((self.max - self.min) / d).floor().max(Vec3::ZERO);
        if !c.is_finite() {
            return u64::MAX;
        }
        (c.x as u64)
            .saturating_mul(c.y as u64)
            .saturating_mul(c.z as u64)
    }
}

/// Points first + (i, j, k)·spacing for counts along each axis.
pub fn lattice(first: Vec3, counts: [u32; 3], spacing: f32) -> Vec<Vec3> {
    let mut out = Vec::with_capacity((counts[0] * counts[1] * counts[2]) as usize);
    for i in 0..counts[0] {
        for j in 0..counts[1] {
            for k in 0..counts[2] {
                out.push(first + Vec3::new(i as f32, j as f32, k as f32) * spacing);
            }
        }
    }
    out
}

/// A region that removes every fluid particle entering it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KillVolume {
    /// The region.
    pub region: Aabb,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_stream_emits_at_rest_density_rate() {
        let spacing = 0.02;
        let e = NozzleEmitter {
            position: Vec3::ZERO,
            direction: Vec3::X,
            radius: 0.05,
            speed: 2.0,
            rate: None,
            enabled: true,
        };
        let mut s = EmitterState::new(e);
        let mut pts = Vec::new();
        let dt = 0.001;
        for _ in 0..1000 {
            s.emit(dt, spacing, usize::MAX, |p, v| {
                assert_eq!(v, Vec3::X * 2.0);
                pts.push(p);
            });
        }
        // volume flux: particles · spacing³ ≈ π R² · v · t (hex discs hold 2/√3 more per area)
        let expected = e.full_rate(spacing);
        let got = pts.len() as f32;
        assert!(
            (got - expected).abs() < 0.02 * expected,
            "{got} vs {expected}"
        );
        let disc = disc_pattern(0.2, spacing).len() as f32;
        let ideal = std::f32::consts::PI * 0.2 * 0.2 / (spacing * spacing * 3f32.sqrt() / 2.0);
        assert!((disc - ideal).abs() < 0.15 * ideal, "{disc} vs {ideal}");
        // all particles lie within the nozzle's radius around its axis
        assert!(
            pts.iter()
                .all(|p| (p.y * p.y + p.z * p.z).sqrt() <= 0.05 + 1e-5)
        );
    }

    #[test]
    fn rate_thins_the_stream_and_budget_stops_it() {
        let e = NozzleEmitter {
            rate: Some(500.0),
            ..Default::default()
        };
        let mut s = EmitterState::new(e);
        let mut n = 0;
        for _ in 0..2000 {
            n += s.emit(0.001, 0.02, usize::MAX, |_, _| {});
        }
        assert!((n as f32 - 1000.0).abs() < 60.0, "{n}");
        let mut s = EmitterState::new(NozzleEmitter::default());
        let mut n = 0;
        for _ in 0..2000 {
            let room = 300 - n;
            n += s.emit(0.001, 0.02, room, |_, _| {});
        }
        assert_eq!(n, 300);
        assert!(s.budget_limited);
    }
}
