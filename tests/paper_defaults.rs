//! Issue 11: the fog examples' own defaults (`FogSettings::paper`, what `fog_sphere`,
//! `fog_sculpture`, `fog_spotlights` and `paper_scenes` render with, and what their scene files'
//! `"render"` blocks record) are within 2% relative RMSE of the exact reference
//! (`reference::render_inscatter` / `render_spot_inscatter`: exact visibility, adaptive
//! quadrature) at the examples' 512², with no NaN or Inf. This is the measurement the
//! examples' docs quote; the exact references take seconds here, the renders a few more.

use crepuscular::gpu::GpuContext;
use crepuscular_dev::fog::FogSettings;
use crepuscular_dev::scene_file::{RenderOptions, paper_scene, reference_error, render};

const SIZE: (u32, u32) = (512, 512);

#[test]
fn the_fog_examples_defaults_are_within_2_percent_of_the_exact_reference() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let mut failed = Vec::new();
    for name in ["sphere", "sculpture", "spotlights"] {
        let scene = paper_scene(name, SIZE).unwrap();
        let options = RenderOptions {
            fog: FogSettings::paper(name),
            ..Default::default()
        };
        let rendered = render(&ctx, &scene, &options).expect("render");
        assert!(
            rendered.measured.iter().all(|v| v.is_finite()),
            "{name}: NaN or Inf"
        );
        let e = reference_error(&scene, &rendered, &options, &|_| {}).expect("reference");
        println!(
            "{name:10} {:?} at {:?}: relative RMSE {:.4} against the exact reference",
            options.fog.method, options.fog.scale, e.rel_rmse
        );
        if e.rel_rmse.is_nan() || e.rel_rmse > 0.02 {
            failed.push(format!("{name}: {:.4}", e.rel_rmse));
        }
    }
    assert!(failed.is_empty(), "over 2%: {failed:?}");
}
