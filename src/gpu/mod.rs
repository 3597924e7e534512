//! The GPU path (SPEC §8, cargo feature `gpu`): the WGSL kernel `kernels/q_values.wgsl`
//! evaluates the Q-values of a batch of states for every module, joint and action through
//! wgpu, from the same weight layout as the CPU path (uploaded once, updated by cell range).
//! `cmac::CpuQ` is the CPU implementation behind the same interface ([`QSource`]); the two agree to 1e-5 relative, and bit for
//! bit on a software adapter, which runs the same f32 additions in the same order
//! (`tests/it/gpu.rs` asserts both).
//!
//! Without an adapter, [`GpuQ::new`] fails with one line that names the adapters tried.

use std::ops::Range;

use crate::cmac::index::LaneEncoder;
use crate::cmac::table::{Cell, STRIDE};
use crate::cmac::{QSource, QTable};

pub use crate::cmac::OUT_STRIDE;

/// Why the GPU path cannot run: one line.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter{wanted}: tried {tried}; install a Vulkan driver (Debian: mesa-vulkan-drivers) or the cpu backend")]
    NoAdapter { wanted: String, tried: String },
    #[error("the GPU adapter {adapter} refused a device: {message}")]
    Device { adapter: String, message: String },
    #[error("GPU readback failed: {0}")]
    Readback(String),
}

/// The kernel's uniform parameters (matches `Params` in the WGSL).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    lo: [f32; 4],
    inv_width: [f32; 4],
    n_states: u32,
    modules: u32,
    _pad: [u32; 2],
}

/// Most output bytes one dispatch writes; larger batches are split.
const MAX_OUT_BYTES: u64 = 64 << 20;
const WORKGROUP: u32 = 64;
const MAX_GROUPS_X: u32 = 65_535;

/// A device with the Q-value kernel and one learner's weights on it.
pub struct GpuQ {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    weights: wgpu::Buffer,
    modules: usize,
    lo: [f32; 4],
    inv_width: [f32; 4],
    adapter: String,
    /// Fill the output with NaN before every dispatch (tests: an unwritten element fails).
    pub poison: bool,
}

impl GpuQ {
    /// Opens wgpu's default adapter (or the first whose name contains `CQLARM_GPU_ADAPTER`),
    /// builds the kernel and uploads `table`.
    pub fn new(encoder: &LaneEncoder, table: &QTable) -> Result<Self, GpuError> {
        let wanted = std::env::var("CQLARM_GPU_ADAPTER").ok().filter(|w| !w.is_empty());
        Self::with_adapter(encoder, table, wanted.as_deref())
    }

