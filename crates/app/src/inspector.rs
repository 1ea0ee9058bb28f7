//! The egui inspector (Tab) and the help overlay (H).
//!
//! The inspector edits a draft of [`SphSettings`]; a draft that does not validate is not
//! applied, and the reason is shown in red until it is fixed. The particle radius is kept
//! aside and applied by the next reset (R), which rebuilds the fluid at the new resolution.

use crate::accuracy_panel::{self, AccuracyLog, MeasuredPresets};
use crate::controls::{Action, KEYMAP, POINTER_HELP, UiState};
use crate::effects_panel::{self, EffectsDraft, EffectsPanel};
use crate::history::StepHistory;
use crate::scenes::{ActiveScene, PendingRadius, SceneKind, SpoutEmitter};
use bevy::diagnostic::{DiagnosticsStore, FrameTimeDiagnosticsPlugin};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use bevy_sph::core::settings::SolverSettings;
use bevy_sph::prelude::*;
use bevy_sph::{KernelKind, TimeStepMode, ViscosityModel};

/// The inspector's draft and the reason it was refused, if it was.
#[derive(Resource, Debug, Default, Clone)]
pub struct InspectorDraft {
    /// The settings being edited; `None` until the first frame copies the applied ones.
    pub settings: Option<SphSettings>,
    /// Why the draft is not applied.
    pub refused: Option<String>,
}

/// Shows the inspector and the help.
pub struct InspectorPlugin;

impl Plugin for InspectorPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<InspectorDraft>()
            .init_resource::<EffectsDraft>()
            .add_systems(EguiPrimaryContextPass, (inspector, help_overlay, hint));
    }
}

/// Applies an edited draft: valid settings replace the applied ones (the radius is kept aside
/// for the next reset); invalid ones are refused with the reason.
pub fn apply_draft(
    draft: &SphSettings,
    applied: &SphSettings,
    gravity: Vec3,
) -> Result<(SphSettings, Option<f32>), String> {
    draft.validate(gravity).map_err(|e| e.to_string())?;
    let mut next = draft.clone();
    let pending =
        (draft.particle_radius != applied.particle_radius).then_some(draft.particle_radius);
    next.particle_radius = applied.particle_radius;
    Ok((next, pending))
}

fn solver_name(s: SolverKind) -> &'static str {
    match s {
        SolverKind::Muller2003 => "Müller 2003 (the report's)",
        SolverKind::Wcsph => "WCSPH (Tait)",
        SolverKind::Dfsph => "DFSPH",
    }
}

