//! The wgpu device, the model buffer, the pipelines and one dispatch.

use std::num::NonZeroU64;
use std::sync::mpsc;
use std::time::Instant;

use glam::Vec3;
use rrf_core::{
    PointLight, SceneRrf, Tanh,
    data::Dataset,
    wgsl::{WgslModel, WgslOptions, lights_to_bytes},
};
use wgpu::util::DeviceExt;

use super::GpuError;
use super::input::{ENTRY_POINTS, GpuInput, Kind, WORKGROUP};

/// Bytes per output record (`vec4<f32>`).
const OUTPUT_BYTES: u64 = 16;
/// Records per chunk are a multiple of this, so that every chunk's binding
/// offsets are multiples of 256 bytes (the largest storage offset
/// alignment WebGPU allows).
const CHUNK_QUANTUM: u64 = 256;

/// Seconds one dispatch took.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DispatchTiming {
    /// The compute pass on the GPU, from timestamp queries; `None` when
    /// the adapter has no `TIMESTAMP_QUERY`.
    pub gpu: Option<f64>,
    /// Wall time on the host from submitting the commands to their
    /// completion (includes the driver's submission overhead).
    pub dispatch_wall: f64,
}

/// Seconds of a whole [`GpuRrf::eval`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GpuTiming {
    /// The dispatch itself.
    pub dispatch: DispatchTiming,
    /// Wall time of upload, dispatch and read-back together.
    pub total_wall: f64,
}

/// Inputs uploaded to the device, with room for their results.
#[derive(Debug)]
pub struct GpuFrame {
    input: wgpu::Buffer,
    output: wgpu::Buffer,
    readback: wgpu::Buffer,
    len: u64,
    stride_bytes: u64,
    kind: Kind,
}

impl GpuFrame {
    /// Number of records.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// Whether the frame has no records.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// A model on a GPU: device, model buffer and compute pipelines.
///
/// Dispatch from one thread at a time: the buffers that read the GPU's
/// timestamps back are the model's, so concurrent [`GpuRrf::dispatch`] calls
/// on one `GpuRrf` would map them twice (wgpu then reports an error; make
/// one `GpuRrf` per thread instead).
#[derive(Debug)]
pub struct GpuRrf {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    limits: wgpu::Limits,
    model: WgslModel,
    objects: Vec<u32>,
    model_buffer: wgpu::Buffer,
    pixels: wgpu::ComputePipeline,
    samples: wgpu::ComputePipeline,
    timestamps: Option<(wgpu::QuerySet, wgpu::Buffer, wgpu::Buffer)>,
}

fn block_on<F: std::future::Future>(f: F) -> F::Output {
    pollster::block_on(f)
}

/// Opens a device on the default adapter (high-performance preference;
/// `WGPU_BACKEND` and the other wgpu variables are honoured), as
/// [`open_device`] does.
///
/// # Errors
/// [`GpuError::NoAdapter`] when there is no adapter at all, otherwise as
/// [`open_device`].
pub fn open_default_device() -> Result<(wgpu::Device, wgpu::Queue), GpuError> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let options = wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..wgpu::RequestAdapterOptions::default()
    };
    let adapter =
        block_on(instance.request_adapter(&options)).map_err(|e| GpuError::NoAdapter { reason: e.to_string() })?;
    open_device(&adapter)
}

/// Opens a device on `adapter` with the adapter's limits and, where
/// available, timestamp queries (so that [`DispatchTiming::gpu`] is
/// measured).
///
/// # Errors
/// [`GpuError::Device`] when the device cannot be opened.
pub fn open_device(adapter: &wgpu::Adapter) -> Result<(wgpu::Device, wgpu::Queue), GpuError> {
    open_device_with_limits(adapter, adapter.limits())
}

