//! Times `EnvMapSampler::new` on a 4096×2048 procedural HDR map, and the throughput of
//! `EnvMapSampler::sample`, `EnvMapSampler::pdf` and `folded_hammersley`, on the CPU.
//!
//! Run with `cargo run --release --example sampling_bench`. Each figure is the median of several
//! repetitions, timed with `std::time::Instant`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use crepuscular::sampling::{Distribution2D, EnvMapSampler, folded_hammersley};
use glam::{Vec2, Vec3};

const WIDTH: usize = 4096;
const HEIGHT: usize = 2048;
const BUILD_REPETITIONS: usize = 7;
const SAMPLE_REPETITIONS: usize = 7;
const SAMPLES: usize = 1 << 22;

/// A sky: blue gradient brightening towards the horizon, dim ground, and a sun of angular
/// radius 2° and luminance ~10⁴ at θ = 0.9, φ = 1.3.
fn sky_map(w: usize, h: usize) -> Vec<f32> {
    let sun = Vec3::new(
        0.9f32.sin() * 1.3f32.cos(),
        0.9f32.sin() * 1.3f32.sin(),
        0.9f32.cos(),
    );
    let cos_sun_radius = 2.0f32.to_radians().cos();
    let mut rgb = Vec::with_capacity(3 * w * h);
    for y in 0..h {
        let theta = std::f32::consts::PI * (y as f32 + 0.5) / h as f32;
        for x in 0..w {
            let phi = std::f32::consts::TAU * (x as f32 + 0.5) / w as f32;
            let d = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            let texel = if d.dot(sun) > cos_sun_radius {
                [2.0e4, 1.0e4, 5.0e3]
            } else if d.z > 0.0 {
                let horizon = 1.0 - d.z;
                [
                    0.2 + 0.8 * horizon,
                    0.4 + 0.7 * horizon,
                    1.0 + 0.3 * horizon,
                ]
            } else {
                [0.05, 0.04, 0.03]
            };
            rgb.extend_from_slice(&texel);
        }
    }
    rgb
}

/// xorshift64*: the random numbers for the throughput runs, generated before timing.
fn random_points(n: usize, mut state: u64) -> Vec<Vec2> {
    let mut next = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        ((state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32) * (1.0 / 16_777_216.0)
    };
    (0..n).map(|_| Vec2::new(next(), next())).collect()
}

fn median(mut times: Vec<Duration>) -> Duration {
    times.sort();
    times[times.len() / 2]
}

fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|line| line.starts_with("model name"))
                .and_then(|line| line.split(':').nth(1))
                .map(|name| name.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".to_owned())
}

fn main() {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "CPU: {} ({threads} hardware threads; the benchmark is single-threaded)",
        cpu_name()
    );
    println!(
        "map: {WIDTH}×{HEIGHT} RGB f32 procedural sky with a 2° sun ({:.1} MiB)",
        (3 * WIDTH * HEIGHT * 4) as f64 / (1 << 20) as f64
    );
    let rgb = sky_map(WIDTH, HEIGHT);

    let mut build_times = Vec::new();
    let mut sampler = None;
    for _ in 0..BUILD_REPETITIONS {
        let start = Instant::now();
        let built = EnvMapSampler::new(black_box(&rgb), WIDTH, HEIGHT).expect("valid map");
        build_times.push(start.elapsed());
        sampler = Some(black_box(built));
    }
    let sampler = sampler.expect("at least one repetition");
    let build = median(build_times.clone());
    println!(
        "EnvMapSampler::new: median {:.1} ms over {BUILD_REPETITIONS} runs (min {:.1} ms, max {:.1} ms)",
        build.as_secs_f64() * 1e3,
        build_times.iter().min().unwrap().as_secs_f64() * 1e3,
        build_times.iter().max().unwrap().as_secs_f64() * 1e3,
    );

    let points = random_points(SAMPLES, 0x9E37_79B9_7F4A_7C15);
    let mut directions = Vec::with_capacity(SAMPLES);
    let mut sample_times = Vec::new();
    for _ in 0..SAMPLE_REPETITIONS {
        directions.clear();
        let start = Instant::now();
        let mut density_sum = 0.0f32;
        for &u in &points {
            let (dir, density) = sampler.sample(black_box(u));
            density_sum += density;
            directions.push(dir);
        }
        sample_times.push(start.elapsed());
        black_box(density_sum);
    }
    let sample = median(sample_times);
    println!(
        "EnvMapSampler::sample: median {:.1} ms for {SAMPLES} samples over {SAMPLE_REPETITIONS} runs = {:.2} M samples/s ({:.0} ns/sample)",
        sample.as_secs_f64() * 1e3,
        SAMPLES as f64 / sample.as_secs_f64() / 1e6,
        sample.as_secs_f64() / SAMPLES as f64 * 1e9,
    );

    // The texel search alone: a Distribution2D over the same weights, Y·sin θ.
    let weights: Vec<f32> = rgb
        .chunks_exact(3)
        .enumerate()
        .map(|(i, t)| {
            let theta = std::f32::consts::PI * ((i / WIDTH) as f32 + 0.5) / HEIGHT as f32;
            (0.2126 * t[0] + 0.7152 * t[1] + 0.0722 * t[2]) * theta.sin()
        })
        .collect();
    let distribution = Distribution2D::new(&weights, WIDTH, HEIGHT).expect("valid weights");
    let mut search_times = Vec::new();
    for _ in 0..SAMPLE_REPETITIONS {
        let start = Instant::now();
        let mut sum = Vec2::ZERO;
        for &u in &points {
            let (p, density) = distribution.sample(black_box(u));
            sum += p * density;
        }
        search_times.push(start.elapsed());
        black_box(sum);
    }
    let search = median(search_times);
    println!(
        "Distribution2D::sample (same weights, the two binary searches alone): median {:.2} M samples/s ({:.0} ns/sample)",
        SAMPLES as f64 / search.as_secs_f64() / 1e6,
        search.as_secs_f64() / SAMPLES as f64 * 1e9,
    );

    let mut pdf_times = Vec::new();
    for _ in 0..SAMPLE_REPETITIONS {
        let start = Instant::now();
        let mut density_sum = 0.0f32;
        for &dir in &directions {
            density_sum += sampler.pdf(black_box(dir));
        }
        pdf_times.push(start.elapsed());
        black_box(density_sum);
    }
    let pdf = median(pdf_times);
    println!(
        "EnvMapSampler::pdf: median {:.2} M evaluations/s ({:.0} ns each)",
        SAMPLES as f64 / pdf.as_secs_f64() / 1e6,
        pdf.as_secs_f64() / SAMPLES as f64 * 1e9,
    );

    let mut hammersley_times = Vec::new();
    for _ in 0..SAMPLE_REPETITIONS {
        let start = Instant::now();
        let mut sum = Vec2::ZERO;
        for i in 0..SAMPLES as u32 {
            sum += folded_hammersley(black_box(i), SAMPLES as u32);
        }
        hammersley_times.push(start.elapsed());
        black_box(sum);
    }
    let hammersley = median(hammersley_times);
    println!(
        "folded_hammersley: median {:.2} M points/s ({:.0} ns each)",
        SAMPLES as f64 / hammersley.as_secs_f64() / 1e6,
        hammersley.as_secs_f64() / SAMPLES as f64 * 1e9,
    );
}
