//! The device and its pipelines: opening the adapter, compiling shaders into cached pipelines,
//! creating buffers within the device's limits, submitting a dispatch and reading its output
//! back, and turning wgpu's errors and a lost device into [`Error`]s.

use std::time::Duration;

use wgpu::util::DeviceExt;

use super::GpuRenderer;
use super::key::ShaderKey;
use super::layout::Packed;
use super::shader;
use crate::{Error, Result};

impl GpuRenderer {
    pub(super) fn check(&self, what: &str) -> Result<()> {
        if let Some(reason) = self.lost.lock().ok().and_then(|l| l.clone()) {
            return Err(Error::Gpu(format!(
                "the GPU device was lost during {what} ({reason})"
            )));
        }
        let errors: Vec<String> = self
            .errors
            .lock()
            .map(|mut e| std::mem::take(&mut *e))
            .unwrap_or_default();
        if let Some(first) = errors.first() {
            return Err(Error::Gpu(format!(
                "{what} failed: {}",
                first.lines().collect::<Vec<_>>().join(" ")
            )));
        }
        Ok(())
    }

    pub(super) fn compile(&self, label: &str, source: String) -> Result<wgpu::ComputePipeline> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = trusted_module(
            &self.device,
            wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            },
        );
        let pipeline = self
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "compiling the {label} shader failed: {e}"
            )));
        }
        self.check("shader compilation")?;
        Ok(pipeline)
    }

    /// The pipeline of `key` from the cache, or compiled for `packed` (and cached), with the
    /// time compiling it took (zero from the cache).
    pub(super) fn trace_pipeline(
        &self,
        key: &ShaderKey,
        packed: &Packed,
    ) -> Result<(wgpu::ComputePipeline, Duration)> {
        if let Some(p) = self.pipelines.lock().ok().and_then(|m| m.get(key).cloned()) {
            return Ok((p, Duration::ZERO));
        }
        let start = std::time::Instant::now();
        let composed = shader::compose_trace(key, Some(packed)).map_err(Error::Gpu)?;
        let pipeline = self
            .compile("trace", composed.source.clone())
            .map_err(|e| match shader::locate_error(&composed) {
                Some(at) => Error::Gpu(format!("{e} (first error at {at})")),
                None => e,
            })?;
        if let Ok(mut m) = self.pipelines.lock() {
            m.insert(*key, pipeline.clone());
        }
        Ok((pipeline, start.elapsed()))
    }

    pub(super) fn storage<T: bytemuck::Pod>(
        &self,
        label: &str,
        data: &[T],
    ) -> Result<wgpu::Buffer> {
        self.storage_bytes(label, bytemuck::cast_slice(data))
    }

    /// A storage buffer holding `bytes`, refused (naming `label`) past the device's limits.
    pub(super) fn storage_bytes(&self, label: &str, bytes: &[u8]) -> Result<wgpu::Buffer> {
        let limits = self.device.limits();
        if bytes.len() as u64 > limits.max_storage_buffer_binding_size
            || bytes.len() as u64 > limits.max_buffer_size
        {
            return Err(Error::Limits(format!(
                "the scene's {label} take {} bytes, more than this GPU's storage-buffer limit of {} bytes ({})",
                bytes.len(),
                limits
                    .max_storage_buffer_binding_size
                    .min(limits.max_buffer_size),
                self.info.name
            )));
        }
        Ok(self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::STORAGE,
            }))
    }

    /// A buffer of resume records, written and read only by the shader.
    pub(super) fn records_buffer(&self, size: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("resume records"),
            size,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    }

    /// Submits one dispatch of `groups` workgroups and the copy of the first `len` bytes of
    /// its output to the mappable buffer, which it starts mapping; see [`Self::collect`].
    pub(super) fn submit(
        &self,
        pipeline: &wgpu::ComputePipeline,
        bind_group: &wgpu::BindGroup,
        groups: [u32; 2],
        out: &Output,
        len: u64,
    ) -> wgpu::SubmissionIndex {
        self.submit_copying(pipeline, bind_group, groups, Some((out, len)))
    }

    /// Submits one dispatch of `groups` workgroups, followed by the copy of `copy`'s first
    /// bytes to its mappable buffer if given.
    fn submit_copying(
        &self,
        pipeline: &wgpu::ComputePipeline,
        bind_group: &wgpu::BindGroup,
        groups: [u32; 2],
        copy: Option<(&Output, u64)>,
    ) -> wgpu::SubmissionIndex {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.dispatch_workgroups(groups[0], groups[1], 1);
        }
        if let Some((out, len)) = copy {
            encoder.copy_buffer_to_buffer(&out.buffer, 0, &out.staging, 0, len);
        }
        self.queue.submit([encoder.finish()])
    }

    /// The driver's own compilation of `pipeline`, made for `key`, timed: llvmpipe (lavapipe)
    /// compiles a pipeline's code when it is first dispatched, not when wgpu creates it, so
    /// the first render's first dispatch would otherwise count seconds of compiling as
    /// tracing. The first time a pipeline is used, one workgroup is dispatched over an empty
    /// tile (`params` with tile_w = tile_h = 0: every invocation returns at its first
    /// statement) and waited for; later renders find it warm and spend nothing.
    pub(super) fn warm_up(
        &self,
        pipeline: &wgpu::ComputePipeline,
        key: &ShaderKey,
        bind_group: &wgpu::BindGroup,
        params: (&wgpu::Buffer, &super::layout::Params),
    ) -> Result<Duration> {
        if self.warmed.lock().map(|w| w.contains(key)).unwrap_or(false) {
            return Ok(Duration::ZERO);
        }
        let start = std::time::Instant::now();
        let empty = super::layout::Params {
            tile_w: 0,
            tile_h: 0,
            ..*params.1
        };
        self.queue
            .write_buffer(params.0, 0, bytemuck::bytes_of(&empty));
        let index = self.submit_copying(pipeline, bind_group, [1, 1], None);
        self.wait(index, "compiling the shader")?;
        if let Ok(mut w) = self.warmed.lock() {
            w.insert(*key);
        }
        Ok(start.elapsed())
    }

    /// Waits for submission `index`, made for `what` (in the error's words).
    pub(super) fn wait(&self, index: wgpu::SubmissionIndex, what: &str) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| {
                // A lost device shows up here first; say so rather than what wgpu says.
                self.check(what).err().unwrap_or_else(|| {
                    Error::Gpu(format!(
                        "the GPU device was lost or stopped answering during {what}: {e}"
                    ))
                })
            })?;
        self.check(what)
    }

    /// Waits for submission `index`, then maps `len` bytes of `buf` and copies them out.
    pub(super) fn collect<T: bytemuck::Pod>(
        &self,
        buf: &wgpu::Buffer,
        len: u64,
        index: wgpu::SubmissionIndex,
    ) -> Result<Vec<T>> {
        let slice = buf.slice(0..len);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait(index, "rendering")?;
        match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(Error::Gpu(format!("reading the image back failed: {e}"))),
            Err(_) => return Err(Error::Gpu("reading the image back timed out".into())),
        }
        let words = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("reading the image back failed: {e}")))?;
            bytemuck::pod_collect_to_vec::<u8, T>(&view)
        };
        buf.unmap();
        Ok(words)
    }
}

