//! A headless GPU context for tests, examples and benchmarks.
//!
//! The library's passes never create a device: they take the caller's `&Device` and `&Queue`.
//! [`GpuContext`] is the small amount of set-up that everything *around* the library needs
//! (integration tests, examples, benchmarks): an instance, an adapter, a device and a queue,
//! plus a few read-back helpers.
//!
//! # Choosing the adapter
//!
//! | variable | effect |
//! |---|---|
//! | `WGPU_BACKEND` | comma list of backends to consider (`vulkan`, `gl`, `metal`, `dx12`), read by wgpu itself |
//! | `WGPU_ADAPTER_NAME` | case-insensitive substring of the adapter name, e.g. `llvmpipe`; an error if nothing matches |
//! | `WGPU_POWER_PREF` | `low` / `high`, used when `WGPU_ADAPTER_NAME` is not set |
//! | `CI`, `CREPUSCULAR_REQUIRE_GPU` | make [`GpuContext::for_tests`] panic instead of skipping when there is no adapter |
//!
//! Unlike `wgpu::util::initialize_adapter_from_env`, an unmatched `WGPU_ADAPTER_NAME` is an
//! [`Error::NoAdapter`] listing the adapters that do exist, never a panic.
//!
//! # Features and limits
//!
//! The device gets `TIMESTAMP_QUERY`, `TIMESTAMP_QUERY_INSIDE_ENCODERS`,
//! `TIMESTAMP_QUERY_INSIDE_PASSES` and `FLOAT32_FILTERABLE`, each only when the adapter offers it,
//! and the adapter's own limits (always grantable, and what a benchmark wants). Code under test
//! must therefore check its own requirements against `device.limits()` / `device.features()`
//! rather than assume them.

use std::io::Write as _;

use crate::Error;

/// The Debian command that installs a software Vulkan driver (lavapipe).
pub const INSTALL_HINT: &str = "apt-get install -y mesa-vulkan-drivers libvulkan1";

/// Optional features requested when the adapter has them.
///
/// The inside-encoder and inside-pass timestamp variants are only meaningful together with
/// `TIMESTAMP_QUERY`; [`GpuContext::new`] requests them only when the base feature is present.
const OPTIONAL_FEATURES: wgpu::Features = wgpu::Features::TIMESTAMP_QUERY
    .union(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS)
    .union(wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES)
    .union(wgpu::Features::FLOAT32_FILTERABLE);

/// An adapter, its device and queue, for code that runs outside a windowed application.
///
/// Create one with [`GpuContext::new`] (examples, benchmarks) or [`GpuContext::for_tests`]
/// (tests). All fields are public: pass `&ctx.device` and `&ctx.queue` to the library.
#[derive(Debug)]
pub struct GpuContext {
    /// The adapter the device was created from.
    pub adapter: wgpu::Adapter,
    /// The device, with the features and limits described in the [module docs](self).
    pub device: wgpu::Device,
    /// The device's queue.
    pub queue: wgpu::Queue,
    /// Name, backend, driver and type of the adapter.
    pub info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// Creates a context on the adapter chosen by the environment (see the [module docs](self)),
    /// blocking on wgpu's futures with `pollster`.
    ///
    /// Prints one line naming the adapter, backend and driver to stderr (see
    /// [`GpuContext::describe`]); it is written to the process's stderr directly, so it shows
    /// even inside `cargo test`'s output capture.
    ///
    /// # Errors
    ///
    /// - [`Error::NoAdapter`] when no adapter exists for the enabled backends, or none matches
    ///   `WGPU_ADAPTER_NAME`. The message names the environment variables and the apt command
    ///   that installs lavapipe. This function never panics for lack of an adapter.
    /// - [`Error::RequestDevice`] when the adapter refuses to create the device.
    pub fn new() -> Result<GpuContext, Error> {
        pollster::block_on(Self::new_async())
    }

