//! How a scene declares effects: [`EffectSpec`], plain serde data with validation that names
//! the bad field.

use super::EffectKind;
use crate::error::ValidationError;
use crate::settings::{ViscosityModel, check};
use serde::{Deserialize, Serialize};

fn default_tolerance() -> f32 {
    1.0e-3
}

fn default_max_iterations() -> u32 {
    100
}

/// One opt-in effect and its parameters, as a scene file declares it.
///
/// Effects that are not declared cost nothing: no pass over the particles, no buffer. A
/// declared effect whose coefficients are all zero is *off* and costs nothing either (an
/// inspector can switch an effect off by zeroing it).
///
/// In RON:
///
/// ```ron
/// effects: [
///     ImplicitViscosity(kinematic_viscosity: 0.5),
///     SurfaceTension(surface_tension: 0.0728, adhesion: 0.05),
///     Xsph(factor: 0.1),
///     VorticityConfinement(strength: 0.05),
///     BoundaryFriction(kinematic_viscosity: 0.01),
/// ]
/// ```
///
/// The fluid's bulk viscosity comes from at most one place: a `Viscosity` or
/// `ImplicitViscosity` effect in the list if there is one, otherwise
/// [`SimulationSettings::viscosity`](crate::settings::SimulationSettings::viscosity) and
/// `kinematic_viscosity` (which are shorthand for a `Viscosity` effect, kept so that older
/// scenes and the plugin's settings work unchanged).
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum EffectSpec {
    /// Explicit viscosity: the standard SPH form or the report's Müller 2003 Laplacian form
    /// (see [`super::viscosity`]). Its step is bounded by
    /// [`VISCOUS_NUMBER`](crate::world::VISCOUS_NUMBER) · (2r)² / ν.
    Viscosity {
        /// `Standard` or `MullerLaplacian` (`None` is refused: declare no effect instead).
        model: ViscosityModel,
        /// Kinematic viscosity ν (m²/s).
        kinematic_viscosity: f32,
    },
    /// Implicit viscosity (Weiler, Koschier, Brand & Bender 2018), solved by conjugate
    /// gradients: stable at any ν dt / (2r)², no step bound (see [`super::implicit_viscosity`]).
    ImplicitViscosity {
        /// Kinematic viscosity ν (m²/s).
        kinematic_viscosity: f32,
        /// Viscosity against boundary particles ν_b (m²/s): no-slip walls, solved in the same
        /// system. Default 0.
        #[serde(default)]
        boundary_viscosity: f32,
        /// Relative residual at which the solve stops. Default 10⁻³.
        #[serde(default = "default_tolerance")]
        tolerance: f32,
        /// Most iterations per step. Default 100.
        #[serde(default = "default_max_iterations")]
        max_iterations: u32,
    },
    /// XSPH velocity smoothing (Monaghan 1989): each particle's velocity moves the fraction
    /// `factor` towards its neighbours' kernel-weighted mean (see [`super::xsph`]).
    Xsph {
        /// Smoothing factor ε in [0, 1] (0.01–0.1 is usual).
        factor: f32,
    },
    /// Surface tension and adhesion (Akinci, Akinci & Teschner 2013): cohesion kernel,
    /// curvature term, adhesion to boundary particles (see [`super::surface_tension`]).
    SurfaceTension {
        /// Surface tension σ (N/m; water: 0.0728).
        surface_tension: f32,
        /// Adhesion to boundary particles, as the surface tension (N/m) whose coefficient it
        /// takes (0: none; the adhesion kernel is weak: about 30 N/m holds one layer of water
        /// under a ceiling at h = 2 cm). Default 0.
        #[serde(default)]
        adhesion: f32,
    },
    /// Vorticity confinement (Fedkiw, Stam & Jensen 2001, in SPH as Macklin & Müller 2013):
    /// gives back the rotation that numerical damping takes (see [`super::vorticity`]).
    VorticityConfinement {
        /// Strength ε (m/s): a_i = ε (N_i × ω_i).
        strength: f32,
    },
    /// Friction against boundary particles: viscosity between the fluid and the walls
    /// (Akinci et al. 2012), explicit, so bounded like explicit viscosity (see
    /// [`super::boundary_friction`]).
    BoundaryFriction {
        /// Kinematic viscosity against the boundary ν_b (m²/s).
        kinematic_viscosity: f32,
    },
}

