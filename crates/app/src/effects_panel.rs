//! The inspector's Effects section: the opt-in effects the scene declares ([`SphEffects`]),
//! each with its parameters, its time per step and a remove button, and a list to add the
//! kinds not yet there.
//!
//! Edits go to a draft; a draft list that does not validate is not applied, and the reason is
//! shown in red until it is fixed (the effects in force stay), as for the settings.

use crate::inspector::number;
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy_egui::egui;
use bevy_sph::core::effects::EffectKind;
use bevy_sph::prelude::*;
use bevy_sph::{EffectSpec, ViscosityModel};

/// The Effects section's draft and the reason it was refused, if it was.
#[derive(Resource, Debug, Default, Clone)]
pub struct EffectsDraft {
    /// The list being edited; `None` until the first frame copies the declared one.
    pub effects: Option<SphEffects>,
    /// Why the draft is not applied.
    pub refused: Option<String>,
}

/// What the Effects section reads and writes.
#[derive(SystemParam)]
pub struct EffectsPanel<'w> {
    /// The declared effects.
    pub effects: ResMut<'w, SphEffects>,
    /// The draft.
    pub draft: ResMut<'w, EffectsDraft>,
}

/// Checks an edited list: `Ok` if it can replace the declared one, else the reason (naming the
/// field, e.g. `effects[1].adhesion`).
pub fn apply_effects_draft(draft: &SphEffects) -> Result<(), String> {
    draft.validate().map_err(|e| e.to_string())
}

/// The kinds the "add" list offers: those not declared, and no second bulk viscosity.
pub fn addable(effects: &SphEffects) -> Vec<EffectKind> {
    EffectKind::ALL
        .into_iter()
        .filter(|&k| !effects.contains(k))
        .filter(|&k| !(k.is_bulk_viscosity() && effects.declares_bulk_viscosity()))
        .collect()
}

fn label(kind: EffectKind) -> &'static str {
    match kind {
        EffectKind::Viscosity => "viscosity (explicit)",
        EffectKind::ImplicitViscosity => "viscosity (implicit)",
        EffectKind::Xsph => "XSPH smoothing",
        EffectKind::SurfaceTension => "surface tension + adhesion",
        EffectKind::VorticityConfinement => "vorticity confinement",
        EffectKind::BoundaryFriction => "wall friction",
    }
}

const RED: egui::Color32 = egui::Color32::from_rgb(235, 80, 70);

/// Draws the section. `reset` drops the draft (a scene was loaded).
pub fn show(ui: &mut egui::Ui, panel: &mut EffectsPanel, fluid: &FluidParticles, reset: bool) {
    let draft = &mut *panel.draft;
    // follow the declared list (a scene load, a reset, another system) unless a refused draft
    // is being fixed
    if reset || draft.effects.is_none() || (draft.refused.is_none() && panel.effects.is_changed()) {
        draft.effects = Some(panel.effects.clone());
        draft.refused = None;
    }
    let mut d = draft.effects.clone().unwrap_or_default();
    let before = d.clone();
    let times = &fluid.last_frame().times;

    egui::CollapsingHeader::new("Effects")
        .default_open(true)
        .show(ui, |ui| {
            if d.0.is_empty() {
                ui.label("none declared: pressure and gravity only");
            }
            let mut remove = None;
            for effect in &mut d.0 {
                let kind = effect.kind();
                ui.horizontal(|ui| {
                    ui.strong(label(kind));
                    let ms = times.effect(kind);
                    ui.label(if effect.is_active() {
                        format!("{ms:.2} ms/step")
                    } else {
                        "off (all zero)".into()
                    });
                    if ui.small_button("remove").clicked() {
                        remove = Some(kind);
                    }
                });
                ui.indent(kind.name(), |ui| parameters(ui, effect));
            }
            if let Some(kind) = remove {
                d.remove(kind);
            }
            let world = fluid.world();
            if let Some(v) = world.base_viscosity() {
                ui.label(format!(
                    "settings' viscosity ({:?}, ν = {}): {:.2} ms/step",
                    v.model,
                    v.kinematic_viscosity,
                    times.effect(EffectKind::Viscosity)
                ));
            }
            // a program's own forces (sph::effects::custom), timed like the built-in ones
            for (name, ms) in world.custom_forces() {
                ui.label(format!("custom force `{name}`: {ms:.2} ms/step"));
            }
            let kinds = addable(&d);
            if !kinds.is_empty() {
                egui::ComboBox::from_id_salt("add effect")
                    .selected_text("add an effect…")
                    .show_ui(ui, |ui| {
                        for kind in kinds {
                            if ui.selectable_label(false, label(kind)).clicked() {
                                d.set(EffectSpec::typical(kind));
                            }
                        }
                    });
            }
            let bytes = world.effect_memory_bytes();
            if bytes > 0 {
                ui.label(format!("effect buffers: {:.0} KB", bytes as f64 / 1024.0));
            }
            if let Some(reason) = &draft.refused {
                ui.colored_label(RED, format!("refused: {reason}"));
                ui.label("(the effects in force stay)");
            } else if let Some(e) = fluid.effects_error() {
                ui.colored_label(RED, format!("refused by the engine: {e}"));
            }
        });

    if d != before {
        match apply_effects_draft(&d) {
            Ok(()) => {
                if *panel.effects != d {
                    *panel.effects = d.clone();
                }
                draft.refused = None;
            }
            Err(reason) => draft.refused = Some(reason),
        }
    }
    draft.effects = Some(d);
}