/// A storage buffer a shader writes and the mappable buffer it is copied to for reading.
pub(super) struct Output {
    pub(super) buffer: wgpu::Buffer,
    pub(super) staging: wgpu::Buffer,
}

impl Output {
    pub(super) fn new(device: &wgpu::Device, label: &str, size: u64) -> Output {
        let make = |usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        Output {
            buffer: make(wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC),
            staging: make(wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST),
        }
    }
}

/// A shader module of ours, compiled without the loop counter that wgpu otherwise adds to every
/// loop (`force_loop_bounding`; measured: 2-7% of the GPU time on the mesh bench, 5 ms of the
/// Cornell box's shader compilation), every other check kept (bounds checks off measured no
/// faster).
#[allow(unsafe_code)]
fn trusted_module(
    device: &wgpu::Device,
    desc: wgpu::ShaderModuleDescriptor<'_>,
) -> wgpu::ShaderModule {
    let mut checks = wgpu::ShaderRuntimeChecks::checked();
    checks.force_loop_bounding = false;
    // SAFETY: wgpu requires that no loop of the shader runs for ever. Every loop of the trace
    // shader pays from a finite budget before each iteration (src/gpu/budget.rs; checked in
    // naga's IR by tests/shader_structure.rs) or is bounded: the stack copies by the stack
    // sizes, the sample grid's and cycle walks' loops for sample counts of 1..=4096 (the
    // scene's, validated by pack; sample_offsets checks its own) and indices below them.
    unsafe { device.create_shader_module_trusted(desc, checks) }
}

/// The device of `adapter` (described by `info`), with every limit it offers as `adjust`
/// leaves them, and ray queries where it has them (then true).
pub(super) fn open_device(
    adapter: &wgpu::Adapter,
    info: &wgpu::AdapterInfo,
    adjust: impl FnOnce(wgpu::Limits) -> wgpu::Limits,
) -> Result<(wgpu::Device, wgpu::Queue, bool)> {
    // Ray queries wherever the adapter has them (wgpu marks them experimental); only the
    // renders that take the hardware traversal use them.
    let ray_queries = adapter
        .features()
        .contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY);
    let (required_features, experimental_features) = if ray_queries {
        // SAFETY: wgpu asks the caller to accept that its experimental ray-query API may
        // have bugs. The project uses it only through src/gpu/accel.rs (structures built
        // from validated, finite boxes) and rq_query in ray_query.wgsl, and every hardware
        // render is checked like any other (ray counts, lost rays, parity tests).
        #[allow(unsafe_code)]
        let token = unsafe { wgpu::ExperimentalFeatures::enabled() };
        (wgpu::Features::EXPERIMENTAL_RAY_QUERY, token)
    } else {
        (
            wgpu::Features::empty(),
            wgpu::ExperimentalFeatures::disabled(),
        )
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("whitted"),
        required_features,
        // Everything the adapter offers: large scenes need its full storage-buffer size,
        // and the hardware traversal its acceleration-structure limits (0 by default).
        required_limits: adjust(adapter.limits()),
        experimental_features,
        ..Default::default()
    }))
    .map_err(|e| Error::Gpu(format!("could not open the device of {}: {e}", info.name)))?;
    Ok((device, queue, ray_queries))
}