/// The largest viscosity accepted (m²/s): far beyond honey (≈ 10⁻² m²/s) and pitch.
pub const MAX_KINEMATIC_VISCOSITY: f32 = 1.0e4;

fn non_negative(value: f32, field: &str, max: f32) -> Result<(), ValidationError> {
    check(
        value.is_finite() && (0.0..=max).contains(&value),
        field,
        format!("must be a finite number in [0, {max}] (got {value})"),
    )
}

impl EffectSpec {
    /// Water at game scale: what the Bevy plugin declares when a game declares nothing, so that
    /// poured water holds together, pools and wets what it touches instead of breaking into
    /// beads that slide away. Explicit viscosity ν = 10⁻³ m²/s (its step bound
    /// 0.1 (2r)²/ν is 2.5 ms at r = 2.5 mm and 58 ms at r = 12 mm, above the CFL step of a
    /// pour), water's surface tension σ = 0.0728 N/m with adhesion 0.5 (Akinci et al. 2013),
    /// and wall friction ν_b = ν (the same step bound). A scene trims it by declaring its own
    /// list; the measured cost is in `docs/effects.md` ("game water").
    pub const GAME_WATER: [EffectSpec; 3] = [
        EffectSpec::Viscosity {
            model: ViscosityModel::Standard,
            kinematic_viscosity: 1.0e-3,
        },
        EffectSpec::SurfaceTension {
            surface_tension: 0.0728,
            adhesion: 0.5,
        },
        EffectSpec::BoundaryFriction {
            kinematic_viscosity: 1.0e-3,
        },
    ];

    /// The effect of `kind` with parameters that make it run at water-like strength: what an
    /// inspector offers when the effect is added (ν = 10⁻² m²/s for the viscosities, XSPH
    /// 0.05, σ = 0.0728 N/m with adhesion 0.5, vorticity 0.05 m/s, wall friction 5·10⁻³ m²/s).
    pub fn typical(kind: EffectKind) -> Self {
        match kind {
            EffectKind::Viscosity => EffectSpec::Viscosity {
                model: ViscosityModel::MullerLaplacian,
                kinematic_viscosity: 0.01,
            },
            EffectKind::ImplicitViscosity => EffectSpec::ImplicitViscosity {
                kinematic_viscosity: 0.01,
                boundary_viscosity: 0.0,
                tolerance: default_tolerance(),
                max_iterations: default_max_iterations(),
            },
            EffectKind::Xsph => EffectSpec::Xsph { factor: 0.05 },
            EffectKind::SurfaceTension => EffectSpec::SurfaceTension {
                surface_tension: 0.0728,
                adhesion: 0.5,
            },
            EffectKind::VorticityConfinement => EffectSpec::VorticityConfinement { strength: 0.05 },
            EffectKind::BoundaryFriction => EffectSpec::BoundaryFriction {
                kinematic_viscosity: 0.005,
            },
        }
    }

    /// The same effect with every coefficient zero: declared but off, so it runs nothing
    /// ([`is_active`](Self::is_active) is false). The other parameters are kept.
    pub fn switched_off(self) -> Self {
        match self {
            EffectSpec::Viscosity { model, .. } => EffectSpec::Viscosity {
                model,
                kinematic_viscosity: 0.0,
            },
            EffectSpec::ImplicitViscosity {
                tolerance,
                max_iterations,
                ..
            } => EffectSpec::ImplicitViscosity {
                kinematic_viscosity: 0.0,
                boundary_viscosity: 0.0,
                tolerance,
                max_iterations,
            },
            EffectSpec::Xsph { .. } => EffectSpec::Xsph { factor: 0.0 },
            EffectSpec::SurfaceTension { .. } => EffectSpec::SurfaceTension {
                surface_tension: 0.0,
                adhesion: 0.0,
            },
            EffectSpec::VorticityConfinement { .. } => {
                EffectSpec::VorticityConfinement { strength: 0.0 }
            }
            EffectSpec::BoundaryFriction { .. } => EffectSpec::BoundaryFriction {
                kinematic_viscosity: 0.0,
            },
        }
    }

    /// Which effect this is.
    pub fn kind(&self) -> EffectKind {
        match self {
            EffectSpec::Viscosity { .. } => EffectKind::Viscosity,
            EffectSpec::ImplicitViscosity { .. } => EffectKind::ImplicitViscosity,
            EffectSpec::Xsph { .. } => EffectKind::Xsph,
            EffectSpec::SurfaceTension { .. } => EffectKind::SurfaceTension,
            EffectSpec::VorticityConfinement { .. } => EffectKind::VorticityConfinement,
            EffectSpec::BoundaryFriction { .. } => EffectKind::BoundaryFriction,
        }
    }

