//! The material module (issue 13, "Materials"): an engine's own Lambert material, in its own
//! pipeline (its own vertex buffers and uniforms in group 0, the crate's module in group 1),
//! renders the same image as the pass's built-in diffuse shading, per vertex and with a UV
//! atlas, with the sun's per-pixel shadow.

use crepuscular::env::*;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular::scene::Material;
use crepuscular_dev::env::{COLOR_FORMAT, default_config, load_scene, to_world};
use crepuscular_dev::image_io::{rgba_to_rgb, write_png_tonemapped};
use crepuscular_dev::scenes::env as scenes;
use crepuscular_dev::targets::{color_target, depth_target, read_texels};
use glam::{Mat3, Mat4, Vec3};
use wgpu::util::DeviceExt;

/// The engine's material: its camera and per-object uniforms in group 0, the crate's module
/// (prepended, in group 1) for the irradiance.
const ENGINE_LAMBERT: &str = r#"
struct EngineCamera {
    view_proj: mat4x4<f32>,
}

struct EngineObject {
    model: mat4x4<f32>,
    normal_matrix: mat4x4<f32>,
    albedo: vec4<f32>,
    // The object's index in the EnvFrame's instances.
    env_instance: u32,
}

@group(0) @binding(0) var<uniform> camera: EngineCamera;
@group(0) @binding(1) var<uniform> object: EngineObject;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) env: vec4<f32>,
}

@vertex
fn engine_vs(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @builtin(vertex_index) vertex: u32,
) -> Varyings {
    let world = object.model * vec4<f32>(position, 1.0);
    var out: Varyings;
    out.clip = camera.view_proj * world;
    out.world = world.xyz;
    out.normal = (object.normal_matrix * vec4<f32>(normal, 0.0)).xyz;
    out.uv = uv;
    out.env = crepuscular_env_vertex_irradiance(object.env_instance, vertex);
    return out;
}

@fragment
fn engine_fs(in: Varyings, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let e = crepuscular_env_irradiance(object.env_instance, in.env, in.uv, in.world, n);
    return vec4<f32>(object.albedo.xyz / 3.14159265358979 * e, 1.0);
}
"#;

/// The engine's per-object uniform (its own layout, 256-byte strided).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct EngineObject {
    model: [f32; 16],
    normal_matrix: [f32; 16],
    albedo: [f32; 4],
    env_instance: u32,
    _padding: [u32; 3],
}

const OBJECT_STRIDE: u64 = 256;

/// The engine's meshes: positions in one vertex buffer, normals and UVs in another.
struct EngineMesh {
    positions: wgpu::Buffer,
    attributes: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

fn engine_mesh(device: &wgpu::Device, mesh: &EnvMesh) -> EngineMesh {
    let positions: Vec<[f32; 3]> = mesh.vertices().iter().map(|v| v.position).collect();
    let attributes: Vec<[f32; 5]> = mesh
        .vertices()
        .iter()
        .map(|v| [v.normal[0], v.normal[1], v.normal[2], v.uv[0], v.uv[1]])
        .collect();
    let buffer = |contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("engine mesh"),
            contents,
            usage,
        })
    };
    EngineMesh {
        positions: buffer(bytemuck::cast_slice(&positions), wgpu::BufferUsages::VERTEX),
        attributes: buffer(
            bytemuck::cast_slice(&attributes),
            wgpu::BufferUsages::VERTEX,
        ),
        indices: buffer(
            bytemuck::cast_slice(mesh.indices()),
            wgpu::BufferUsages::INDEX,
        ),
        count: mesh.indices().len() as u32,
    }
}