/// [`open_device`] with lower `limits` (the tests use it to exercise
/// chunked and two-dimensional dispatches).
fn open_device_with_limits(
    adapter: &wgpu::Adapter,
    limits: wgpu::Limits,
) -> Result<(wgpu::Device, wgpu::Queue), GpuError> {
    let has_timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
    let descriptor = wgpu::DeviceDescriptor {
        label: Some("rrf"),
        required_features: if has_timestamps { wgpu::Features::TIMESTAMP_QUERY } else { wgpu::Features::empty() },
        required_limits: limits,
        ..wgpu::DeviceDescriptor::default()
    };
    block_on(adapter.request_device(&descriptor))
        .map_err(|e| GpuError::Device { adapter: adapter.get_info().name, reason: e.to_string() })
}

impl GpuRrf {
    /// The model on an application's device: builds the model buffer and
    /// the pipelines there, evaluating with the given `tanh` (see
    /// [`rrf_core::wgsl::WgslOptions::tanh`]). The device's limits bound the
    /// buffers; dispatches are timed on the GPU when the device was opened
    /// with [`wgpu::Features::TIMESTAMP_QUERY`] ([`open_device`] asks for
    /// it where the adapter has it). `device` and `queue` are shared
    /// handles: the application keeps using its own.
    ///
    /// # Errors
    /// [`GpuError::TooLarge`] for a model the device cannot bind,
    /// [`GpuError::Core`] for a model that cannot become WGSL,
    /// [`GpuError::Gpu`] when the shader or pipelines fail to build.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, model: &SceneRrf, tanh: Tanh) -> Result<Self, GpuError> {
        let (device, queue) = (device.clone(), queue.clone());
        let info = device.adapter_info();
        let limits = device.limits();
        let has_timestamps = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let wgsl = WgslModel::new(model, &WgslOptions { tanh, ..WgslOptions::default() })?;
        let bytes = wgsl.byte_len() as u64;
        if bytes > limits.max_storage_buffer_binding_size {
            return Err(GpuError::TooLarge {
                what: "the model buffer",
                bytes,
                limit: limits.max_storage_buffer_binding_size,
            });
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let model_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("rrf model"),
            contents: &wgsl.to_bytes(),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let source = format!("{}{ENTRY_POINTS}", wgsl.source());
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("rrf"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = |kind: Kind| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(kind.entry_point()),
                layout: None,
                module: &module,
                entry_point: Some(kind.entry_point()),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                cache: None,
            })
        };
        let (pixels, samples) = (pipeline(Kind::Pixels), pipeline(Kind::Samples));
        let timestamps = has_timestamps.then(|| {
            let set = device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("rrf timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            });
            let resolve =
                buffer(&device, "rrf timestamps", 16, wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC);
            let read =
                buffer(&device, "rrf timestamps read", 16, wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
            (set, resolve, read)
        });
        if let Some(e) = block_on(scope.pop()) {
            return Err(GpuError::Gpu { during: "building the shader and pipelines", reason: e.to_string() });
        }
        let objects = model.objects().map(|(id, _)| id).collect();
        Ok(Self { device, queue, info, limits, model: wgsl, objects, model_buffer, pixels, samples, timestamps })
    }

    /// The adapter's description (name, backend, driver).
    #[must_use]
    pub fn adapter(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The adapter in one line: name, type, backend and driver.
    #[must_use]
    pub fn adapter_summary(&self) -> String {
        let i = &self.info;
        format!("{} ({:?}, {:?}, driver {} {})", i.name, i.device_type, i.backend, i.driver, i.driver_info)
    }

    /// Whether dispatches are timed on the GPU (timestamp queries).
    #[must_use]
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }

    /// The generated WGSL and buffer.
    #[must_use]
    pub fn model(&self) -> &WgslModel {
        &self.model
    }

    /// Whether the model has an RRF for `object`.
    #[must_use]
    pub fn has_object(&self, object: u32) -> bool {
        self.objects.binary_search(&object).is_ok()
    }

    /// Uploads inputs and allocates their results.
    ///
    /// # Errors
    /// [`GpuError::WrongRecord`] for an input that was given records of the
    /// other kind, [`GpuError::Mismatch`] for an input with another `n_p`
    /// than the model's, [`GpuError::TooLarge`] past the adapter's buffer size,
    /// [`GpuError::Gpu`] when allocation fails.
    pub fn upload(&self, input: &GpuInput) -> Result<GpuFrame, GpuError> {
        if input.wrong > 0 {
            let (pushed, held) = match input.kind {
                Kind::Pixels => ("sample", "pixels"),
                Kind::Samples => ("pixel", "samples"),
            };
            return Err(GpuError::WrongRecord { count: input.wrong, pushed, input: held });
        }
        if input.n_p() != self.model.n_p() {
            return Err(GpuError::Mismatch {
                what: "material parameters per point (n_p)",
                expected: self.model.n_p(),
                found: input.n_p(),
            });
        }
        let len = input.len() as u64;
        let stride_bytes = 4 * input.stride() as u64;
        // Buffers may not be empty; an empty frame keeps one record's room.
        let (in_bytes, out_bytes) = (stride_bytes * len.max(1), OUTPUT_BYTES * len.max(1));
        for (what, bytes) in [("the input records", in_bytes), ("the results", out_bytes)] {
            if bytes > self.limits.max_buffer_size {
                return Err(GpuError::TooLarge { what, bytes, limit: self.limits.max_buffer_size });
            }
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let input_buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rrf input"),
            size: in_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.queue.write_buffer(&input_buffer, 0, &input.bytes());
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let output = buffer(&self.device, "rrf output", out_bytes, usage);
        let readback = buffer(
            &self.device,
            "rrf readback",
            out_bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        if let Some(e) = block_on(scope.pop()) {
            return Err(GpuError::Gpu { during: "allocating the frame", reason: e.to_string() });
        }
        Ok(GpuFrame { input: input_buffer, output, readback, len, stride_bytes, kind: input.kind })
    }

    /// Records per dispatch chunk: as many as one binding of the input and
    /// of the output may hold, a multiple of [`CHUNK_QUANTUM`].
    fn chunk(&self, stride_bytes: u64) -> u64 {
        let binding = self.limits.max_storage_buffer_binding_size;
        (binding / stride_bytes.max(OUTPUT_BYTES) / CHUNK_QUANTUM * CHUNK_QUANTUM).max(CHUNK_QUANTUM)
    }

    /// Evaluates an uploaded frame: pixels under `lights` (samples ignore
    /// `lights`: each has its own unit light). Results stay on the device
    /// until [`GpuRrf::read`].
    ///
    /// # Errors
    /// [`GpuError::Gpu`] when wgpu reports an error.
    pub fn dispatch(&self, frame: &GpuFrame, lights: &[PointLight]) -> Result<DispatchTiming, GpuError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("rrf") });
        let no_work = frame.len == 0 || (frame.kind == Kind::Pixels && lights.is_empty());
        let lights_buffer = (frame.kind == Kind::Pixels && !no_work).then(|| {
            self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("rrf lights"),
                contents: &lights_to_bytes(lights),
                usage: wgpu::BufferUsages::STORAGE,
            })
        });
        if no_work {
            encoder.clear_buffer(&frame.output, 0, None);
        } else {
            let pipeline = if frame.kind == Kind::Pixels { &self.pixels } else { &self.samples };
            let layout = pipeline.get_bind_group_layout(0);
            let chunk = self.chunk(frame.stride_bytes);
            let groups: Vec<wgpu::BindGroup> = (0..frame.len.div_ceil(chunk))
                .map(|c| {
                    let (start, n) = (c * chunk, chunk.min(frame.len - c * chunk));
                    let range = |buffer, offset, size| {
                        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer,
                            offset,
                            size: NonZeroU64::new(size),
                        })
                    };
                    let mut entries = vec![
                        wgpu::BindGroupEntry { binding: 0, resource: self.model_buffer.as_entire_binding() },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: range(&frame.input, start * frame.stride_bytes, n * frame.stride_bytes),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: range(&frame.output, start * OUTPUT_BYTES, n * OUTPUT_BYTES),
                        },
                    ];
                    if let Some(lights) = &lights_buffer {
                        entries.push(wgpu::BindGroupEntry { binding: 1, resource: lights.as_entire_binding() });
                    }
                    self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: None,
                        layout: &layout,
                        entries: &entries,
                    })
                })
                .collect();
            let timestamp_writes = self.timestamps.as_ref().map(|(set, _, _)| wgpu::ComputePassTimestampWrites {
                query_set: set,
                beginning_of_pass_write_index: Some(0),
                end_of_pass_write_index: Some(1),
            });
            {
                let mut pass =
                    encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("rrf"), timestamp_writes });
                pass.set_pipeline(pipeline);
                for (c, group) in groups.iter().enumerate() {
                    let n = chunk.min(frame.len - c as u64 * chunk);
                    let (x, y) = self.workgroups(n);
                    pass.set_bind_group(0, group, &[]);
                    pass.dispatch_workgroups(x, y, 1);
                }
            }
            if let Some((set, resolve, read)) = &self.timestamps {
                encoder.resolve_query_set(set, 0..2, resolve, 0);
                encoder.copy_buffer_to_buffer(resolve, 0, read, 0, 16);
            }
        }
        let start = Instant::now();
        self.queue.submit([encoder.finish()]);
        self.wait("waiting for the dispatch")?;
        let dispatch_wall = start.elapsed().as_secs_f64();
        if let Some(e) = block_on(scope.pop()) {
            return Err(GpuError::Gpu { during: "dispatching", reason: e.to_string() });
        }
        let gpu = match &self.timestamps {
            Some((_, _, read)) if !no_work => {
                let bytes = self.map_read(read)?;
                let tick = |k: usize| u64::from_le_bytes(bytes[8 * k..8 * k + 8].try_into().unwrap_or([0; 8]));
                let ticks = tick(1).saturating_sub(tick(0));
                Some(ticks as f64 * f64::from(self.queue.get_timestamp_period()) * 1e-9)
            }
            Some(_) => Some(0.0),
            None => None,
        };
        Ok(DispatchTiming { gpu, dispatch_wall })
    }

    /// Workgroups for `n` records, in two dimensions past the per-dimension
    /// limit.
    fn workgroups(&self, n: u64) -> (u32, u32) {
        let groups = n.div_ceil(u64::from(WORKGROUP));
        let max = u64::from(self.limits.max_compute_workgroups_per_dimension.max(1));
        let x = groups.min(max);
        (x as u32, groups.div_ceil(x.max(1)) as u32)
    }

    /// Reads a frame's results back.
    ///
    /// # Errors
    /// [`GpuError::Gpu`] when the copy or the mapping fails.
    pub fn read(&self, frame: &GpuFrame) -> Result<Vec<Vec3>, GpuError> {
        if frame.len == 0 {
            return Ok(Vec::new());
        }
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("rrf read") });
        encoder.copy_buffer_to_buffer(&frame.output, 0, &frame.readback, 0, frame.len * OUTPUT_BYTES);
        self.queue.submit([encoder.finish()]);
        let bytes = self.map_read(&frame.readback)?;
        let f = |k: usize| f32::from_le_bytes(bytes[4 * k..4 * k + 4].try_into().unwrap_or([0; 4]));
        Ok((0..frame.len()).map(|i| Vec3::new(f(4 * i), f(4 * i + 1), f(4 * i + 2))).collect())
    }

    fn wait(&self, during: &'static str) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| GpuError::Gpu { during, reason: e.to_string() })
    }

    /// Maps a `MAP_READ` buffer, copies its bytes and unmaps it.
    fn map_read(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        let (tx, rx) = mpsc::channel();
        buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait("reading back")?;
        let mapped = |reason: String| GpuError::Gpu { during: "mapping a buffer", reason };
        rx.recv().map_err(|e| mapped(e.to_string()))?.map_err(|e| mapped(e.to_string()))?;
        let bytes = buffer.slice(..).get_mapped_range().map_err(|e| mapped(e.to_string()))?.to_vec();
        buffer.unmap();
        Ok(bytes)
    }

    /// Upload, dispatch and read-back: for G-buffer pixels
    /// `Σ_k I_k ⊙ Φ(x_p, v, l_k, n, a)` under `lights` (0 without geometry
    /// or without a model for the pixel's object); for samples
    /// `Φ(x_p, v, l, n, a)` with each sample's `l` (`lights` unused).
    ///
    /// # Errors
    /// As [`GpuRrf::upload`], [`GpuRrf::dispatch`] and [`GpuRrf::read`].
    pub fn eval(&self, input: &GpuInput, lights: &[PointLight]) -> Result<(Vec<Vec3>, GpuTiming), GpuError> {
        let start = Instant::now();
        let frame = self.upload(input)?;
        let dispatch = self.dispatch(&frame, lights)?;
        let rgb = self.read(&frame)?;
        Ok((rgb, GpuTiming { dispatch, total_wall: start.elapsed().as_secs_f64() }))
    }

    /// `SceneRrf::eval` of every sample of a dataset on the GPU (one unit
    /// light per sample at its `l`; samples of objects without a model
    /// give 0).
    ///
    /// # Errors
    /// As [`GpuRrf::eval`].
    pub fn eval_dataset(&self, data: &Dataset) -> Result<Vec<Vec3>, GpuError> {
        let frame = self.upload(&GpuInput::from_dataset(data))?;
        self.dispatch(&frame, &[])?;
        self.read(&frame)
    }
}

