//! Finding out whether a GPU adapter is there before starting Bevy's renderer, which panics
//! without one.

use wgpu::{Backends, Instance, InstanceDescriptor, RequestAdapterOptions};

/// The adapter Bevy's renderer would pick.
#[derive(Clone, Debug)]
pub struct GpuAdapter {
    pub name: String,
    pub backend: String,
    /// True for a software rasteriser such as lavapipe (llvmpipe).
    pub is_cpu: bool,
}

/// The adapter that Bevy would render with, on the backends `WGPU_BACKEND` names (as Bevy
/// reads it), or `None` where there is none.
pub fn gpu_adapter() -> Option<GpuAdapter> {
    let backends = Backends::from_env().unwrap_or(Backends::all());
    let instance = Instance::new(InstanceDescriptor {
        backends,
        ..InstanceDescriptor::new_without_display_handle()
    });
    let adapter =
        bevy::tasks::block_on(instance.request_adapter(&RequestAdapterOptions::default())).ok()?;
    let info = adapter.get_info();
    Some(GpuAdapter {
        name: info.name,
        backend: format!("{:?}", info.backend),
        is_cpu: info.device_type == wgpu::DeviceType::Cpu,
    })
}
