//! What the probes share: one workgroup of a compute pipeline, dispatched and waited for.

/// Binds `buffers` to bindings 0, 1, ... of group 0, dispatches one workgroup of `pipeline`,
/// records `then` after the pass (a copy out, say) and submits; [`wait`] waits for it.
pub fn one_workgroup(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    pipeline: &wgpu::ComputePipeline,
    buffers: &[&wgpu::Buffer],
    then: impl FnOnce(&mut wgpu::CommandEncoder),
) {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    then(&mut enc);
    queue.submit([enc.finish()]);
}

/// Waits for everything submitted to `device` (and the mappings asked for) to finish.
pub fn wait(device: &wgpu::Device) {
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .expect("the dispatch");
}
