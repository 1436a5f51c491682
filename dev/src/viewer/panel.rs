//! The viewer panel's settings: one slider or choice per setting of the scene's pass, each
//! change a [`Control`].

use super::{Control, Filter, FogMethod, LightTextureChoice, ViewerState};
use crate::scene_file::{PAPER_SCENES, SceneFile};
use crepuscular::env::{EnvMethod, ShWindow};
use crepuscular::volumetric::Scale;
use crepuscular::volumetric::ShadowFilter;

/// The panel's settings: one slider or choice per setting of the scene's pass.
pub(super) fn settings_ui(ui: &mut egui::Ui, state: &ViewerState, controls: &mut Vec<Control>) {
    ui.heading(format!(
        "{} ({}×{})",
        state.scene.name(),
        state.size.0,
        state.size.1
    ));
    let current = PAPER_SCENES.iter().position(|n| *n == state.scene.name());
    let mut picked = current;
    egui::ComboBox::from_label("scene")
        .selected_text(picked.map_or("(file)", |k| PAPER_SCENES[k]))
        .show_ui(ui, |ui| {
            for (k, name) in PAPER_SCENES.iter().enumerate() {
                ui.selectable_value(&mut picked, Some(k), *name);
            }
        });
    if let Some(k) = picked.filter(|_| picked != current) {
        controls.push(Control::PaperScene(k));
    }
    let current = PAPER_SCENES.iter().position(|n| *n == state.scene.name());
    let mut picked = current;
    egui::ComboBox::from_label("scene")
        .selected_text(picked.map_or("(file)", |k| PAPER_SCENES[k]))
        .show_ui(ui, |ui| {
            for (k, name) in PAPER_SCENES.iter().enumerate() {
                ui.selectable_value(&mut picked, Some(k), *name);
            }
        });
    if let Some(k) = picked.filter(|_| picked != current) {
        controls.push(Control::PaperScene(k));
    }
    match &state.scene {
        SceneFile::Fog { .. } => {
            let mut m = state.fog_method;
            egui::ComboBox::from_label("method")
                .selected_text(format!("{m:?}"))
                .show_ui(ui, |ui| {
                    for c in FogMethod::ALL {
                        ui.selectable_value(&mut m, c, format!("{c:?}"));
                    }
                });
            push_if(controls, m != state.fog_method, Control::FogMethod(m));
            let mut steps = state.steps;
            ui.add(egui::Slider::new(&mut steps, 1..=600).text("steps"));
            push_if(controls, steps != state.steps, Control::Steps(steps));
            let mut scale = state.scale;
            ui.horizontal(|ui| {
                ui.label("scale");
                for (s, name) in [
                    (Scale::Full, "full"),
                    (Scale::Half, "half"),
                    (Scale::Quarter, "quarter"),
                ] {
                    ui.radio_value(&mut scale, s, name);
                }
            });
            push_if(controls, scale != state.scale, Control::Scale(scale));
            let mut beta = state.beta;
            ui.add(
                egui::Slider::new(&mut beta, 0.0..=1.0)
                    .logarithmic(true)
                    .text("β"),
            );
            push_if(controls, beta != state.beta, Control::Beta(beta));
            let mut filter = state.filter;
            ui.horizontal(|ui| {
                ui.label("filter");
                ui.radio_value(&mut filter, Filter::DepthThreshold, "depth threshold");
                ui.radio_value(&mut filter, Filter::Bilateral, "bilateral");
            });
            push_if(controls, filter != state.filter, Control::Filter(filter));
            let shadow = state.options.fog.shadow_filter;
            let mut vsm = matches!(shadow, ShadowFilter::Vsm { .. });
            ui.horizontal(|ui| {
                ui.label("shadow");
                ui.radio_value(&mut vsm, false, "PCF");
                ui.radio_value(&mut vsm, true, "variance (VSM)");
            });
            if vsm != matches!(shadow, ShadowFilter::Vsm { .. }) {
                let picked = if vsm {
                    ShadowFilter::Vsm {
                        bleed_reduction: 0.2,
                    }
                } else {
                    ShadowFilter::Pcf
                };
                controls.push(Control::ShadowFilter(picked));
            }
            ui.add_enabled_ui(state.has_spotlight(), |ui| {
                let mut t = state.light_texture;
                egui::ComboBox::from_label("light texture")
                    .selected_text(format!("{t:?}"))
                    .show_ui(ui, |ui| {
                        for c in LightTextureChoice::ALL {
                            ui.selectable_value(&mut t, c, format!("{c:?}"));
                        }
                    });
                push_if(controls, t != state.light_texture, Control::LightTexture(t));
            });
            ui.label("right-drag the view: move the light");
        }
        SceneFile::Env { .. } => {
            let o = &state.options;
            let mut m = o.env_method;
            egui::ComboBox::from_label("method")
                .selected_text(format!("{m:?}"))
                .show_ui(ui, |ui| {
                    for c in [
                        EnvMethod::SunAndSky,
                        EnvMethod::ShVisibility,
                        EnvMethod::BruteForce,
                    ] {
                        ui.selectable_value(&mut m, c, format!("{c:?}"));
                    }
                });
            push_if(controls, m != o.env_method, Control::EnvMethod(m));
            let c = &o.env_config;
            let mut n = c.directions;
            ui.add(egui::Slider::new(&mut n, 1..=256).text("N (directions)"));
            push_if(controls, n != c.directions, Control::Directions(n));
            let mut bands = c.bands;
            ui.add(egui::Slider::new(&mut bands, 2..=6).text("bands"));
            push_if(controls, bands != c.bands, Control::Bands(bands));
            let mut w = c.window;
            ui.horizontal(|ui| {
                ui.label("window");
                for (v, name) in [
                    (ShWindow::None, "none"),
                    (ShWindow::Hanning, "Hanning"),
                    (ShWindow::Lanczos, "Lanczos"),
                ] {
                    ui.radio_value(&mut w, v, name);
                }
            });
            push_if(controls, w != c.window, Control::Window(w));
            let mut g = c.glossy_samples;
            ui.add(egui::Slider::new(&mut g, 1..=64).text("glossy samples"));
            push_if(controls, g != c.glossy_samples, Control::GlossySamples(g));
        }
    }
    ui.label("W A S D Q E: fly; left-drag the view: look");
}

fn push_if(controls: &mut Vec<Control>, changed: bool, c: Control) {
    if changed {
        controls.push(c);
    }
}