#[allow(clippy::too_many_arguments)]
fn inspector(
    mut contexts: EguiContexts,
    ui_state: Res<UiState>,
    mut draft: ResMut<InspectorDraft>,
    mut settings: ResMut<SphSettings>,
    mut gravity: ResMut<SphGravity>,
    mut pending_radius: ResMut<PendingRadius>,
    mut clock: ResMut<Time<Sph>>,
    (mut render, mut fluid_views): (ResMut<SphRenderSettings>, Query<&mut FluidRender>),
    mut emitters: Query<&mut FluidEmitter, With<SpoutEmitter>>,
    fluid: Res<FluidParticles>,
    history: Res<StepHistory>,
    scene: Res<ActiveScene>,
    diagnostics: Res<DiagnosticsStore>,
    real: Res<Time<Real>>,
    (mut actions, mut effects): (MessageWriter<Action>, EffectsPanel),
    (presets, accuracy): (Res<MeasuredPresets>, Res<AccuracyLog>),
) -> Result {
    if !ui_state.inspector {
        return Ok(());
    }
    let ctx = contexts.ctx_mut()?;
    // a scene load replaces the settings: edit those from then on
    if draft.settings.is_none() || scene.is_changed() {
        draft.settings = Some(settings.clone());
        draft.refused = None;
    }
    let mut d = draft.settings.clone().unwrap_or_else(|| settings.clone());
    let before = d.clone();
    // a declared bulk viscosity replaces the settings' (which then does nothing)
    let viscosity_declared = effects.effects.declares_bulk_viscosity();

    egui::Window::new("bevy_sph inspector")
        .anchor(egui::Align2::RIGHT_TOP, [-8.0, 8.0])
        .default_width(310.0)
        // as tall as the window allows, scrolling beyond it
        .default_height(ctx.content_rect().height() - 16.0)
        .resizable(false)
        .vscroll(true)
        .show(ctx, |ui| {
            // --- scene and stepping
            ui.horizontal(|ui| {
                for (kind, label) in [(SceneKind::Teapot, "1 teapot"), (SceneKind::Box, "2 box")] {
                    if ui.selectable_label(scene.kind == kind, label).clicked() {
                        actions.write(Action::Scene(kind));
                    }
                }
                if ui.button("R reset").clicked() {
                    actions.write(Action::Reset);
                }
            });
            ui.horizontal(|ui| {
                let label = if clock.is_paused() {
                    "▶ run (Space)"
                } else {
                    "⏸ pause (Space)"
                };
                if ui.button(label).clicked() {
                    clock.toggle_pause();
                }
                if ui
                    .add_enabled(clock.is_paused(), egui::Button::new("step (N)"))
                    .clicked()
                {
                    clock.step_once();
                }
            });

            // --- live figures
            ui.separator();
            live_figures(ui, &fluid, &history, &diagnostics, &real);

            // --- accuracy against cost: measured presets, live tally (accuracy_panel.rs)
            accuracy_panel::show(ui, &mut d, fluid.world().settings(), &presets, &accuracy);

            // --- solver
            egui::CollapsingHeader::new("Solver")
                .default_open(true)
                .show(ui, |ui| {
                    egui::ComboBox::from_label("backend")
                        .selected_text(d.backend.name())
                        .show_ui(ui, |ui| {
                            for b in bevy_sph::Backend::ALL {
                                ui.selectable_value(&mut d.backend, b, b.name());
                            }
                        })
                        .response
                        .on_hover_text(
                            "auto: the GPU on a hardware adapter when every part of the scene \
                             runs there; gpu: the GPU whenever it can (else the CPU, saying why)",
                        );
                    let mut kind = d.solver_kind();
                    egui::ComboBox::from_label("pressure solver")
                        .selected_text(solver_name(kind))
                        .show_ui(ui, |ui| {
                            for s in SolverKind::ALL {
                                ui.selectable_value(&mut kind, s, solver_name(s));
                            }
                        });
                    d.set_solver_kind(kind);
                    egui::ComboBox::from_label("kernel")
                        .selected_text(format!("{:?}", d.kernel))
                        .show_ui(ui, |ui| {
                            for k in [
                                KernelKind::CubicSpline,
                                KernelKind::WendlandC2,
                                KernelKind::Muller2003,
                            ] {
                                ui.selectable_value(&mut d.kernel, k, format!("{k:?}"));
                            }
                        });
                    match &mut d.solver {
                        SolverSettings::Muller2003 {
                            gas_constant,
                            negative_pressure,
                        } => {
                            number(ui, "gas constant k (Pa)", gas_constant, 10.0, -1e7..=1e7);
                            ui.checkbox(
                                negative_pressure,
                                "negative pressures (the report's p = k(ρ−ρ0))",
                            );
                        }
                        SolverSettings::Wcsph {
                            stiffness,
                            exponent,
                        } => {
                            number(ui, "stiffness B (Pa)", stiffness, 1000.0, -1e9..=1e9);
                            number(ui, "exponent γ", exponent, 0.1, -100.0..=100.0);
                        }
                        SolverSettings::Dfsph {
                            max_density_error_pct,
                            min_iterations,
                            max_iterations,
                            divergence_solve,
                            max_divergence_error_pct,
                            max_divergence_iterations,
                            warm_start,
                        } => {
                            number(
                                ui,
                                "density tolerance (%)",
                                max_density_error_pct,
                                0.001,
                                -10.0..=100.0,
                            );
                            int(ui, "min iterations", min_iterations, 0..=1000);
                            int(ui, "max iterations", max_iterations, 0..=10_000);
                            ui.checkbox(divergence_solve, "divergence solve");
                            if *divergence_solve {
                                number(
                                    ui,
                                    "divergence tolerance (%)",
                                    max_divergence_error_pct,
                                    0.01,
                                    -10.0..=100.0,
                                );
                                int(
                                    ui,
                                    "max divergence iterations",
                                    max_divergence_iterations,
                                    0..=10_000,
                                );
                            }
                            ui.checkbox(warm_start, "warm start");
                        }
                    }
                });

            // --- opt-in effects (effects_panel.rs)
            effects_panel::show(ui, &mut effects, &fluid, scene.is_changed());

            egui::CollapsingHeader::new("Fluid").show(ui, |ui| {
                ui.add_enabled_ui(!viscosity_declared, |ui| {
                    egui::ComboBox::from_label("viscosity")
                        .selected_text(format!("{:?}", d.viscosity))
                        .show_ui(ui, |ui| {
                            for v in [
                                ViscosityModel::None,
                                ViscosityModel::Standard,
                                ViscosityModel::MullerLaplacian,
                            ] {
                                ui.selectable_value(&mut d.viscosity, v, format!("{v:?}"));
                            }
                        });
                    number(
                        ui,
                        "kinematic viscosity ν (m²/s)",
                        &mut d.kinematic_viscosity,
                        1e-4,
                        -1.0..=10.0,
                    );
                });
                if viscosity_declared {
                    ui.label("viscosity: set by the Effects list (this one is not used)");
                }
                number(
                    ui,
                    "rest density ρ0 (kg/m³)",
                    &mut d.rest_density,
                    1.0,
                    -1e5..=1e5,
                );
                number(
                    ui,
                    "particle radius (m)",
                    &mut d.particle_radius,
                    1e-4,
                    -1.0..=1.0,
                );
                if let Some(r) = pending_radius.0 {
                    ui.colored_label(
                        egui::Color32::from_rgb(230, 180, 60),
                        format!("radius {r} m applies on reset (R)"),
                    );
                }
                let mut budget = d.max_particles as f64;
                number_f64(ui, "particle budget", &mut budget, 100.0, 0.0..=1e9);
                d.max_particles = budget.max(0.0) as usize;
            });

            egui::CollapsingHeader::new("Time step").show(ui, |ui| {
                let mut cfl_mode = matches!(d.time_step, TimeStepMode::Cfl { .. });
                ui.horizontal(|ui| {
                    if ui
                        .radio_value(&mut cfl_mode, true, "CFL-adaptive")
                        .changed()
                        || ui.radio_value(&mut cfl_mode, false, "fixed").changed()
                    {
                        d.time_step = if cfl_mode {
                            TimeStepMode::default()
                        } else {
                            TimeStepMode::Fixed { dt: 1.0e-3 }
                        };
                    }
                });
                match &mut d.time_step {
                    TimeStepMode::Cfl {
                        cfl,
                        dt_min,
                        dt_max,
                    } => {
                        number(ui, "Courant number", cfl, 0.01, -10.0..=10.0);
                        number(ui, "dt min (s)", dt_min, 1e-5, -1.0..=1.0);
                        number(ui, "dt max (s)", dt_max, 1e-4, -1.0..=1.0);
                    }
                    TimeStepMode::Fixed { dt } => number(ui, "dt (s)", dt, 1e-4, -1.0..=1.0),
                }
                int(
                    ui,
                    "max substeps per frame",
                    &mut d.max_substeps,
                    0..=100_000,
                );
                // the separation-speed guard (sph::guards): off is f32::INFINITY
                let mut guarded = d.max_separation_speed.is_finite();
                if ui
                    .checkbox(&mut guarded, "limit separation speed")
                    .on_hover_text(
                        "the pressure solve may not make a particle faster than this \
                         (like a physics engine's depenetration velocity)",
                    )
                    .changed()
                {
                    d.max_separation_speed = if guarded {
                        bevy_sph::core::guards::DEFAULT_MAX_SEPARATION_SPEED
                    } else {
                        f32::INFINITY
                    };
                }
                if guarded {
                    number(
                        ui,
                        "max separation speed (m/s)",
                        &mut d.max_separation_speed,
                        0.1,
                        -100.0..=1000.0,
                    );
                }
            });

            egui::CollapsingHeader::new("Emitter").show(ui, |ui| {
                let mut any = false;
                for mut e in &mut emitters {
                    any = true;
                    ui.checkbox(&mut e.enabled, "pouring (O)");
                    let mut limited = e.rate.is_some();
                    ui.checkbox(&mut limited, "limit the rate");
                    if limited {
                        let mut rate = e.rate.unwrap_or(500.0);
                        number(ui, "rate (particles/s)", &mut rate, 10.0, 1.0..=1e6);
                        e.rate = Some(rate);
                    } else {
                        e.rate = None;
                    }
                    number(ui, "speed (m/s)", &mut e.speed, 0.01, 0.01..=20.0);
                    number(ui, "opening radius (m)", &mut e.radius, 1e-4, 1e-4..=1.0);
                }
                if !any {
                    ui.label("no emitter in this scene");
                }
            });

            egui::CollapsingHeader::new("Gravity").show(ui, |ui| {
                let mut g = gravity.0;
                ui.horizontal(|ui| {
                    ui.label("g (m/s²)");
                    for (i, axis) in ["x", "y", "z"].into_iter().enumerate() {
                        ui.add(
                            egui::DragValue::new(&mut g[i])
                                .speed(0.1)
                                .range(-100.0..=100.0)
                                .prefix(axis),
                        );
                    }
                });
                ui.label(format!("|g| = {:.2} m/s²   ([ and ] turn it)", g.length()));
                if ui.button("point down (−9.81 y)").clicked() {
                    g = Vec3::new(0.0, -9.81, 0.0);
                }
                if g != gravity.0 {
                    match d.validate(g) {
                        Ok(()) => gravity.0 = g,
                        Err(e) => draft.refused = Some(e.to_string()),
                    }
                }
            });

            egui::CollapsingHeader::new("Rendering").show(ui, |ui| {
                ui.checkbox(&mut render.visible, "draw the water");
                for mut view in &mut fluid_views {
                    fluid_render_ui(ui, &mut view);
                }
                ui.label("particles mode:");
                ui.horizontal(|ui| {
                    ui.label("colour by");
                    for m in [
                        ParticleColorMode::Speed,
                        ParticleColorMode::Density,
                        ParticleColorMode::Pressure,
                    ] {
                        ui.selectable_value(&mut render.color_mode, m, format!("{m:?}"));
                    }
                });
                number(
                    ui,
                    "drawn radius (× r)",
                    &mut render.radius_scale,
                    0.01,
                    0.1..=4.0,
                );
            });

            if let Some(reason) = &draft.refused {
                ui.separator();
                ui.colored_label(
                    egui::Color32::from_rgb(235, 80, 70),
                    format!("refused: {reason}"),
                );
                ui.label("(the previous values stay in force)");
            } else if let Some(e) = fluid.settings_error() {
                ui.separator();
                ui.colored_label(
                    egui::Color32::from_rgb(235, 80, 70),
                    format!("refused by the engine: {e}"),
                );
            }
        });

    if d != before {
        match apply_draft(&d, &settings, gravity.0) {
            Ok((next, pending)) => {
                if next != *settings {
                    *settings = next;
                }
                pending_radius.0 = pending;
                draft.refused = None;
            }
            Err(reason) => draft.refused = Some(reason),
        }
    }
    draft.settings = Some(d);
    Ok(())
}

