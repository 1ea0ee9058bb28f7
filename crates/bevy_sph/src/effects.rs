//! Opt-in effects: [`SphEffects`], the list a scene declares (viscosity, XSPH, surface tension
//! and adhesion, vorticity confinement, boundary friction), as a `Reflect` resource.
//!
//! The list holds the core's own [`EffectSpec`]s (reflectable through the core's
//! `bevy_reflect` feature): the same type as a scene file's `effects`. A game that declares
//! nothing gets [`SphEffects::game_water`]. What is not declared costs nothing: no pass over
//! the particles, no buffer, no system.

use crate::fluid::FluidParticles;
use bevy::prelude::*;
use sph::effects::{EffectKind, EffectSpec, validate_list};
use sph::error::ValidationError;

/// The effects the fluid runs, in order, at most one of each kind (and at most one bulk
/// viscosity: `Viscosity` or `ImplicitViscosity`).
///
/// Changes apply at the next fixed step (in [`SphSystems::SyncColliders`]). A list that does
/// not validate is refused as a whole: the effects in force stay, a warning is logged and the
/// reason stays in [`FluidParticles::effects_error`] until the list is fixed. A declared bulk
/// viscosity replaces the [`SphSettings`](crate::SphSettings) viscosity, which is then unused.
///
/// [`SphSystems::SyncColliders`]: crate::SphSystems::SyncColliders
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource)]
pub struct SphEffects(pub Vec<EffectSpec>);

impl Default for SphEffects {
    /// Water at game scale ([`SphEffects::game_water`]): what a game that declares nothing gets.
    fn default() -> Self {
        Self::game_water()
    }
}

impl SphEffects {
    /// The core's [`EffectSpec::GAME_WATER`]: explicit viscosity ν = 10⁻³ m²/s, surface tension
    /// 0.0728 N/m with adhesion 0.5, wall friction 10⁻³ m²/s. Water that holds together, pools
    /// and wets surfaces; it costs about a quarter more per step than pressure and gravity alone
    /// (`docs/effects.md`).
    pub fn game_water() -> Self {
        Self::new(EffectSpec::GAME_WATER)
    }

    /// No effects: pressure and gravity only (plus the settings' own viscosity).
    pub fn none() -> Self {
        Self(Vec::new())
    }

    /// A list of effects.
    pub fn new(effects: impl IntoIterator<Item = EffectSpec>) -> Self {
        Self(effects.into_iter().collect())
    }

    /// The effect of this kind, if declared.
    pub fn get(&self, kind: EffectKind) -> Option<&EffectSpec> {
        self.0.iter().find(|e| e.kind() == kind)
    }

    /// The effect of this kind, mutable, if declared.
    pub fn get_mut(&mut self, kind: EffectKind) -> Option<&mut EffectSpec> {
        self.0.iter_mut().find(|e| e.kind() == kind)
    }

    /// True if an effect of this kind is declared.
    pub fn contains(&self, kind: EffectKind) -> bool {
        self.get(kind).is_some()
    }

    /// Declares `effect`, replacing the one of the same kind if there is one (in its place).
    pub fn set(&mut self, effect: EffectSpec) {
        match self.get_mut(effect.kind()) {
            Some(e) => *e = effect,
            None => self.0.push(effect),
        }
    }

    /// Removes the effect of this kind; returns it if it was declared.
    pub fn remove(&mut self, kind: EffectKind) -> Option<EffectSpec> {
        let k = self.0.iter().position(|e| e.kind() == kind)?;
        Some(self.0.remove(k))
    }

    /// True if a bulk viscosity (`Viscosity` or `ImplicitViscosity`) is declared: the
    /// settings' viscosity is then not used.
    pub fn declares_bulk_viscosity(&self) -> bool {
        self.0.iter().any(|e| e.kind().is_bulk_viscosity())
    }

    /// Checks the whole list as the core will; errors name `effects[i]` or a field under it.
    pub fn validate(&self) -> Result<(), ValidationError> {
        validate_list(&self.0, "effects")
    }

    /// The specs, for the core.
    pub fn to_core(&self) -> Vec<EffectSpec> {
        self.0.clone()
    }

    /// A core list as a resource.
    pub fn from_core(specs: &[EffectSpec]) -> Self {
        Self(specs.to_vec())
    }

    /// True if the core's list is this one.
    pub fn matches(&self, specs: &[EffectSpec]) -> bool {
        self.0 == specs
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
            if fluid.effects_error() != Some(&e) {
                warn!("bevy_sph: effects refused: {e}");
            }
            fluid.set_effects_error(Some(e));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effects_round_trip_through_the_core() {
        let all = SphEffects::new(
            [EffectKind::Xsph, EffectKind::SurfaceTension].map(EffectSpec::typical),
        );
        assert!(all.matches(&all.to_core()));
        assert_eq!(SphEffects::from_core(&all.to_core()), all);
        assert!(!all.matches(&all.to_core()[..1]));
    }

    #[test]
    fn set_replaces_the_same_kind_and_bad_lists_name_the_field() {
        assert_eq!(SphEffects::default().to_core(), EffectSpec::GAME_WATER);
        let mut e = SphEffects::none();
        e.set(EffectSpec::Xsph { factor: 0.1 });
        e.set(EffectSpec::typical(EffectKind::Viscosity));
        e.set(EffectSpec::Xsph { factor: 0.2 });
        assert_eq!(e.0.len(), 2);
        assert_eq!(
            e.0[0],
            EffectSpec::Xsph { factor: 0.2 },
            "replaced in place"
        );
        assert!(e.declares_bulk_viscosity());
        e.validate().unwrap();
        e.set(EffectSpec::Xsph { factor: 2.0 });
        assert_eq!(e.validate().unwrap_err().path, "effects[0].factor");
        e.0.push(EffectSpec::typical(EffectKind::ImplicitViscosity));
        e.set(EffectSpec::Xsph { factor: 0.0 });
        assert_eq!(
            e.validate().unwrap_err().path,
            "effects[2]",
            "two bulk viscosities"
        );
        assert!(e.remove(EffectKind::ImplicitViscosity).is_some());
        assert!(e.remove(EffectKind::ImplicitViscosity).is_none());
        let none = EffectSpec::Viscosity {
            model: sph::settings::ViscosityModel::None,
            kinematic_viscosity: 0.01,
        };
        assert_eq!(none.validate("v").unwrap_err().path, "v.model");
    }
}
