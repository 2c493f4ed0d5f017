//! The GPU's camera sample positions, for checking them against the CPU's.

use wgpu::util::DeviceExt;

use super::GpuRenderer;
use super::device::Output;
use super::shader;
use crate::{Error, Result};

impl GpuRenderer {
    /// The sample positions the GPU computes for `samples` samples in each of `pixels`
    /// (row-major pixel indices), in order: for checking them against the CPU's sample
    /// positions.
    pub fn sample_offsets(&self, pixels: &[u32], samples: u32) -> Result<Vec<(f32, f32)>> {
        // The shader's cycle walks end only for the sample counts of the format (its loops
        // are compiled without wgpu's loop counter, see trusted_module).
        let max = crate::scene::limits::MAX_SAMPLES;
        if !(1..=max).contains(&samples) {
            return Err(Error::Invalid(format!(
                "samples must be in 1..={max}, got {samples}"
            )));
        }
        let n = u32::try_from(pixels.len())
            .ok()
            .and_then(|p| p.checked_mul(samples))
            .ok_or_else(|| Error::Invalid("too many sample positions asked for".into()))?;
        let pipeline = {
            let mut slot = self
                .samples_pipeline
                .lock()
                .map_err(|_| Error::Gpu("pipeline cache poisoned".into()))?;
            if slot.is_none() {
                *slot = Some(self.compile("samples", shader::samples_source())?);
            }
            slot.clone()
                .ok_or_else(|| Error::Gpu("no pipeline".into()))?
        };
        if n == 0 {
            return Ok(Vec::new());
        }
        let query = [pixels.len() as u32, samples, 0, 0];
        let query_buf = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("query"),
                contents: bytemuck::cast_slice(&query),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let pixel_buf = self.storage("pixels", pixels)?;
        let bytes = n as u64 * 8;
        let out = Output::new(&self.device, "positions", bytes);
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("samples"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: query_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: pixel_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: out.buffer.as_entire_binding(),
                },
            ],
        });
        let index = self.submit(&pipeline, &bind_group, [n.div_ceil(64), 1], &out, bytes);
        let words: Vec<u32> = self.collect(&out.staging, bytes, index)?;
        Ok(words
            .chunks_exact(2)
            .map(|w| (f32::from_bits(w[0]), f32::from_bits(w[1])))
            .collect())
    }
}