fn engine_pipeline(
    device: &wgpu::Device,
    pass: &EnvShadowPass,
    own: &wgpu::BindGroupLayout,
) -> wgpu::RenderPipeline {
    let source = pass.material_wgsl(1).expect("the module") + ENGINE_LAMBERT;
    crepuscular::gpu::validate_wgsl("engine lambert", &source).expect("validates");
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("engine lambert"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("engine"),
        bind_group_layouts: &[Some(own), Some(pass.material_bind_group_layout())],
        immediate_size: 0,
    });
    let positions = wgpu::vertex_attr_array![0 => Float32x3];
    let attributes = wgpu::vertex_attr_array![1 => Float32x3, 2 => Float32x2];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("engine lambert"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("engine_vs"),
            compilation_options: Default::default(),
            buffers: &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: 12,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &positions,
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: 20,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                }),
            ],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("engine_fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: COLOR_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Renders the boxes under a sky with a sun, once with the pass's built-in shading and once
/// with the engine's material over the same prepared frame; returns both images (RGB) and
/// the plan. `atlas`: the ground's visibility per texel of a 32² atlas. `quality`: a frame is
/// first rendered (visibility only) at the default quality, then the pass is moved to it.
fn render_both(
    ctx: &GpuContext,
    atlas: bool,
    quality: Option<EnvQuality>,
) -> (Vec<f32>, Vec<f32>, EnvShadowPlan) {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let scene = scenes::boxes(24);
    let config = EnvShadowConfig {
        directions: 32,
        ..default_config()
    };
    let mut loaded = load_scene(ctx, &config, &scene).expect("load");
    if atlas {
        loaded.instances[0].mesh = loaded
            .pass
            .insert_mesh_with_atlas(device, &scene.objects[0].mesh, 32)
            .expect("atlas");
    }
    let sky = EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    loaded
        .pass
        .set_environment(device, queue, &sky, to_world())
        .expect("environment");
    let size = (64, 48);
    let camera = scene.camera;
    let frame = EnvFrame {
        camera: camera.into(),
        instances: &loaded.instances,
        method: EnvMethod::SunAndSky,
        size,
    };
    if let Some(q) = quality {
        loaded.pass.prepare(device, queue, &frame).expect("prepare");
        let mut encoder = device.create_command_encoder(&Default::default());
        loaded.pass.record_visibility(&mut encoder).expect("record");
        queue.submit([encoder.finish()]);
        loaded
            .pass
            .set_quality(device, queue, q)
            .expect("set_quality");
    }
    let plan = loaded.pass.prepare(device, queue, &frame).expect("prepare");

    // The engine's side: its own layout in group 0, its meshes and uniforms.
    let own = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("engine"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: None,
                },
                count: None,
            },
        ],
    });
    let pipeline = engine_pipeline(device, &loaded.pass, &own);
    let view_proj = camera.projection(size.0 as f32 / size.1 as f32) * camera.view();
    let camera_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("engine camera"),
        contents: bytemuck::cast_slice(&view_proj.to_cols_array()),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let mut objects = vec![0u8; scene.objects.len() * OBJECT_STRIDE as usize];
    for (k, (o, inst)) in scene.objects.iter().zip(&loaded.instances).enumerate() {
        let Material::Lambert { albedo } = o.material else {
            panic!("the boxes are Lambert");
        };
        let normal = Mat4::from_mat3(Mat3::from_mat4(inst.transform).inverse().transpose());
        let u = EngineObject {
            model: inst.transform.to_cols_array(),
            normal_matrix: normal.to_cols_array(),
            albedo: albedo.extend(1.0).into(),
            env_instance: k as u32,
            _padding: [0; 3],
        };
        let at = k * OBJECT_STRIDE as usize;
        objects[at..at + std::mem::size_of::<EngineObject>()]
            .copy_from_slice(bytemuck::bytes_of(&u));
    }
    let object_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("engine objects"),
        contents: &objects,
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let own_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("engine"),
        layout: &own,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: camera_buffer.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &object_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<EngineObject>() as u64),
                }),
            },
        ],
    });
    let meshes: Vec<EngineMesh> = scene
        .objects
        .iter()
        .map(|o| engine_mesh(device, &o.mesh))
        .collect();

    let builtin = color_target(ctx, "built-in", size, COLOR_FORMAT);
    let engine = color_target(ctx, "engine", size, COLOR_FORMAT);
    let (builtin_depth, engine_depth) = (depth_target(ctx, size), depth_target(ctx, size));
    let view = |t: &wgpu::Texture| t.create_view(&Default::default());
    let (builtin_view, engine_view) = (view(&builtin), view(&engine));
    let (builtin_depth_view, engine_depth_view) = (view(&builtin_depth), view(&engine_depth));
    let mut encoder = device.create_command_encoder(&Default::default());
    loaded
        .pass
        .record(
            &mut encoder,
            &EnvTargets {
                color: &builtin_view,
                depth: &builtin_depth_view,
                clear: Some(wgpu::Color::BLACK),
            },
        )
        .expect("record");
    {
        let material = loaded.pass.material_bind_group().expect("prepared");
        let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("engine opaque"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &engine_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &engine_depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        rp.set_pipeline(&pipeline);
        rp.set_bind_group(1, material, &[]);
        for (k, m) in meshes.iter().enumerate() {
            rp.set_bind_group(0, &own_group, &[(k as u64 * OBJECT_STRIDE) as u32]);
            rp.set_vertex_buffer(0, m.positions.slice(..));
            rp.set_vertex_buffer(1, m.attributes.slice(..));
            rp.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
            rp.draw_indexed(0..m.count, 0, 0..1);
        }
    }
    queue.submit([encoder.finish()]);
    let a = rgba_to_rgb(&read_texels(ctx, &builtin));
    let b = rgba_to_rgb(&read_texels(ctx, &engine));
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    for (name, img) in [("builtin", &a), ("engine", &b)] {
        let moved = quality.map_or(String::new(), |q| format!("_bands{}", q.bands));
        let path = dir.join(format!("env_material_{name}_atlas{atlas}{moved}.png"));
        write_png_tonemapped(&path, size.0, size.1, img, 1.0).expect("png");
        println!("wrote {}", path.display());
    }
    (a, b, plan)
}

