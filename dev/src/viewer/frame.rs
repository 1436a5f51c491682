//! One view of the viewer: the state's scene rendered with its options (stages timed with GPU
//! timestamps), tone-mapped for the screen, the plan as text, and the rolling medians of the
//! stage times.

use super::ViewerState;
use crate::image_io::tone_map_srgb8;
use crate::metrics::median;
use crate::scene_file::{Rendered, render_timed};
use crepuscular::gpu::{GpuContext, GpuTimer, ScopeTiming};
use std::collections::VecDeque;

/// How many frames the rolling medians keep.
pub const MEDIAN_FRAMES: usize = 15;

/// A rendered view.
#[derive(Clone, Debug)]
pub struct ViewFrame {
    /// The render (linear), its plans and exposure.
    pub rendered: Rendered,
    /// The tone-mapped image, sRGB8 RGB, row 0 at the top (what the window shows).
    pub srgb: Vec<u8>,
    /// This frame's stage times, in order.
    pub scopes: Vec<ScopeTiming>,
    /// The state's revision it was rendered at.
    pub revision: u64,
}

/// Renders `state`'s view, timing its stages with `timer` when given.
pub fn render_view(
    ctx: &GpuContext,
    state: &ViewerState,
    timer: Option<&mut GpuTimer>,
) -> Result<ViewFrame, String> {
    let scene = state.frame_scene();
    let (rendered, scopes) = render_timed(ctx, &scene, &state.render_options(), timer)?;
    let srgb = tone_map_srgb8(&rendered.color, rendered.exposure);
    Ok(ViewFrame {
        rendered,
        srgb,
        scopes,
        revision: state.revision,
    })
}

/// The plan text the panel shows: each stage, whether it ran, was reused or left out, and why.
pub fn plan_text(frame: &ViewFrame) -> String {
    frame.rendered.plans.clone()
}

/// Rolling medians of each stage's GPU time over the last [`MEDIAN_FRAMES`] frames.
#[derive(Clone, Debug, Default)]
pub struct StageTimes {
    /// (stage, the last times), in the order the stages first appeared.
    history: Vec<(String, VecDeque<f64>)>,
}

impl StageTimes {
    /// Adds one frame's scopes. A stage's several scopes in one frame are summed: those of
    /// several lights, and those named after the stage and a face or direction
    /// (`shadow_map +x`, `shadow 12`: the first word is the stage).
    pub fn push(&mut self, scopes: &[ScopeTiming]) {
        let mut frame: Vec<(String, f64)> = Vec::new();
        for s in scopes.iter().filter(|s| s.ms.is_finite()) {
            let stage = s.name.split_whitespace().next().unwrap_or(&s.name);
            match frame.iter_mut().find(|(n, _)| n == stage) {
                Some((_, ms)) => *ms += s.ms,
                None => frame.push((stage.to_string(), s.ms)),
            }
        }
        for (name, ms) in frame {
            let i = match self.history.iter().position(|(n, _)| *n == name) {
                Some(i) => i,
                None => {
                    self.history.push((name, VecDeque::new()));
                    self.history.len() - 1
                }
            };
            let times = &mut self.history[i].1;
            times.push_back(ms);
            if times.len() > MEDIAN_FRAMES {
                times.pop_front();
            }
        }
    }

    /// (stage, median milliseconds, frames in the median).
    pub fn medians(&self) -> Vec<(String, f64, usize)> {
        self.history
            .iter()
            .map(|(n, t)| {
                let v: Vec<f64> = t.iter().copied().collect();
                (n.clone(), median(&v), v.len())
            })
            .collect()
    }

    /// Forgets every stage (after a change of scene or method, whose stages differ).
    pub fn clear(&mut self) {
        self.history.clear();
    }
}

/// FLIP between two sRGB8 RGB images of `size` (as `flip::compare` measures it): the mean and
/// the 99th percentile of the per-pixel error.
pub fn flip_mean_p99(reference: &[u8], test: &[u8], size: (u32, u32)) -> (f32, f32) {
    let error = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(size.0, size.1, reference),
        nv_flip::FlipImageRgb8::with_data(size.0, size.1, test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let mut pool = nv_flip::FlipPool::from_image(&error);
    (pool.mean(), pool.get_percentile(0.99, false))
}