    /// True unless every coefficient is zero (an effect that is off runs nothing).
    pub fn is_active(&self) -> bool {
        match *self {
            EffectSpec::Viscosity {
                kinematic_viscosity,
                ..
            } => kinematic_viscosity > 0.0,
            EffectSpec::ImplicitViscosity {
                kinematic_viscosity,
                boundary_viscosity,
                ..
            } => kinematic_viscosity > 0.0 || boundary_viscosity > 0.0,
            EffectSpec::Xsph { factor } => factor > 0.0,
            EffectSpec::SurfaceTension {
                surface_tension,
                adhesion,
            } => surface_tension > 0.0 || adhesion > 0.0,
            EffectSpec::VorticityConfinement { strength } => strength > 0.0,
            EffectSpec::BoundaryFriction {
                kinematic_viscosity,
            } => kinematic_viscosity > 0.0,
        }
    }

    /// Checks the parameters; `field` is the path of this effect (e.g. `effects[2]`), and
    /// the error names the bad parameter under it (e.g. `effects[2].factor`).
    pub fn validate(&self, field: &str) -> Result<(), ValidationError> {
        let f = |name: &str| format!("{field}.{name}");
        match *self {
            EffectSpec::Viscosity {
                model,
                kinematic_viscosity,
            } => {
                check(
                    model != ViscosityModel::None,
                    &f("model"),
                    "must be Standard or MullerLaplacian (leave the effect out for none)",
                )?;
                non_negative(
                    kinematic_viscosity,
                    &f("kinematic_viscosity"),
                    MAX_KINEMATIC_VISCOSITY,
                )
            }
            EffectSpec::ImplicitViscosity {
                kinematic_viscosity,
                boundary_viscosity,
                tolerance,
                max_iterations,
            } => {
                non_negative(
                    kinematic_viscosity,
                    &f("kinematic_viscosity"),
                    MAX_KINEMATIC_VISCOSITY,
                )?;
                non_negative(
                    boundary_viscosity,
                    &f("boundary_viscosity"),
                    MAX_KINEMATIC_VISCOSITY,
                )?;
                check(
                    tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0,
                    &f("tolerance"),
                    format!("must be in (0, 1) (got {tolerance})"),
                )?;
                check(
                    (1..=10_000).contains(&max_iterations),
                    &f("max_iterations"),
                    format!("must be in [1, 10000] (got {max_iterations})"),
                )
            }
            EffectSpec::Xsph { factor } => non_negative(factor, &f("factor"), 1.0),
            EffectSpec::SurfaceTension {
                surface_tension,
                adhesion,
            } => {
                non_negative(surface_tension, &f("surface_tension"), 1.0e4)?;
                non_negative(adhesion, &f("adhesion"), 1.0e4)
            }
            EffectSpec::VorticityConfinement { strength } => {
                non_negative(strength, &f("strength"), 1.0e3)
            }
            EffectSpec::BoundaryFriction {
                kinematic_viscosity,
            } => non_negative(
                kinematic_viscosity,
                &f("kinematic_viscosity"),
                MAX_KINEMATIC_VISCOSITY,
            ),
        }
    }
}