fn buffer(device: &wgpu::Device, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rrf_core::{
        Layout, Rrf,
        model::{InputMask, Leaf, MinMax, Mlp},
        rrf_kdtree::Aabb,
    };

    fn model() -> SceneRrf {
        let layout = Layout::new(1).unwrap();
        let kept = vec![0, 1, 2, 6, 7, 8, 12];
        let n = Mlp::parameter_count(kept.len(), &[9, 5], 3);
        let params: Vec<f32> = (0..n).map(|i| (i as f32 * 0.71).sin()).collect();
        let leaf = Leaf::new(
            InputMask::new(layout.dim(), kept).unwrap(),
            MinMax::from_ranges(&[-1.0; 7], &[1.0; 7]).unwrap(),
            MinMax::from_ranges(&[0.0; 3], &[1.0, 2.0, 3.0]).unwrap(),
            Mlp::from_parameters(7, &[9, 5], 3, &params).unwrap(),
        )
        .unwrap();
        let bounds = Aabb::new(vec![-1.0; 13], vec![1.0; 13]).unwrap();
        SceneRrf::single(Rrf::single(layout, bounds, leaf).unwrap())
    }

    /// A device whose bindings hold 512 records and whose dispatches have
    /// at most 4 workgroups per dimension gives the same results as the
    /// CPU: the frame is split into chunks, each dispatched in 2-D.
    #[test]
    fn chunked_two_dimensional_dispatches_cover_every_record() {
        let model = model();
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let Ok(adapter) = block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())) else {
            // As the integration tests' `support::skip`.
            assert!(
                std::env::var_os("RRF_REQUIRE_GPU").is_none(),
                "RRF_REQUIRE_GPU is set, but there is no GPU adapter"
            );
            #[allow(clippy::print_stderr)]
            {
                eprintln!("SKIPPED: no GPU adapter");
            }
            return;
        };
        let mut input = GpuInput::samples(1);
        let mut cpu = Vec::new();
        for i in 0..1700 {
            let t = i as f32 / 1700.0;
            let (x_p, l) = (Vec3::new(t, 1.0 - t, 0.5), Vec3::new(-t, 0.3, t * t));
            input.push_sample(0, x_p, Vec3::Y, l, Vec3::Z, &[t - 0.5]);
            cpu.push(model.eval(0, x_p, Vec3::Y, l, Vec3::Z, &[t - 0.5]).unwrap());
        }
        let stride = 4 * input.stride() as u64;
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: 512 * stride,
            max_compute_workgroups_per_dimension: 4,
            ..adapter.limits()
        };
        let (device, queue) = open_device_with_limits(&adapter, limits).unwrap();
        let gpu = GpuRrf::new(&device, &queue, &model, Tanh::Fast).unwrap();
        assert_eq!(gpu.chunk(stride), 512);
        assert_eq!(gpu.workgroups(512), (4, 2));
        let (rgb, _) = gpu.eval(&input, &[]).unwrap();
        let agreement = crate::compare(&rgb, &cpu);
        assert_eq!(agreement.compared, 1700);
        assert!(agreement.within(crate::RELATIVE_TOLERANCE), "{agreement:?}");
    }
}