/// The mode of a [`FluidRender`] camera and its surface settings (edited in place only when
/// something changes, so that change detection sees real edits).
fn fluid_render_ui(ui: &mut egui::Ui, view: &mut Mut<FluidRender>) {
    let mut f = (**view).clone();
    ui.horizontal(|ui| {
        ui.label("draw as (V)");
        for m in [FluidRenderMode::Surface, FluidRenderMode::Particles] {
            ui.selectable_value(&mut f.mode, m, m.name());
        }
    });
    if f.mode == FluidRenderMode::Surface {
        let s = &mut f.surface;
        number(
            ui,
            "smoothing radius (× r)",
            &mut s.smoothing_radius,
            0.05,
            0.0..=12.0,
        );
        int(
            ui,
            "smoothing iterations",
            &mut s.smoothing_iterations,
            0..=16,
        );
        number(
            ui,
            "depth range (× r)",
            &mut s.depth_range,
            0.05,
            0.1..=12.0,
        );
        number(
            ui,
            "splat radius (× r)",
            &mut s.radius_scale,
            0.01,
            0.5..=3.0,
        );
        ui.horizontal(|ui| {
            let c = s.absorption_color.to_srgba();
            let mut rgb = [c.red, c.green, c.blue];
            if ui.color_edit_button_rgb(&mut rgb).changed() {
                s.absorption_color = Color::srgb(rgb[0], rgb[1], rgb[2]);
            }
            ui.label("absorption colour");
        });
        number(
            ui,
            "thickness scale (1/m)",
            &mut s.thickness_scale,
            0.5,
            0.0..=400.0,
        );
        number(ui, "refraction", &mut s.refraction, 0.001, 0.0..=0.1);
    }
    if f != **view {
        **view = f;
    }
}