    /// The same with the adapter chosen by a substring of its name (`None`: wgpu's default).
    pub fn with_adapter(encoder: &LaneEncoder, table: &QTable, wanted: Option<&str>) -> Result<Self, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let describe = |a: &wgpu::Adapter| {
            let i = a.get_info();
            format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
        };
        let tried =
            if adapters.is_empty() { "none found".to_string() } else { adapters.iter().map(describe).collect::<Vec<_>>().join(", ") };
        let adapter = match wanted {
            Some(w) => adapters.into_iter().find(|a| a.get_info().name.to_lowercase().contains(&w.to_lowercase())),
            None => pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                ..Default::default()
            }))
            .ok(),
        }
        .ok_or_else(|| GpuError::NoAdapter { wanted: wanted.map(|w| format!(" named like \"{w}\"")).unwrap_or_default(), tried })?;
        let name = describe(&adapter);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("cqlarm"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| GpuError::Device { adapter: name.clone(), message: e.to_string() })?;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("q_values.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../kernels/q_values.wgsl").into()),
        });
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
            count: None,
        };
        let storage = |read_only| wgpu::BufferBindingType::Storage { read_only };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("q_values"),
            entries: &[
                entry(0, wgpu::BufferBindingType::Uniform),
                entry(1, storage(true)),
                entry(2, storage(true)),
                entry(3, storage(false)),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("q_values"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("q_values"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("q_values"),
            compilation_options: Default::default(),
            cache: None,
        });
        let weights = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("weights"),
            size: std::mem::size_of_val(table.as_slice()) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (lo, inv_width) = encoder.constants();
        let mut gpu =
            GpuQ { device, queue, pipeline, layout, weights, modules: table.modules(), lo, inv_width, adapter: name, poison: false };
        gpu.update(table, 0..table.as_slice().len());
        Ok(gpu)
    }

    /// The adapter in use, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)".
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    /// Uploads the cells `cells` (indices into `table.as_slice()`) — all of them after a
    /// checkpoint is loaded, only those a learning step touched afterwards.
    pub fn update(&mut self, table: &QTable, cells: Range<usize>) {
        assert_eq!(table.modules(), self.modules, "the table's module count is fixed at upload");
        let bytes = bytemuck::cast_slice::<_, u8>(cells_as_floats(&table.as_slice()[cells.clone()]));
        self.queue.write_buffer(&self.weights, (cells.start * std::mem::size_of::<Cell>()) as u64, bytes);
    }

    /// The Q-values of every state for every module, joint and action, in the layout of
    /// [`crate::cmac::q_values_batch`], its CPU twin.
    pub fn q_values(&mut self, states: &[[f32; 4]]) -> Result<Vec<f32>, GpuError> {
        let per_state = (self.modules * 2 * OUT_STRIDE * 4) as u64;
        let chunk = (MAX_OUT_BYTES / per_state).max(1) as usize;
        let mut out = Vec::with_capacity(states.len() * self.modules * 2 * OUT_STRIDE);
        for part in states.chunks(chunk) {
            out.extend(self.dispatch(part)?);
        }
        Ok(out)
    }

    fn dispatch(&mut self, states: &[[f32; 4]]) -> Result<Vec<f32>, GpuError> {
        use wgpu::util::DeviceExt;
        let d = &self.device;
        let params =
            Params { lo: self.lo, inv_width: self.inv_width, n_states: states.len() as u32, modules: self.modules as u32, _pad: [0; 2] };
        let params = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let input = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("states"),
            contents: bytemuck::cast_slice(states),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let floats = states.len() * self.modules * 2 * OUT_STRIDE;
        let size = (floats * 4) as u64;
        let output = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("q"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if self.poison {
            self.queue.write_buffer(&output, 0, bytemuck::cast_slice(&vec![f32::NAN; floats]));
        }
        let readback = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("q_values"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: input.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: self.weights.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: output.as_entire_binding() },
            ],
        });
        let invocations = (states.len() * self.modules * 2) as u32;
        let groups = invocations.div_ceil(WORKGROUP);
        let (gx, gy) = (groups.min(MAX_GROUPS_X), groups.div_ceil(MAX_GROUPS_X));
        let mut encoder = d.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("q_values") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("q_values"), timestamp_writes: None });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, size);
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        d.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Readback(e.to_string()))?;
        rx.recv().map_err(|e| GpuError::Readback(e.to_string()))?.map_err(|e| GpuError::Readback(e.to_string()))?;
        let view = readback.get_mapped_range(..).map_err(|e| GpuError::Readback(e.to_string()))?;
        let out = bytemuck::cast_slice::<u8, f32>(&view).to_vec();
        drop(view);
        readback.unmap();
        Ok(out)
    }
}

fn cells_as_floats(cells: &[Cell]) -> &[f32] {
    // SAFETY: `Cell` is `repr(C)` holding `[f32; 16]`, 64 bytes with no padding.
    unsafe { std::slice::from_raw_parts(cells.as_ptr() as *const f32, cells.len() * STRIDE) }
}

impl QSource for GpuQ {
    type Error = GpuError;

    fn load(&mut self, table: &QTable) -> Result<(), GpuError> {
        self.update(table, 0..table.as_slice().len());
        Ok(())
    }

    fn q_values(&mut self, _: &QTable, states: &[[f32; 4]], out: &mut Vec<f32>) -> Result<(), GpuError> {
        *out = GpuQ::q_values(self, states)?;
        Ok(())
    }
}