    async fn new_async() -> Result<GpuContext, Error> {
        let descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends = descriptor.backends;
        let instance = wgpu::Instance::new(descriptor);

        let wanted_name = std::env::var("WGPU_ADAPTER_NAME")
            .ok()
            .filter(|name| !name.trim().is_empty());
        let adapter = match wanted_name {
            Some(wanted) => {
                let wanted_lower = wanted.trim().to_lowercase();
                let adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
                let listed: Vec<String> = adapters
                    .iter()
                    .map(|a| {
                        let info = a.get_info();
                        format!("\"{}\" ({:?})", info.name, info.backend)
                    })
                    .collect();
                match adapters
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&wanted_lower))
                {
                    Some(adapter) => adapter,
                    None => {
                        let available = if listed.is_empty() {
                            "there are none".to_string()
                        } else {
                            format!("available: {}", listed.join(", "))
                        };
                        return Err(Error::NoAdapter(format!(
                            "WGPU_ADAPTER_NAME={wanted:?} matches no adapter on backends \
                             {backends:?} ({available}). {}",
                            no_adapter_help()
                        )));
                    }
                }
            }
            None => instance
                .request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    apply_limit_buckets: false,
                })
                .await
                .map_err(|e| {
                    Error::NoAdapter(format!(
                        "{e} (backends {backends:?}). {}",
                        no_adapter_help()
                    ))
                })?,
        };

        let info = adapter.get_info();
        let offered = adapter.features();
        let mut required_features = offered & OPTIONAL_FEATURES;
        if !offered.contains(wgpu::Features::TIMESTAMP_QUERY) {
            required_features.remove(
                wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS
                    | wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES,
            );
        }
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("crepuscular GpuContext"),
                required_features,
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await
            .map_err(|e| Error::RequestDevice(format!("adapter \"{}\": {e}", info.name)))?;

        let ctx = GpuContext {
            adapter,
            device,
            queue,
            info,
        };
        write_stderr(&format!("crepuscular: {}", ctx.describe()));
        Ok(ctx)
    }

    /// A context for a GPU test, or `None` when the test should be skipped.
    ///
    /// - An adapter exists: `Some`.
    /// - No adapter, and `CI` is set to any non-empty value or `CREPUSCULAR_REQUIRE_GPU=1`:
    ///   **panics**, so that CI fails rather than silently skipping the GPU tests.
    /// - No adapter otherwise: prints `SKIPPED: no GPU adapter (...)` to stderr (bypassing
    ///   `cargo test`'s capture, so it is visible) and returns `None`; the caller returns early.
    ///
    /// # Panics
    ///
    /// As above when a GPU is required, and always when an adapter exists but refuses to create
    /// a device (that is a failure, not a missing GPU).
    pub fn for_tests() -> Option<GpuContext> {
        match GpuContext::new() {
            Ok(ctx) => Some(ctx),
            Err(Error::NoAdapter(message)) => {
                if let Some(why) = gpu_required_by() {
                    panic!(
                        "no GPU adapter, but {why} requires one, so the GPU tests fail instead \
                         of skipping: {message}"
                    );
                }
                let test = std::thread::current()
                    .name()
                    .map(|name| format!(" [{name}]"))
                    .unwrap_or_default();
                write_stderr(&format!(
                    "SKIPPED{test}: no GPU adapter ({message}) Set CI=1 or \
                     CREPUSCULAR_REQUIRE_GPU=1 to turn this skip into a failure."
                ));
                None
            }
            Err(other) => panic!("a GPU adapter was found but the context failed: {other}"),
        }
    }

    /// One line naming the adapter, its type, backend and driver, and whether timestamps work,
    /// e.g. `adapter "llvmpipe (LLVM 15.0.6, 256 bits)" (Cpu) on Vulkan, driver "llvmpipe"
    /// (Mesa 22.3.6), timestamps: yes`.
    pub fn describe(&self) -> String {
        let info = &self.info;
        let driver_info = if info.driver_info.is_empty() {
            String::new()
        } else {
            format!(" ({})", info.driver_info)
        };
        let timestamps = if self.has_timestamps() { "yes" } else { "no" };
        format!(
            "adapter \"{}\" ({:?}) on {:?}, driver \"{}\"{driver_info}, timestamps: {timestamps}",
            info.name, info.device_type, info.backend, info.driver
        )
    }

    /// Whether the device has `TIMESTAMP_QUERY` (so [`GpuTimer`](crate::gpu::GpuTimer) measures).
    pub fn has_timestamps(&self) -> bool {
        self.device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// A storage buffer holding `data`, usable as `STORAGE | COPY_SRC | COPY_DST` (so it can be
    /// bound, read back with [`GpuContext::read_buffer`] and overwritten with `queue.write_buffer`).
    ///
    /// wgpu pads the size up to a multiple of 4 bytes (at least 4).
    pub fn storage_buffer<T: bytemuck::Pod>(&self, label: &str, data: &[T]) -> wgpu::Buffer {
        use wgpu::util::DeviceExt as _;
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(data),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
            })
    }

    /// A uniform buffer holding `value`, usable as `UNIFORM | COPY_DST`.
    pub fn uniform_buffer<T: bytemuck::Pod>(&self, label: &str, value: &T) -> wgpu::Buffer {
        use wgpu::util::DeviceExt as _;
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::bytes_of(value),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            })
    }

    /// Reads the whole of `buffer` back to the CPU as `size / size_of::<T>()` values of `T`
    /// (trailing bytes that do not fill a whole `T`, such as wgpu's padding to 4 bytes, are
    /// dropped).
    ///
    /// Copies into a temporary `MAP_READ` buffer, submits, and waits for the device. Work
    /// submitted earlier on [`GpuContext::queue`] completes first.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidArgument`] if `buffer` lacks `COPY_SRC` or `T` is zero-sized;
    /// [`Error::Gpu`] if mapping or polling fails.
    pub fn read_buffer<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer) -> Result<Vec<T>, Error> {
        let element = std::mem::size_of::<T>() as u64;
        if element == 0 {
            return Err(Error::InvalidArgument {
                name: "T",
                reason: "cannot read back a zero-sized type".into(),
            });
        }
        if !buffer.usage().contains(wgpu::BufferUsages::COPY_SRC) {
            return Err(Error::InvalidArgument {
                name: "buffer",
                reason: format!("needs BufferUsages::COPY_SRC, has {:?}", buffer.usage()),
            });
        }
        let size = buffer.size();
        if size == 0 {
            return Ok(Vec::new());
        }
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("crepuscular read_buffer staging"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("crepuscular read_buffer"),
            });
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
        self.queue.submit([encoder.finish()]);
        let bytes = map_read(&self.device, &staging, size)?;
        let whole = (size / element * element) as usize;
        Ok(bytemuck::pod_collect_to_vec(&bytes[..whole]))
    }

    /// Reads mip level 0 of an `R32Float`, `Rg32Float` or `Rgba32Float` texture back as `f32`s:
    /// layer by layer (or slice by slice for 3D), row by row, texel by texel, channel by
    /// channel, with no padding. The length is `width * height * depth_or_array_layers *
    /// channels`.
    ///
    /// The copy's rows are padded to [`wgpu::COPY_BYTES_PER_ROW_ALIGNMENT`] (256 bytes) as wgpu
    /// requires; the padding is stripped here.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidArgument`] for another format, a multisampled texture or one without
    /// `COPY_SRC`; [`Error::Gpu`] if mapping or polling fails.
    pub fn read_texture_f32(&self, texture: &wgpu::Texture) -> Result<Vec<f32>, Error> {
        let format = texture.format();
        let channels: u32 = match format {
            wgpu::TextureFormat::R32Float | wgpu::TextureFormat::Depth32Float => 1,
            wgpu::TextureFormat::Rg32Float => 2,
            wgpu::TextureFormat::Rgba32Float => 4,
            other => {
                return Err(Error::InvalidArgument {
                    name: "texture",
                    reason: format!(
                        "expected R32Float, Rg32Float, Rgba32Float or Depth32Float, got {other:?}"
                    ),
                });
            }
        };
        if !texture.usage().contains(wgpu::TextureUsages::COPY_SRC) {
            return Err(Error::InvalidArgument {
                name: "texture",
                reason: format!("needs TextureUsages::COPY_SRC, has {:?}", texture.usage()),
            });
        }
        if texture.sample_count() != 1 {
            return Err(Error::InvalidArgument {
                name: "texture",
                reason: "multisampled textures cannot be copied".into(),
            });
        }
        let extent = texture.size();
        let (width, height, layers) = (extent.width, extent.height, extent.depth_or_array_layers);
        let row_bytes = width * channels * 4;
        let padded_row_bytes = row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let size = u64::from(padded_row_bytes) * u64::from(height) * u64::from(layers);
        if size == 0 {
            return Ok(Vec::new());
        }
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("crepuscular read_texture staging"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("crepuscular read_texture"),
            });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: if format == wgpu::TextureFormat::Depth32Float {
                    wgpu::TextureAspect::DepthOnly
                } else {
                    wgpu::TextureAspect::All
                },
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_row_bytes),
                    rows_per_image: Some(height),
                },
            },
            extent,
        );
        self.queue.submit([encoder.finish()]);
        let bytes = map_read(&self.device, &staging, size)?;
        let mut out = Vec::with_capacity((width * height * layers * channels) as usize);
        for row in bytes.chunks_exact(padded_row_bytes as usize) {
            out.extend(bytemuck::pod_collect_to_vec::<u8, f32>(
                &row[..row_bytes as usize],
            ));
        }
        Ok(out)
    }
}

