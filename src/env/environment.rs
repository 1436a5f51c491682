//! The environment upload (step 1 and the lighting table, run by `set_environment`): the N
//! directions, the mip-mapped f16 copy of the map that glossy shading samples, and the diffuse
//! lighting table, computed on the CPU ([`super::cpu::lighting_table`]) and uploaded.

use super::EnvShadowConfig;
use super::cpu::{self, SampledDirection};
use super::uniforms::MapInfo;
use crate::Error;
use crate::f16::f32_to_f16;
use crate::scene::EnvironmentMap;
use glam::Mat3;

/// What `set_environment` built for the current map.
pub(crate) struct Environment {
    /// Bumped by every `set_environment` (starts at 1).
    pub generation: u64,
    /// Map → world rotation (orthonormalised).
    pub to_world: Mat3,
    /// The N directions (empty for a black map).
    pub directions: Vec<SampledDirection>,
    /// Level-0 size.
    pub size: (u32, u32),
    /// Mip levels.
    pub levels: u32,
    /// The mip-mapped copy.
    pub view: wgpu::TextureView,
    _texture: wgpu::Texture,
    /// How long the CPU lighting table took.
    pub lighting_ms: f64,
    /// The map itself, kept for [`EnvironmentStore::set_quality`] (new directions, a new
    /// table).
    map: EnvironmentMap,
}

impl Environment {
    /// What the frame uniform needs of it.
    pub fn map_info(&self) -> MapInfo {
        MapInfo {
            size: self.size,
            levels: self.levels,
            to_world: self.to_world,
        }
    }
}

/// The current environment, the lighting table (allocated once, for the configured size) and
/// the map's sampler.
pub(crate) struct EnvironmentStore {
    /// `vec4<f32>` per coefficient: `[(ty·tw + tx)·L² + i]` ([`cpu::lighting_table`]).
    pub table: wgpu::Buffer,
    /// Trilinear, wrapping in φ.
    pub sampler: wgpu::Sampler,
    /// The map, once set.
    pub current: Option<Environment>,
    generation: u64,
}

impl EnvironmentStore {
    pub fn new(device: &wgpu::Device, config: &EnvShadowConfig) -> EnvironmentStore {
        EnvironmentStore {
            table: table_buffer(device, config),
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("env map"),
                address_mode_u: wgpu::AddressMode::Repeat,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter: wgpu::MipmapFilterMode::Linear,
                ..Default::default()
            }),
            current: None,
            generation: 0,
        }
    }

    /// Draws the directions, uploads the mip chain and the lighting table of `env` (seen
    /// through `to_world`, already checked to be a rotation), and makes it current.
    ///
    /// Errors: a map wider or taller than the device allows.
    pub fn set(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        env: &EnvironmentMap,
        to_world: Mat3,
        config: &EnvShadowConfig,
    ) -> Result<(), Error> {
        let to_world = crate::sh::orthonormal(to_world).as_mat3();
        let directions = cpu::draw_directions(env, to_world, config.directions)?;
        let chain = env.mip_chain();
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("env map"),
            size: wgpu::Extent3d {
                width: env.width(),
                height: env.height(),
                depth_or_array_layers: 1,
            },
            mip_level_count: chain.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba16Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (k, level) in chain.iter().enumerate() {
            // f16, saturating at the largest finite value (the twin: cpu::EnvMips).
            let halves: Vec<u16> = level
                .texels()
                .iter()
                .flat_map(|t| [t.x, t.y, t.z, 1.0].map(|c| f32_to_f16(c.min(cpu::ENV_TEXTURE_MAX))))
                .collect();
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: k as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                bytemuck::cast_slice(&halves),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(8 * level.width()),
                    rows_per_image: Some(level.height()),
                },
                wgpu::Extent3d {
                    width: level.width(),
                    height: level.height(),
                    depth_or_array_layers: 1,
                },
            );
        }
        let lighting_ms = upload_table(&self.table, queue, env, to_world, config);
        self.generation += 1;
        self.current = Some(Environment {
            generation: self.generation,
            to_world,
            directions,
            size: (env.width(), env.height()),
            levels: chain.len() as u32,
            view: texture.create_view(&Default::default()),
            _texture: texture,
            lighting_ms,
            map: env.clone(),
        });
        Ok(())
    }

    /// Moves the store from configuration `old` to `new` (already checked): new directions
    /// for a new N, and for new bands a new table buffer with the table computed again. The
    /// map's generation is kept (the plan tells a quality change from a new map). Returns
    /// whether the table buffer was replaced (the bind groups that hold it must be rebuilt).
    ///
    /// Errors: as `cpu::draw_directions`.
    pub fn set_quality(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        old: &EnvShadowConfig,
        new: &EnvShadowConfig,
    ) -> Result<bool, Error> {
        let directions = match &self.current {
            Some(env) if new.directions != old.directions => Some(cpu::draw_directions(
                &env.map,
                env.to_world,
                new.directions,
            )?),
            _ => None,
        };
        let replaced = new.bands != old.bands;
        if replaced {
            self.table = table_buffer(device, new);
        }
        let Some(env) = self.current.as_mut() else {
            return Ok(replaced);
        };
        if let Some(d) = directions {
            env.directions = d;
        }
        if replaced {
            env.lighting_ms = upload_table(&self.table, queue, &env.map, env.to_world, new);
        }
        Ok(replaced)
    }
}

/// The diffuse lighting table of `env`, on the CPU (see `cpu::lighting_table`), uploaded into
/// `table`; returns its milliseconds.
fn upload_table(
    table: &wgpu::Buffer,
    queue: &wgpu::Queue,
    env: &EnvironmentMap,
    to_world: Mat3,
    config: &EnvShadowConfig,
) -> f64 {
    let started = std::time::Instant::now();
    let level = cpu::lighting_level(env, config.lighting_env_width);
    let values = cpu::lighting_table(
        &level,
        to_world,
        config.bands as usize,
        config.lighting_table_size,
    );
    let texels: Vec<[f32; 4]> = values.iter().map(|t| t.extend(0.0).into()).collect();
    queue.write_buffer(table, 0, bytemuck::cast_slice(&texels));
    started.elapsed().as_secs_f64() * 1e3
}

/// The lighting table's buffer for `config` (`vec4<f32>` per node and coefficient).
fn table_buffer(device: &wgpu::Device, config: &EnvShadowConfig) -> wgpu::Buffer {
    let (tw, th) = config.lighting_table_size;
    let table_bytes = u64::from(tw * th) * u64::from(config.bands * config.bands) * 16;
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("env lighting table"),
        size: table_bytes,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
