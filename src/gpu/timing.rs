//! Timestamp queries around named passes, for benchmarks.
//!
//! A [`GpuTimer`] owns a `QuerySet` with two slots per scope (beginning and end of a pass), a
//! `QUERY_RESOLVE` buffer and a `MAP_READ` buffer. One measurement goes:
//!
//! 1. `timestamp_writes: timer.compute_pass("march")` (or [`GpuTimer::render_pass`]) in each
//!    pass descriptor; each call takes the next two slots;
//! 2. [`GpuTimer::resolve`] into the same encoder, after the last timed pass;
//! 3. submit, then [`GpuTimer::read`], which waits for the device and returns one
//!    [`ScopeTiming`] per scope, in the order the scopes were opened, and frees the slots.
//!
//! A duration is `(end - begin) * queue.get_timestamp_period() / 1e6` milliseconds, the period
//! being nanoseconds per tick. On a device without `TIMESTAMP_QUERY` the timer is inert: the
//! pass helpers return `None` (the pass runs untimed) and [`GpuTimer::read`] returns an empty
//! list. The numbers are for benchmarks to print; tests never assert on them (on lavapipe they
//! are CPU-rasteriser times).

use crate::Error;

/// The duration of one named scope (one timed pass).
#[derive(Clone, Debug, PartialEq)]
pub struct ScopeTiming {
    /// The name given to [`GpuTimer::compute_pass`] or [`GpuTimer::render_pass`].
    pub name: String,
    /// Milliseconds from the beginning to the end of the pass. `NaN` when the driver reported
    /// an end before the beginning, so a broken pair is never mistaken for a fast pass.
    pub ms: f64,
}

/// Owns the queries for up to `max_scopes` timed passes per measurement (see the
/// [module docs](self)).
#[derive(Debug)]
pub struct GpuTimer {
    /// `None` when the device lacks `TIMESTAMP_QUERY`.
    queries: Option<Queries>,
    /// Names of the scopes opened since the last read; scope `i` uses slots `2i` and `2i + 1`.
    names: Vec<String>,
    max_scopes: u32,
}

#[derive(Debug)]
struct Queries {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// Nanoseconds per timestamp tick.
    period_ns: f32,
}

