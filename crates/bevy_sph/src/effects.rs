//! Opt-in effects: [`SphEffects`], the list a scene declares (viscosity, XSPH, surface tension
//! and adhesion, vorticity confinement, boundary friction), as a `Reflect` resource.
//!
//! The core's [`EffectSpec`] is plain serde data (the core has no Bevy); [`SphEffect`] is its
//! mirror with the same variants and fields, and converts both ways. What is not declared
//! costs nothing: no pass over the particles, no buffer, no system.

use crate::fluid::FluidParticles;
use crate::settings::SphViscosity;
use bevy::prelude::*;
use sph::effects::{EffectKind, EffectSpec, validate_list};
use sph::settings::SettingsError;

/// One opt-in effect and its parameters: the `Reflect` mirror of the core's [`EffectSpec`]
/// (see there for the physics and the units). An effect whose coefficients are all zero is
/// declared but off, and runs nothing.
#[derive(Reflect, Debug, Clone, Copy, PartialEq)]
pub enum SphEffect {
    /// Explicit viscosity, the standard SPH form or the report's Müller 2003 Laplacian; its
    /// step is bounded by 0.1 (2r)²/ν.
    Viscosity {
        /// `Standard` or `MullerLaplacian` (`None` is refused: remove the effect instead).
        model: SphViscosity,
        /// Kinematic viscosity ν (m²/s).
        kinematic_viscosity: f32,
    },
    /// Implicit viscosity (Weiler et al. 2018): no step bound, a conjugate-gradient solve.
    ImplicitViscosity {
        /// Kinematic viscosity ν (m²/s).
        kinematic_viscosity: f32,
        /// Viscosity against boundary particles (m²/s): sticky walls.
        boundary_viscosity: f32,
        /// Relative residual at which the solve stops.
        tolerance: f32,
        /// Most iterations per step.
        max_iterations: u32,
    },
    /// XSPH velocity smoothing (Monaghan 1989).
    Xsph {
        /// Smoothing factor in [0, 1].
        factor: f32,
    },
    /// Surface tension and adhesion to boundary particles (Akinci et al. 2013).
    SurfaceTension {
        /// Surface tension σ (N/m; water 0.0728).
        surface_tension: f32,
        /// Adhesion to the boundaries, as a surface tension (N/m); 0 for none.
        adhesion: f32,
    },
    /// Vorticity confinement (Fedkiw et al. 2001).
    VorticityConfinement {
        /// Strength ε (m/s).
        strength: f32,
    },
    /// Friction against boundary particles (Akinci et al. 2012); bounded like explicit
    /// viscosity.
    BoundaryFriction {
        /// Kinematic viscosity against the walls ν_b (m²/s).
        kinematic_viscosity: f32,
    },
}

impl SphEffect {
    /// Which effect this is.
    pub fn kind(&self) -> EffectKind {
        self.to_core().kind()
    }

    /// The effect of `kind` at water-like strength ([`EffectSpec::typical`]): what an
    /// inspector offers when the effect is added.
    pub fn typical(kind: EffectKind) -> Self {
        EffectSpec::typical(kind).into()
    }

    /// True unless every coefficient is zero.
    pub fn is_active(&self) -> bool {
        self.to_core().is_active()
    }

    /// Checks the parameters; the error names the field under `field` (e.g.
    /// `effects[1].factor`).
    pub fn validate(&self, field: &str) -> Result<(), SettingsError> {
        self.to_core().validate(field)
    }