/// A drag value for `value` with `label` beside it.
pub(crate) fn number(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut f32,
    speed: f64,
    range: std::ops::RangeInclusive<f32>,
) {
    ui.horizontal(|ui| {
        ui.add(
            egui::DragValue::new(value)
                .speed(speed)
                .range(range)
                .max_decimals(6),
        );
        ui.label(label);
    });
}

fn number_f64(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut f64,
    speed: f64,
    range: std::ops::RangeInclusive<f64>,
) {
    ui.horizontal(|ui| {
        ui.add(
            egui::DragValue::new(value)
                .speed(speed)
                .range(range)
                .max_decimals(0),
        );
        ui.label(label);
    });
}

fn int(ui: &mut egui::Ui, label: &str, value: &mut u32, range: std::ops::RangeInclusive<u32>) {
    ui.horizontal(|ui| {
        ui.add(egui::DragValue::new(value).speed(1.0).range(range));
        ui.label(label);
    });
}

fn live_figures(
    ui: &mut egui::Ui,
    fluid: &FluidParticles,
    history: &StepHistory,
    diagnostics: &DiagnosticsStore,
    real: &Time<Real>,
) {
    let f = fluid.last_frame();
    let fps = diagnostics
        .get(&FrameTimeDiagnosticsPlugin::FPS)
        .and_then(|d| d.smoothed())
        .unwrap_or(0.0);
    let rtf = history.real_time_factor(real.elapsed_secs_f64(), 1.0);
    let cost = history.cost_per_simulated_second();
    egui::Grid::new("figures").num_columns(2).show(ui, |ui| {
        let budget = fluid.world().settings().max_particles;
        ui.label("particles");
        ui.label(format!(
            "{} / {budget}  (+{} boundary, {} near the water)",
            fluid.len(),
            fluid.world().boundaries.particle_count(),
            f.boundary_active
        ))
        .on_hover_text(
            "boundary particles the neighbour search read in the last fixed step: those in \
             grid cells next to fluid; the others cost nothing per step",
        );
        ui.end_row();
        ui.label("substeps / frame");
        ui.label(format!(
            "{}  (dt {:.2}–{:.2} ms)",
            f.substeps,
            f.dt_min * 1e3,
            f.dt_max * 1e3
        ));
        ui.end_row();
        ui.label("ms per step");
        ui.label(format!("{:.2}", f.times.total_ms()));
        ui.end_row();
        let b = &fluid.backend().choice;
        ui.label("backend");
        ui.label(format!(
            "{}{}",
            b.backend,
            b.adapter
                .as_deref()
                .map_or(String::new(), |a| format!(" on {a}"))
        ))
        .on_hover_text(format!(
            "asked for {}: {}",
            fluid.backend().requested,
            b.reason
        ));
        ui.end_row();
        ui.label("");
        ui.label(match fluid.backend_error() {
            Some(e) => egui::RichText::new(e).color(egui::Color32::LIGHT_RED),
            None => egui::RichText::new(&b.reason).weak(),
        });
        ui.end_row();
        ui.label("density error");
        ui.label(format!(
            "{:.3} % mean, {:.2} % max",
            f.last.density_error_avg * 100.0,
            f.last.density_error_max * 100.0
        ));
        ui.end_row();
        ui.label("real-time factor");
        ui.label(rtf.map_or("–".into(), |r| format!("{r:.2}")));
        ui.end_row();
        ui.label("cost");
        ui.label(cost.map_or("–".into(), |c| format!("{c:.2} s per simulated s")));
        ui.end_row();
        ui.label("FPS");
        ui.label(format!("{fps:.1}"));
        ui.end_row();
        // what the step guards did this frame, the ones that acted
        let guards: Vec<String> = [
            (
                f.viscosity_limited > 0,
                format!("{} viscosity-limited", f.viscosity_limited),
            ),
            (f.cfl_clamped > 0, format!("{} CFL-clamped", f.cfl_clamped)),
            (
                f.dropped > 0.0,
                format!("{:.1} ms dropped", f.dropped * 1e3),
            ),
            (
                f.pressure_clamped > 0,
                format!("{} separation clamps", f.pressure_clamped),
            ),
            (
                f.solver_capped > 0,
                format!("{} solves at the cap", f.solver_capped),
            ),
        ]
        .into_iter()
        .filter_map(|(acted, what)| acted.then_some(what))
        .collect();
        if !guards.is_empty() {
            ui.label("step guards");
            ui.label(guards.join(", "));
            ui.end_row();
        }
        if f.too_soft > 0 {
            ui.label("too soft");
            ui.colored_label(
                egui::Color32::from_rgb(230, 180, 60),
                format!(
                    "{} of {} substeps: the water outran a tenth of the speed of sound; \
                     raise the stiffness or use DFSPH",
                    f.too_soft, f.substeps
                ),
            );
            ui.end_row();
        }
    });
    let ms: Vec<[f64; 2]> = history
        .samples
        .iter()
        .enumerate()
        .map(|(i, s)| [i as f64, s.step_ms])
        .collect();
    let err: Vec<[f64; 2]> = history
        .samples
        .iter()
        .enumerate()
        .map(|(i, s)| [i as f64, s.density_error_pct as f64 * 100.0])
        .collect();
    egui_plot::Plot::new("history")
        .height(90.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_y(0.0)
        .legend(egui_plot::Legend::default())
        .show(ui, |p| {
            p.line(egui_plot::Line::new(
                "ms per step",
                egui_plot::PlotPoints::from(ms),
            ));
            p.line(egui_plot::Line::new(
                "density error (0.01 %)",
                egui_plot::PlotPoints::from(err),
            ));
        });
}

fn help_overlay(mut contexts: EguiContexts, mut ui_state: ResMut<UiState>) -> Result {
    if !ui_state.help {
        return Ok(());
    }
    let ctx = contexts.ctx_mut()?;
    let mut open = true;
    egui::Window::new("Keys")
        .anchor(egui::Align2::LEFT_TOP, [8.0, 8.0])
        .collapsible(false)
        .resizable(false)
        .open(&mut open)
        .show(ctx, |ui| {
            egui::Grid::new("keys")
                .num_columns(2)
                .striped(true)
                .show(ui, |ui| {
                    for (k, what) in POINTER_HELP {
                        ui.strong(*k);
                        ui.label(*what);
                        ui.end_row();
                    }
                    for b in KEYMAP {
                        ui.strong(b.label);
                        ui.label(b.help);
                        ui.end_row();
                    }
                });
        });
    if !open {
        ui_state.help = false;
    }
    Ok(())
}

fn hint(
    mut contexts: EguiContexts,
    clock: Res<Time<Sph>>,
    scene: Res<ActiveScene>,
    fluid: Res<FluidParticles>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    egui::Area::new(egui::Id::new("hint"))
        .anchor(egui::Align2::LEFT_BOTTOM, [10.0, -10.0])
        .show(ctx, |ui| {
            ui.set_min_width(520.0);
            ui.label(
                egui::RichText::new(format!(
                    "{} · {} · {} particles · H: keys · Tab: inspector",
                    scene.kind.name(),
                    if clock.is_paused() {
                        "paused (Space)"
                    } else {
                        "running"
                    },
                    fluid.len()
                ))
                .color(egui::Color32::from_gray(230))
                .background_color(egui::Color32::from_black_alpha(140)),
            );
        });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_valid_draft_is_applied_and_the_radius_waits_for_a_reset() {
        let applied = SphSettings::default();
        let mut d = applied.clone();
        d.kinematic_viscosity = 0.002;
        d.particle_radius = applied.particle_radius * 2.0;
        let (next, pending) = apply_draft(&d, &applied, Vec3::NEG_Y * 9.81).unwrap();
        assert_eq!(next.kinematic_viscosity, 0.002);
        assert_eq!(next.particle_radius, applied.particle_radius);
        assert_eq!(pending, Some(d.particle_radius));
    }

    #[test]
    fn invalid_drafts_are_refused_with_the_field_named() {
        let applied = SphSettings::default();
        for (edit, field) in [
            (
                (|s: &mut SphSettings| s.kinematic_viscosity = -1.0) as fn(&mut SphSettings),
                "kinematic_viscosity",
            ),
            (|s| s.rest_density = 0.0, "rest_density"),
            (|s| s.particle_radius = -0.01, "particle_radius"),
            (
                |s| s.solver = SolverSettings::dfsph(-0.1),
                "max_density_error",
            ),
            (
                |s| {
                    s.time_step = TimeStepMode::Cfl {
                        cfl: 0.4,
                        dt_min: 0.01,
                        dt_max: 0.001,
                    }
                },
                "dt_m",
            ),
        ] {
            let mut d = applied.clone();
            edit(&mut d);
            let reason = apply_draft(&d, &applied, Vec3::NEG_Y * 9.81).unwrap_err();
            assert!(reason.contains(field), "{field}: {reason}");
        }
    }
}
