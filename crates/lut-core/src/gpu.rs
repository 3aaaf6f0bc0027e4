//! [`GpuRemapper`]: [`remap`](crate::remap) on the GPU through wgpu (the `gpu` feature), for
//! 8-bit photos. The map is built on the CPU as always; the GPU samples the photo through it
//! with the CPU path's arithmetic (`remap.wgsl`), so the two agree within one grey level
//! (bilinear is the same fixed-point computation, bit for bit inside the photo).

use crate::error::{Error, Result};
use crate::map::Map;
use crate::remap::{Image, Interpolation, RemapOptions};
use image::Pixel;
use wgpu::util::DeviceExt;

/// Invocations of a workgroup in `remap.wgsl`; each writes four output pixels.
const WORKGROUP: u32 = 64;

/// The most workgroups a dispatch has along one dimension (WebGPU's limit); more are laid out
/// in rows of this many.
const MAX_GROUPS: u32 = 65_535;

/// A GPU device ready to remap photos. Create it once and reuse it: creating it starts the
/// driver and compiles the shader. It may be shared between threads.
#[derive(Debug)]
pub struct GpuRemapper {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    adapter: wgpu::AdapterInfo,
    max_buffer: u64,
}

/// The uniforms of `remap.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    source_width: u32,
    source_height: u32,
    pixels: u32,
    channels: u32,
    interpolation: u32,
    fill: u32,
    _pad: [u32; 2],
}

impl GpuRemapper {
    /// Opens the first Vulkan, Metal or DX12 adapter wgpu finds (the `WGPU_BACKEND` and
    /// `WGPU_ADAPTER_NAME` environment variables choose another, OpenGL included; Mesa's
    /// lavapipe counts, as a software Vulkan driver). Fails, saying why, when there is none.
    pub fn new() -> Result<Self> {
        // Vulkan, Metal or DX12 unless WGPU_BACKEND says otherwise (e.g. `gl`): probing OpenGL
        // on a machine without a display prints errors of its own.
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
        descriptor.backends = wgpu::Backends::PRIMARY;
        let instance = wgpu::Instance::new(descriptor.with_env());
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
            &instance, None,
        ))
        .map_err(|e| Error::Gpu(format!("no GPU adapter: {e}")))?;
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("lut-core remap"),
            // As large buffers as the adapter allows: a 12 MP map is about 100 MB.
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("cannot open {}: {e}", adapter.get_info().name)))?;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("lut-core remap"),
            source: wgpu::ShaderSource::Wgsl(include_str!("remap.wgsl").into()),
        });
        let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lut-core remap"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage(1, true),
                storage(2, true),
                storage(3, false),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lut-core remap"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("lut-core remap"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache: None,
        });
        Ok(GpuRemapper {
            max_buffer: limits
                .max_buffer_size
                .min(limits.max_storage_buffer_binding_size),
            adapter: adapter.get_info(),
            device,
            queue,
            pipeline,
            layout,
        })
    }

    /// The adapter's name and backend, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)".
    pub fn adapter_name(&self) -> String {
        format!("{} ({:?})", self.adapter.name, self.adapter.backend)
    }

    /// Resamples the 8-bit `source` (gray, gray+alpha, RGB or RGBA) through `map`, as
    /// [`remap`](crate::remap) does on the CPU.
    pub fn remap<P>(
        &self,
        source: &Image<P>,
        map: &Map,
        options: &RemapOptions<P>,
    ) -> Result<Image<P>>
    where
        P: Pixel<Subpixel = u8>,
    {
        let channels = usize::from(P::CHANNEL_COUNT);
        if !(1..=4).contains(&channels) {
            return Err(Error::Gpu(format!(
                "the GPU path takes 1 to 4 channels, not {channels}"
            )));
        }
        map.check_photo(source.width(), source.height())?;
        let (width, height) = map.size();
        let pixels = width as usize * height as usize;
        if pixels == 0 {
            // Nothing to draw (wgpu refuses empty buffers).
            return Ok(Image::<P>::new(width, height));
        }
        let Ok(pixel_count) = u32::try_from(pixels) else {
            return Err(Error::Gpu(format!("a {width}x{height} map is too large")));
        };
        // The output in whole words of four pixels each.
        let quads = pixels.div_ceil(4);
        let output_size = (quads * channels * 4) as u64;
        let largest = (pixels as u64 * 8).max(source.as_raw().len() as u64);
        if largest > self.max_buffer {
            return Err(Error::Gpu(format!(
                "a {width}x{height} map from a {}x{} photo needs {} MB buffers; {} takes at most {} MB",
                source.width(),
                source.height(),
                largest >> 20,
                self.adapter.name,
                self.max_buffer >> 20
            )));
        }
        let fill = options
            .fill
            .channels()
            .iter()
            .enumerate()
            .fold(0u32, |word, (k, &v)| word | u32::from(v) << (8 * k));
        let params = Params {
            source_width: source.width(),
            source_height: source.height(),
            pixels: pixel_count,
            channels: channels as u32,
            interpolation: match options.interpolation {
                Interpolation::Nearest => 0,
                Interpolation::Bilinear => 1,
                _ => 2,
            },
            fill,
            _pad: [0; 2],
        };
        let init = |label, contents: &[u8], usage| {
            self.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage,
                })
        };
        // The photo's and the map's own bytes (padded to whole words by wgpu).
        let uniforms = init(
            "params",
            bytemuck::bytes_of(&params),
            wgpu::BufferUsages::UNIFORM,
        );
        let photo = init("photo", source.as_raw(), wgpu::BufferUsages::STORAGE);
        let map_buffer = init(
            "map",
            bytemuck::cast_slice(map.positions()),
            wgpu::BufferUsages::STORAGE,
        );
        let output = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("output"),
            size: output_size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: output_size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lut-core remap"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: photo.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: map_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: output.as_entire_binding(),
                },
            ],
        });
        let groups = (quads as u32).div_ceil(WORKGROUP);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(groups.min(MAX_GROUPS), groups.div_ceil(MAX_GROUPS), 1);
        }
        encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, output_size);
        self.queue.submit([encoder.finish()]);
        let (sender, receiver) = std::sync::mpsc::channel();
        readback.map_async(wgpu::MapMode::Read, .., move |result| {
            // The receiver waits below; it cannot be gone.
            let _ = sender.send(result);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("{}: {e}", self.adapter.name)))?;
        receiver
            .recv()
            .map_err(|e| Error::Gpu(e.to_string()))?
            .map_err(|e| Error::Gpu(format!("cannot read the result back: {e}")))?;
        let words = readback
            .get_mapped_range(..)
            .map_err(|e| Error::Gpu(format!("cannot read the result back: {e}")))?;
        let data = words[..pixels * channels].to_vec();
        drop(words);
        readback.unmap();
        Image::<P>::from_raw(width, height, data)
            .ok_or_else(|| Error::Gpu("the result has the wrong size".into()))
    }
}