    /// The core's spec.
    pub fn to_core(&self) -> EffectSpec {
        match *self {
            SphEffect::Viscosity {
                model,
                kinematic_viscosity,
            } => EffectSpec::Viscosity {
                model: model.into(),
                kinematic_viscosity,
            },
            SphEffect::ImplicitViscosity {
                kinematic_viscosity,
                boundary_viscosity,
                tolerance,
                max_iterations,
            } => EffectSpec::ImplicitViscosity {
                kinematic_viscosity,
                boundary_viscosity,
                tolerance,
                max_iterations,
            },
            SphEffect::Xsph { factor } => EffectSpec::Xsph { factor },
            SphEffect::SurfaceTension {
                surface_tension,
                adhesion,
            } => EffectSpec::SurfaceTension {
                surface_tension,
                adhesion,
            },
            SphEffect::VorticityConfinement { strength } => {
                EffectSpec::VorticityConfinement { strength }
            }
            SphEffect::BoundaryFriction {
                kinematic_viscosity,
            } => EffectSpec::BoundaryFriction {
                kinematic_viscosity,
            },
        }
    }
}

impl From<EffectSpec> for SphEffect {
    fn from(spec: EffectSpec) -> Self {
        match spec {
            EffectSpec::Viscosity {
                model,
                kinematic_viscosity,
            } => SphEffect::Viscosity {
                model: model.into(),
                kinematic_viscosity,
            },
            EffectSpec::ImplicitViscosity {
                kinematic_viscosity,
                boundary_viscosity,
                tolerance,
                max_iterations,
            } => SphEffect::ImplicitViscosity {
                kinematic_viscosity,
                boundary_viscosity,
                tolerance,
                max_iterations,
            },
            EffectSpec::Xsph { factor } => SphEffect::Xsph { factor },
            EffectSpec::SurfaceTension {
                surface_tension,
                adhesion,
            } => SphEffect::SurfaceTension {
                surface_tension,
                adhesion,
            },
            EffectSpec::VorticityConfinement { strength } => {
                SphEffect::VorticityConfinement { strength }
            }
            EffectSpec::BoundaryFriction {
                kinematic_viscosity,
            } => SphEffect::BoundaryFriction {
                kinematic_viscosity,
            },
        }
    }
}

impl From<SphEffect> for EffectSpec {
    fn from(effect: SphEffect) -> Self {
        effect.to_core()
    }
}

/// The effects the fluid runs, in order, at most one of each kind (and at most one bulk
/// viscosity: `Viscosity` or `ImplicitViscosity`).
///
/// Changes apply at the next fixed step (in [`SphSystems::SyncColliders`]). A list that does
/// not validate is refused as a whole: the effects in force stay, a warning is logged and the
/// reason stays in [`FluidParticles::effects_error`] until the list is fixed. A declared bulk
/// viscosity replaces the [`SphSettings`](crate::SphSettings) viscosity, which is then unused.
///
/// [`SphSystems::SyncColliders`]: crate::SphSystems::SyncColliders
#[derive(Resource, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Resource)]
pub struct SphEffects(pub Vec<SphEffect>);

impl SphEffects {
    /// A list of effects.
    pub fn new(effects: impl IntoIterator<Item = SphEffect>) -> Self {
        Self(effects.into_iter().collect())
    }

    /// The effect of this kind, if declared.
    pub fn get(&self, kind: EffectKind) -> Option<&SphEffect> {
        self.0.iter().find(|e| e.kind() == kind)
    }

    /// The effect of this kind, mutable, if declared.
    pub fn get_mut(&mut self, kind: EffectKind) -> Option<&mut SphEffect> {
        self.0.iter_mut().find(|e| e.kind() == kind)
    }

    /// True if an effect of this kind is declared.
    pub fn contains(&self, kind: EffectKind) -> bool {
        self.get(kind).is_some()
    }

    /// Declares `effect`, replacing the one of the same kind if there is one (in its place).
    pub fn set(&mut self, effect: SphEffect) {
        match self.get_mut(effect.kind()) {
            Some(e) => *e = effect,
            None => self.0.push(effect),
        }
    }

    /// Removes the effect of this kind; returns it if it was declared.
    pub fn remove(&mut self, kind: EffectKind) -> Option<SphEffect> {
        let k = self.0.iter().position(|e| e.kind() == kind)?;
        Some(self.0.remove(k))
    }