/// Maps `size` bytes of a `MAP_READ` buffer, waits for the device, and copies them out.
///
/// The buffer is unmapped again before returning, so it can be reused.
pub(crate) fn map_read(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>, Error> {
    let slice = buffer.slice(..size);
    let (sender, receiver) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |result| {
        // The receiver outlives the poll below; a send error cannot happen.
        let _ = sender.send(result);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Gpu(format!("device poll failed: {e}")))?;
    receiver
        .recv()
        .map_err(|_| Error::Gpu("buffer map callback never ran".into()))?
        .map_err(|e| Error::Gpu(format!("buffer map failed: {e}")))?;
    let bytes = slice
        .get_mapped_range()
        .map_err(|e| Error::Gpu(e.to_string()))?
        .to_vec();
    buffer.unmap();
    Ok(bytes)
}

/// Which environment variable makes a GPU mandatory for tests, if any.
fn gpu_required_by() -> Option<String> {
    if let Ok(ci) = std::env::var("CI")
        && !ci.is_empty()
    {
        return Some(format!("CI={ci}"));
    }
    if std::env::var("CREPUSCULAR_REQUIRE_GPU").as_deref() == Ok("1") {
        return Some("CREPUSCULAR_REQUIRE_GPU=1".into());
    }
    None
}

/// What to do about a missing adapter, appended to every [`Error::NoAdapter`] message.
fn no_adapter_help() -> String {
    let show = |name: &str| match std::env::var(name) {
        Ok(value) => format!("{name}={value:?}"),
        Err(_) => format!("{name} unset"),
    };
    format!(
        "{}, {}. Install a Vulkan driver (on Debian, as root: `{INSTALL_HINT}`, or run \
         `bash .ci/install-deps.sh`), or point WGPU_BACKEND / WGPU_ADAPTER_NAME at an \
         adapter that exists.",
        show("WGPU_BACKEND"),
        show("WGPU_ADAPTER_NAME")
    )
}

/// Writes one line to the process's stderr, bypassing libtest's capture of `eprintln!`.
fn write_stderr(line: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}