fn parameters(ui: &mut egui::Ui, effect: &mut EffectSpec) {
    match effect {
        EffectSpec::Viscosity {
            model,
            kinematic_viscosity,
        } => {
            ui.horizontal(|ui| {
                for (m, name) in [
                    (ViscosityModel::Standard, "standard"),
                    (ViscosityModel::MullerLaplacian, "Müller 2003 Laplacian"),
                ] {
                    ui.selectable_value(model, m, name);
                }
            });
            number(ui, "ν (m²/s)", kinematic_viscosity, 1e-4, -1.0..=10.0);
        }
        EffectSpec::ImplicitViscosity {
            kinematic_viscosity,
            boundary_viscosity,
            tolerance,
            max_iterations,
        } => {
            number(ui, "ν (m²/s)", kinematic_viscosity, 1e-3, -1.0..=100.0);
            number(
                ui,
                "ν at the walls (m²/s)",
                boundary_viscosity,
                1e-3,
                -1.0..=100.0,
            );
            number(ui, "tolerance", tolerance, 1e-4, -1.0..=1.0);
            ui.horizontal(|ui| {
                ui.add(egui::DragValue::new(max_iterations).range(0..=100_000));
                ui.label("max iterations");
            });
        }
        EffectSpec::Xsph { factor } => number(ui, "factor", factor, 0.005, -1.0..=2.0),
        EffectSpec::SurfaceTension {
            surface_tension,
            adhesion,
        } => {
            number(ui, "σ (N/m)", surface_tension, 0.005, -1.0..=100.0);
            number(ui, "adhesion (N/m)", adhesion, 0.01, -1.0..=100.0);
        }
        EffectSpec::VorticityConfinement { strength } => {
            number(ui, "strength (m/s)", strength, 0.005, -1.0..=10.0);
        }
        EffectSpec::BoundaryFriction {
            kinematic_viscosity,
        } => number(
            ui,
            "ν at the walls (m²/s)",
            kinematic_viscosity,
            1e-4,
            -1.0..=10.0,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_parameter_is_refused_naming_the_field() {
        let mut d = SphEffects::new([
            EffectSpec::typical(EffectKind::Viscosity),
            EffectSpec::typical(EffectKind::SurfaceTension),
        ]);
        apply_effects_draft(&d).unwrap();
        d.set(EffectSpec::SurfaceTension {
            surface_tension: 0.07,
            adhesion: -1.0,
        });
        let reason = apply_effects_draft(&d).unwrap_err();
        assert!(reason.contains("effects[1].adhesion"), "{reason}");
    }

    #[test]
    fn the_add_list_offers_what_is_missing_and_no_second_bulk_viscosity() {
        let none = SphEffects::none();
        assert_eq!(addable(&none), EffectKind::ALL.to_vec());
        let some = SphEffects::new([
            EffectSpec::typical(EffectKind::Viscosity),
            EffectSpec::typical(EffectKind::Xsph),
        ]);
        let kinds = addable(&some);
        assert_eq!(
            kinds,
            vec![
                EffectKind::SurfaceTension,
                EffectKind::VorticityConfinement,
                EffectKind::BoundaryFriction
            ]
        );
        // whatever is added from the list validates
        for k in kinds {
            let mut e = some.clone();
            e.set(EffectSpec::typical(k));
            apply_effects_draft(&e).unwrap();
        }
    }
}