    /// True if a bulk viscosity (`Viscosity` or `ImplicitViscosity`) is declared: the
    /// settings' viscosity is then not used.
    pub fn declares_bulk_viscosity(&self) -> bool {
        self.0.iter().any(|e| e.kind().is_bulk_viscosity())
    }

    /// Checks the whole list as the core will; errors name `effects[i]` or a field under it.
    pub fn validate(&self) -> Result<(), SettingsError> {
        validate_list(&self.to_core(), "effects")
    }

    /// The core's specs.
    pub fn to_core(&self) -> Vec<EffectSpec> {
        self.0.iter().map(SphEffect::to_core).collect()
    }

    /// The plugin's view of a core list.
    pub fn from_core(specs: &[EffectSpec]) -> Self {
        Self(specs.iter().copied().map(SphEffect::from).collect())
    }

    /// True if the core's list is this one (no allocation).
    pub fn matches(&self, specs: &[EffectSpec]) -> bool {
        self.0.len() == specs.len() && self.0.iter().zip(specs).all(|(a, b)| a.to_core() == *b)
    }
}

/// Applies a changed [`SphEffects`] (or one that a new fluid resource does not have yet);
/// refused lists keep the effects in force.
pub(crate) fn apply_effects(effects: Res<SphEffects>, mut fluid: ResMut<FluidParticles>) {
    let in_force = effects.matches(fluid.world().effects());
    if !effects.is_changed() && (in_force || fluid.effects_error().is_some()) {
        return;
    }
    if in_force {
        if fluid.effects_error().is_some() {
            fluid.set_effects_error(None);
        }
        return;
    }
    match fluid.world_mut().set_effects(effects.to_core()) {
        Ok(()) => fluid.set_effects_error(None),
        Err(e) => {
            let message = e.to_string();
            if fluid.effects_error() != Some(message.as_str()) {
                warn!("bevy_sph: effects refused: {message}");
            }
            fluid.set_effects_error(Some(message));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effects_round_trip_through_the_core() {
        for kind in EffectKind::ALL {
            let spec = EffectSpec::typical(kind);
            let mirror = SphEffect::from(spec);
            assert_eq!(mirror.kind(), kind);
            assert_eq!(mirror.to_core(), spec);
            assert_eq!(SphEffect::typical(kind), mirror);
        }
        let all =
            SphEffects::new([EffectKind::Xsph, EffectKind::SurfaceTension].map(SphEffect::typical));
        assert!(all.matches(&all.to_core()));
        assert_eq!(SphEffects::from_core(&all.to_core()), all);
        assert!(!all.matches(&all.to_core()[..1]));
    }

    #[test]
    fn set_replaces_the_same_kind_and_bad_lists_name_the_field() {
        let mut e = SphEffects::default();
        e.set(SphEffect::Xsph { factor: 0.1 });
        e.set(SphEffect::typical(EffectKind::Viscosity));
        e.set(SphEffect::Xsph { factor: 0.2 });
        assert_eq!(e.0.len(), 2);
        assert_eq!(e.0[0], SphEffect::Xsph { factor: 0.2 }, "replaced in place");
        assert!(e.declares_bulk_viscosity());
        e.validate().unwrap();
        e.set(SphEffect::Xsph { factor: 2.0 });
        assert_eq!(e.validate().unwrap_err().field, "effects[0].factor");
        e.0.push(SphEffect::typical(EffectKind::ImplicitViscosity));
        e.set(SphEffect::Xsph { factor: 0.0 });
        assert_eq!(
            e.validate().unwrap_err().field,
            "effects[2]",
            "two bulk viscosities"
        );
        assert!(e.remove(EffectKind::ImplicitViscosity).is_some());
        assert!(e.remove(EffectKind::ImplicitViscosity).is_none());
        let none = SphEffect::Viscosity {
            model: SphViscosity::None,
            kinematic_viscosity: 0.01,
        };
        assert_eq!(none.validate("v").unwrap_err().field, "v.model");
    }
}