/// Checks a whole list: every effect, no kind twice, at most one bulk viscosity. `prefix` is
/// the list's path (e.g. `effects`); errors name `effects[i]` or a field under it.
pub fn validate_list(effects: &[EffectSpec], prefix: &str) -> Result<(), ValidationError> {
    for (i, e) in effects.iter().enumerate() {
        let field = format!("{prefix}[{i}]");
        e.validate(&field)?;
        let kind = e.kind();
        if let Some(first) = effects[..i].iter().position(|o| o.kind() == kind) {
            return Err(ValidationError::new(
                field,
                format!("{} is already declared at {prefix}[{first}]", kind.name()),
            ));
        }
        if kind.is_bulk_viscosity()
            && let Some(first) = effects[..i]
                .iter()
                .position(|o| o.kind().is_bulk_viscosity())
        {
            return Err(ValidationError::new(
                field,
                format!(
                    "{} and {} (at {prefix}[{first}]) would both apply bulk viscosity: keep one",
                    kind.name(),
                    effects[first].kind().name()
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn scenes_declare_effects_in_ron_and_json_with_defaults() {
        let scene: Scene = ron::from_str(
            "(effects: [
                ImplicitViscosity(kinematic_viscosity: 0.5),
                SurfaceTension(surface_tension: 0.0728, adhesion: 0.05),
                Xsph(factor: 0.1),
                VorticityConfinement(strength: 0.05),
                BoundaryFriction(kinematic_viscosity: 0.01),
            ])",
        )
        .unwrap();
        assert_eq!(
            scene.effects[0],
            EffectSpec::ImplicitViscosity {
                kinematic_viscosity: 0.5,
                boundary_viscosity: 0.0,
                tolerance: 1.0e-3,
                max_iterations: 100,
            }
        );
        assert_eq!(scene.effects.len(), 5);
        scene.validate().unwrap();
        let world = scene.build().unwrap();
        assert_eq!(world.effects(), &scene.effects[..]);
        // a declared bulk viscosity replaces the settings' (Standard, ν = 0.01 by default)
        assert_eq!(world.base_viscosity(), None);
        let json: Scene =
            serde_json::from_str(r#"{"effects": [{"Viscosity": {"model": "MullerLaplacian", "kinematic_viscosity": 0.02}}]}"#)
                .unwrap();
        assert_eq!(json.effects[0].kind(), EffectKind::Viscosity);
        // no effects: the field may be left out, as in every scene written before it existed
        let old: Scene = ron::from_str("(name: \"old\")").unwrap();
        assert!(old.effects.is_empty());
        assert!(old.build().unwrap().base_viscosity().is_some());
    }

    #[test]
    fn game_water_is_a_valid_list_of_active_effects() {
        validate_list(&EffectSpec::GAME_WATER, "effects").unwrap();
        assert!(EffectSpec::GAME_WATER.iter().all(|e| e.is_active()));
    }

    #[test]
    fn typical_effects_are_valid_and_on_and_switched_off_ones_are_off() {
        for kind in EffectKind::ALL {
            let on = EffectSpec::typical(kind);
            assert_eq!(on.kind(), kind);
            on.validate("e").unwrap();
            assert!(on.is_active(), "{kind:?}");
            let off = on.switched_off();
            assert_eq!(off.kind(), kind);
            off.validate("e").unwrap();
            assert!(!off.is_active(), "{kind:?}");
        }
    }

    #[test]
    fn unknown_parameters_and_bad_values_are_refused_with_their_path() {
        let typo = ron::from_str::<Scene>("(effects: [Xsph(facter: 0.1)])").unwrap_err();
        assert!(typo.to_string().contains("facter"), "{typo}");
        let missing = ron::from_str::<Scene>("(effects: [Xsph()])").unwrap_err();
        assert!(missing.to_string().contains("factor"), "{missing}");
        let field = |effects: Vec<EffectSpec>| {
            Scene {
                effects,
                ..Default::default()
            }
            .validate()
            .unwrap_err()
            .path
        };
        assert_eq!(
            field(vec![
                EffectSpec::VorticityConfinement { strength: 0.1 },
                EffectSpec::Xsph { factor: 1.5 },
            ]),
            "effects[1].factor"
        );
        assert_eq!(
            field(vec![EffectSpec::Viscosity {
                model: ViscosityModel::None,
                kinematic_viscosity: 0.1,
            }]),
            "effects[0].model"
        );
        assert_eq!(
            field(vec![EffectSpec::SurfaceTension {
                surface_tension: f32::NAN,
                adhesion: 0.0,
            }]),
            "effects[0].surface_tension"
        );
        assert_eq!(
            field(vec![EffectSpec::ImplicitViscosity {
                kinematic_viscosity: 1.0,
                boundary_viscosity: 0.0,
                tolerance: 0.0,
                max_iterations: 10,
            }]),
            "effects[0].tolerance"
        );
        assert_eq!(
            field(vec![
                EffectSpec::Xsph { factor: 0.1 },
                EffectSpec::Xsph { factor: 0.2 },
            ]),
            "effects[1]"
        );
        assert_eq!(
            field(vec![
                EffectSpec::Viscosity {
                    model: ViscosityModel::Standard,
                    kinematic_viscosity: 0.1,
                },
                EffectSpec::ImplicitViscosity {
                    kinematic_viscosity: 1.0,
                    boundary_viscosity: 0.0,
                    tolerance: 1e-3,
                    max_iterations: 10,
                },
            ]),
            "effects[1]"
        );
    }
}