impl GpuTimer {
    /// A timer for up to `max_scopes` passes per measurement, clamped to `1..=2048` (a query set
    /// holds at most [`wgpu::QUERY_SET_MAX_QUERIES`] = 4096 slots).
    ///
    /// Inert (see [`GpuTimer::is_supported`]) when `device` lacks `TIMESTAMP_QUERY`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, max_scopes: u32) -> GpuTimer {
        let max_scopes = max_scopes.clamp(1, wgpu::QUERY_SET_MAX_QUERIES / 2);
        let queries = device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
            .then(|| {
                let slots = 2 * max_scopes;
                let bytes = u64::from(slots) * u64::from(wgpu::QUERY_SIZE);
                Queries {
                    set: device.create_query_set(&wgpu::QuerySetDescriptor {
                        label: Some("crepuscular GpuTimer"),
                        ty: wgpu::QueryType::Timestamp,
                        count: slots,
                    }),
                    resolve: device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("crepuscular GpuTimer resolve"),
                        size: bytes,
                        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                        mapped_at_creation: false,
                    }),
                    readback: device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("crepuscular GpuTimer readback"),
                        size: bytes,
                        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    }),
                    period_ns: queue.get_timestamp_period(),
                }
            });
        GpuTimer {
            queries,
            names: Vec::new(),
            max_scopes,
        }
    }

    /// Whether the device has `TIMESTAMP_QUERY`, i.e. whether this timer measures anything.
    pub fn is_supported(&self) -> bool {
        self.queries.is_some()
    }

    /// Timestamp writes for a compute pass named `name`, or `None` when timestamps are
    /// unsupported or all `max_scopes` scopes are in use until the next [`GpuTimer::read`].
    pub fn compute_pass(&mut self, name: &str) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let (set, begin) = self.open_scope(name)?;
        Some(wgpu::ComputePassTimestampWrites {
            query_set: set,
            beginning_of_pass_write_index: Some(begin),
            end_of_pass_write_index: Some(begin + 1),
        })
    }

    /// Timestamp writes for a render pass named `name`; `None` as for [`GpuTimer::compute_pass`].
    pub fn render_pass(&mut self, name: &str) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        let (set, begin) = self.open_scope(name)?;
        Some(wgpu::RenderPassTimestampWrites {
            query_set: set,
            beginning_of_pass_write_index: Some(begin),
            end_of_pass_write_index: Some(begin + 1),
        })
    }

    fn open_scope(&mut self, name: &str) -> Option<(&wgpu::QuerySet, u32)> {
        let queries = self.queries.as_ref()?;
        let scope = u32::try_from(self.names.len()).ok()?;
        if scope >= self.max_scopes {
            return None;
        }
        self.names.push(name.to_owned());
        Some((&queries.set, 2 * scope))
    }

    /// Records the resolve of every slot used so far, and its copy to the readback buffer, into
    /// `encoder`. Call once, after the last timed pass of the measurement; does nothing when no
    /// scope is open or timestamps are unsupported.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        let Some(queries) = &self.queries else {
            return;
        };
        if self.names.is_empty() {
            return;
        }
        let slots = 2 * self.names.len() as u32;
        encoder.resolve_query_set(&queries.set, 0..slots, &queries.resolve, 0);
        encoder.copy_buffer_to_buffer(
            &queries.resolve,
            0,
            &queries.readback,
            0,
            u64::from(slots) * u64::from(wgpu::QUERY_SIZE),
        );
    }

    /// After the encoder holding [`GpuTimer::resolve`] was submitted: waits for the device, reads
    /// the timestamps and returns one [`ScopeTiming`] per scope, in opening order. The scopes
    /// are then closed, so the timer can be used for the next measurement.
    ///
    /// Empty when timestamps are unsupported or no scope was opened.
    ///
    /// # Errors
    ///
    /// [`Error::Gpu`] if mapping or polling fails.
    pub fn read(&mut self, device: &wgpu::Device) -> Result<Vec<ScopeTiming>, Error> {
        let names = std::mem::take(&mut self.names);
        let Some(queries) = &self.queries else {
            return Ok(Vec::new());
        };
        if names.is_empty() {
            return Ok(Vec::new());
        }
        let size = 2 * names.len() as u64 * u64::from(wgpu::QUERY_SIZE);
        let bytes = super::context::map_read(device, &queries.readback, size)?;
        let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
        let ms_per_tick = f64::from(queries.period_ns) / 1.0e6;
        Ok(names
            .into_iter()
            .zip(ticks.chunks_exact(2))
            .map(|(name, pair)| ScopeTiming {
                name,
                ms: match pair[1].checked_sub(pair[0]) {
                    Some(delta) => delta as f64 * ms_per_tick,
                    None => f64::NAN,
                },
            })
            .collect())
    }
}

/// Where a pass's `record` marks the beginning and end of each stage it encodes: nowhere
/// (`()`, for `record` and `record_timed`, whose [`GpuTimer`] times each pass from inside the
/// stages), or `wgpu-profiler` scopes (`record_profiled`, behind the `wgpu-profiler` feature).
pub(crate) trait StageScopes {
    /// Stage `stage` begins.
    fn begin(&mut self, encoder: &mut wgpu::CommandEncoder, stage: &'static str);
    /// The stage last begun ends.
    fn end(&mut self, encoder: &mut wgpu::CommandEncoder);
}

impl StageScopes for () {
    fn begin(&mut self, _: &mut wgpu::CommandEncoder, _: &'static str) {}
    fn end(&mut self, _: &mut wgpu::CommandEncoder) {}
}