fn compare(atlas: bool, quality: Option<EnvQuality>) {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let (builtin, engine, plan) = render_both(&ctx, atlas, quality);
    println!("{plan}");
    // The frame shadows: visibility ran, and the sun is shadowed per pixel.
    assert!(plan.runs(EnvStage::Visibility));
    assert!(plan.runs(EnvStage::Diffuse));
    assert!(
        plan.stages
            .iter()
            .any(|s| s.stage == EnvStage::Diffuse && s.reason.contains("the sun")),
        "a sun term"
    );
    assert!(builtin.iter().chain(&engine).all(|c| c.is_finite()));
    let scale = builtin.iter().fold(0.0f32, |m, &c| m.max(c));
    let lit = builtin
        .chunks(3)
        .filter(|p| p[0] + p[1] + p[2] > 0.0)
        .count();
    // The image is not trivial: most pixels are drawn, with a range of values (shadows).
    assert!(lit > builtin.len() / 3 / 2, "{lit} drawn pixels");
    assert!(scale > 0.1, "scale {scale}");
    let max_diff = builtin
        .iter()
        .zip(&engine)
        .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
    println!(
        "atlas {atlas}: image max {scale:.4}, max |built-in − engine| {max_diff:.3e} ({:.3e} of the max)",
        max_diff / scale
    );
    assert!(
        max_diff <= 1e-3 * scale,
        "max difference {max_diff} > 1e-3 × the image's max {scale}"
    );
}

#[test]
fn an_engine_lambert_matches_the_built_in_diffuse_per_vertex() {
    compare(false, None);
}

#[test]
fn an_engine_lambert_matches_the_built_in_diffuse_with_an_atlas() {
    compare(true, None);
}

#[test]
fn after_set_quality_the_rebuilt_engine_material_still_matches() {
    // New bands and N: a new lighting table buffer and new coefficients; the engine builds
    // its pipeline from the pass's material_wgsl (the new bands) and fetches the new group.
    compare(
        false,
        Some(EnvQuality {
            bands: 2,
            directions: 24,
            ..default_config().quality()
        }),
    );
}
