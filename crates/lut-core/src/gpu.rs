//! The GPU path through wgpu (the `gpu` feature), for 8-bit photos:
//!
//! - [`GpuRemapper`]: [`remap`](crate::remap) on the GPU through a map built on the CPU, with
//!   the CPU path's arithmetic (`remap.wgsl`), so the two agree within one grey level
//!   (bilinear is the same fixed-point computation, bit for bit inside the photo);
//! - [`GpuCorrector`]: map and remap on the GPU, from the stored table and any view the
//!   shaders know ([`View::shader_view`]): the table is uploaded once, and each photo needs
//!   only its own upload and the view's uniforms, so a view can change frame by frame.

use crate::error::{Error, Result};
use crate::map::Map;
use crate::remap::{Image, Interpolation, RemapOptions};
use crate::shader::{AREA_WGSL, TABLE_WGSL};
use crate::table::Table;
use crate::views::View;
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
    /// Remap through a map's positions (`remap.wgsl` + `map_input.wgsl`).
    remap: Pipeline,
    /// Remap through a view and a table (`remap.wgsl` + `table.wgsl` + `view_input.wgsl`).
    correct: Pipeline,
    /// The positions of a view through a table, its `map_main`.
    map: Pipeline,
    adapter: wgpu::AdapterInfo,
    max_buffer: u64,
    max_texture: u32,
}

#[derive(Debug)]
struct Pipeline {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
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
    width: u32,
    _pad: u32,
}

/// What one binding of the shaders is (the numbers are those of the WGSL files).
#[derive(Clone, Copy)]
enum Binding {
    Uniform(u32),
    Storage(u32, bool),
    Texture(u32),
}

impl Binding {
    fn entry(self) -> wgpu::BindGroupLayoutEntry {
        let (binding, ty) = match self {
            Binding::Uniform(b) => (
                b,
                wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
            ),
            Binding::Storage(b, read_only) => (
                b,
                wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
            ),
            Binding::Texture(b) => (
                b,
                wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
            ),
        };
        wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        }
    }
}

impl Pipeline {
    fn new(
        device: &wgpu::Device,
        label: &str,
        source: &str,
        entry_point: &str,
        bindings: &[Binding],
    ) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let entries: Vec<_> = bindings.iter().map(|b| b.entry()).collect();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(entry_point),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache: None,
        });
        Pipeline { pipeline, layout }
    }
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
        let remap_wgsl = include_str!("shader/remap.wgsl");
        let remap = Pipeline::new(
            &device,
            "lut-core remap",
            &[remap_wgsl, AREA_WGSL, include_str!("shader/map_input.wgsl")].concat(),
            "main",
            &[
                Binding::Uniform(0),
                Binding::Storage(1, true),
                Binding::Storage(2, true),
                Binding::Storage(3, false),
                Binding::Storage(6, true),
            ],
        );
        let view_wgsl = [
            remap_wgsl,
            AREA_WGSL,
            TABLE_WGSL,
            include_str!("shader/view_input.wgsl"),
        ]
        .concat();
        let correct = Pipeline::new(
            &device,
            "lut-core correct",
            &view_wgsl,
            "main",
            &[
                Binding::Uniform(0),
                Binding::Storage(1, true),
                Binding::Uniform(2),
                Binding::Storage(3, false),
                Binding::Uniform(4),
                Binding::Texture(5),
                Binding::Storage(6, true),
            ],
        );
        let map = Pipeline::new(
            &device,
            "lut-core map",
            &view_wgsl,
            "map_main",
            &[
                Binding::Uniform(0),
                Binding::Uniform(2),
                Binding::Storage(3, false),
                Binding::Uniform(4),
                Binding::Texture(5),
            ],
        );
        Ok(GpuRemapper {
            max_buffer: limits
                .max_buffer_size
                .min(limits.max_storage_buffer_binding_size),
            max_texture: limits.max_texture_dimension_2d,
            adapter: adapter.get_info(),
            device,
            queue,
            remap,
            correct,
            map,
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
        map.check_photo(source.width(), source.height())?;
        let (width, height) = map.size();
        let job = self.job(source, Some(map), (width, height), options)?;
        let Some(job) = job else {
            // Nothing to draw (wgpu refuses empty buffers).
            return Ok(Image::<P>::new(width, height));
        };
        self.check_size(
            job.pixels as u64 * 8,
            format_args!("a {width}x{height} map"),
        )?;
        let map_buffer = self.buffer(
            "map",
            bytemuck::cast_slice(map.positions()),
            wgpu::BufferUsages::STORAGE,
        );
        let bytes = self.run(
            &self.remap,
            &[
                (0, job.params.as_entire_binding()),
                (1, job.photo.as_entire_binding()),
                (2, map_buffer.as_entire_binding()),
                (3, job.output.as_entire_binding()),
                (6, job.pyramid.as_entire_binding()),
            ],
            job.quads,
            &job.output,
        )?;
        job.image(bytes)
    }

    /// A corrector for photos of `width x height` taken through the lens of `table`: uploads
    /// the table (scaled to the photo's size, see [`Table::for_image_size`]) once, for any
    /// number of photos and views.
    pub fn corrector(&self, table: &Table, width: u32, height: u32) -> Result<GpuCorrector<'_>> {
        let table = match table.image_size() {
            Some(_) => table.for_image_size(width, height)?,
            None => table.clone(),
        };
        let shader = table.shader_table();
        let (texture_width, texture_height) = shader.texture_size;
        if texture_width.max(texture_height) > self.max_texture {
            return Err(Error::Gpu(format!(
                "the table's texture is {texture_width}x{texture_height}; {} takes textures of \
                 at most {} a side",
                self.adapter.name, self.max_texture
            )));
        }
        let uniforms = self.buffer(
            "table",
            bytemuck::bytes_of(&shader.uniforms),
            wgpu::BufferUsages::UNIFORM,
        );
        let size = wgpu::Extent3d {
            width: texture_width,
            height: texture_height,
            depth_or_array_layers: 1,
        };
        let grid = self.device.create_texture_with_data(
            &self.queue,
            &wgpu::TextureDescriptor {
                label: Some("table grid"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rg32Float,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            bytemuck::cast_slice(&shader.texels),
        );
        Ok(GpuCorrector {
            gpu: self,
            photo: (width, height),
            uniforms,
            grid: grid.create_view(&wgpu::TextureViewDescriptor::default()),
        })
    }

    /// The parts of a remap of `source` into a `width x height` output common to both
    /// pipelines: the uniforms, the photo, its pyramid (for area sampling: the levels `map`
    /// needs, or all of them) and the output buffers. `None` for an empty output.
    fn job<P>(
        &self,
        source: &Image<P>,
        map: Option<&Map>,
        (width, height): (u32, u32),
        options: &RemapOptions<P>,
    ) -> Result<Option<Job<P>>>
    where
        P: Pixel<Subpixel = u8>,
    {
        let channels = usize::from(P::CHANNEL_COUNT);
        if !(1..=4).contains(&channels) {
            return Err(Error::Gpu(format!(
                "the GPU path takes 1 to 4 channels, not {channels}"
            )));
        }
        let pixels = width as usize * height as usize;
        if pixels == 0 {
            return Ok(None);
        }
        let Ok(pixel_count) = u32::try_from(pixels) else {
            return Err(Error::Gpu(format!(
                "a {width}x{height} output is too large"
            )));
        };
        self.check_size(
            source.as_raw().len() as u64,
            format_args!("a {}x{} photo", source.width(), source.height()),
        )?;
        // The output in whole words of four pixels each.
        let quads = pixels.div_ceil(4) as u32;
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
            interpolation: interpolation_code(options.interpolation),
            fill,
            width,
            _pad: 0,
        };
        let pyramid = match options.interpolation {
            Interpolation::Area => crate::remap::pyramid_words(source, map),
            // No levels (the binding needs a buffer).
            _ => vec![0],
        };
        self.check_size(
            pyramid.len() as u64 * 4,
            format_args!("the photo's pyramid"),
        )?;
        Ok(Some(Job {
            pyramid: self.buffer(
                "pyramid",
                bytemuck::cast_slice(&pyramid),
                wgpu::BufferUsages::STORAGE,
            ),
            params: self.buffer(
                "params",
                bytemuck::bytes_of(&params),
                wgpu::BufferUsages::UNIFORM,
            ),
            photo: self.buffer("photo", source.as_raw(), wgpu::BufferUsages::STORAGE),
            output: self.output(u64::from(quads) * channels as u64 * 4)?,
            quads,
            pixels,
            channels,
            size: (width, height),
            pixel: std::marker::PhantomData,
        }))
    }

    /// Refuses a buffer larger than the adapter takes.
    fn check_size(&self, bytes: u64, what: std::fmt::Arguments<'_>) -> Result<()> {
        if bytes > self.max_buffer {
            return Err(Error::Gpu(format!(
                "{what} needs {} MB buffers; {} takes at most {} MB",
                bytes >> 20,
                self.adapter.name,
                self.max_buffer >> 20
            )));
        }
        Ok(())
    }

    /// A buffer with `contents` (padded to whole words by wgpu).
    fn buffer(&self, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
    }

    /// A storage buffer of `size` bytes that a shader writes and the CPU reads back.
    fn output(&self, size: u64) -> Result<wgpu::Buffer> {
        self.check_size(size, format_args!("the output"))?;
        Ok(self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("output"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        }))
    }

    /// Runs `pipeline` over `invocations` (64 to a workgroup) with `entries` bound, and reads
    /// `output` back.
    fn run(
        &self,
        pipeline: &Pipeline,
        entries: &[(u32, wgpu::BindingResource<'_>)],
        invocations: u32,
        output: &wgpu::Buffer,
    ) -> Result<Vec<u8>> {
        let entries: Vec<_> = entries
            .iter()
            .map(|(binding, resource)| wgpu::BindGroupEntry {
                binding: *binding,
                resource: resource.clone(),
            })
            .collect();
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.layout,
            entries: &entries,
        });
        let size = output.size();
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let groups = invocations.div_ceil(WORKGROUP);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            pass.set_pipeline(&pipeline.pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(groups.min(MAX_GROUPS), groups.div_ceil(MAX_GROUPS), 1);
        }
        encoder.copy_buffer_to_buffer(output, 0, &readback, 0, size);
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
        let bytes = readback
            .get_mapped_range(..)
            .map_err(|e| Error::Gpu(format!("cannot read the result back: {e}")))?
            .to_vec();
        readback.unmap();
        Ok(bytes)
    }
}

/// `interpolation` in `remap.wgsl`.
fn interpolation_code(interpolation: Interpolation) -> u32 {
    match interpolation {
        Interpolation::Nearest => 0,
        Interpolation::Bilinear => 1,
        Interpolation::Bicubic => 2,
        Interpolation::Area => 3,
    }
}

/// The buffers of one remap on the GPU.
struct Job<P> {
    params: wgpu::Buffer,
    photo: wgpu::Buffer,
    pyramid: wgpu::Buffer,
    output: wgpu::Buffer,
    quads: u32,
    pixels: usize,
    channels: usize,
    size: (u32, u32),
    pixel: std::marker::PhantomData<P>,
}

impl<P: Pixel<Subpixel = u8>> Job<P> {
    /// The output image from the output buffer's bytes.
    fn image(&self, bytes: Vec<u8>) -> Result<Image<P>> {
        let mut data = bytes;
        data.truncate(self.pixels * self.channels);
        Image::<P>::from_raw(self.size.0, self.size.1, data)
            .ok_or_else(|| Error::Gpu("the result has the wrong size".into()))
    }
}

/// Map and remap on the GPU for one lens and one photo size ([`GpuRemapper::corrector`]): the
/// table stays on the GPU, so each photo costs its upload, the view's uniforms and the read-back
/// of the result, and the view may change from one photo to the next (a turning virtual
/// camera, stabilised video) with nothing rebuilt on the CPU.
///
/// The shaders evaluate the table at every output pixel in `f32` (`table.wgsl`): positions
/// agree with [`Map::new`] within a few thousandths of a pixel, and sampling is the CPU's.
#[derive(Debug)]
pub struct GpuCorrector<'a> {
    gpu: &'a GpuRemapper,
    photo: (u32, u32),
    uniforms: wgpu::Buffer,
    grid: wgpu::TextureView,
}

impl GpuCorrector<'_> {
    /// The view of the 8-bit `photo` (of the size the corrector was made for), as
    /// [`Map::new`] and [`remap`](crate::remap) make it on the CPU.
    pub fn correct<P, V>(
        &self,
        photo: &Image<P>,
        view: &V,
        options: &RemapOptions<P>,
    ) -> Result<Image<P>>
    where
        P: Pixel<Subpixel = u8>,
        V: View + ?Sized,
    {
        let (pw, ph) = self.photo;
        if photo.dimensions() != self.photo {
            return Err(Error::SizeMismatch(format!(
                "the photo is {}x{} but the corrector was made for {pw}x{ph}",
                photo.width(),
                photo.height()
            )));
        }
        let view_uniforms = self.view_uniforms(view)?;
        let Some(job) = self.gpu.job(photo, None, view.size(), options)? else {
            return Ok(Image::<P>::new(view.size().0, view.size().1));
        };
        let bytes = self.gpu.run(
            &self.gpu.correct,
            &[
                (0, job.params.as_entire_binding()),
                (1, job.photo.as_entire_binding()),
                (2, view_uniforms.as_entire_binding()),
                (3, job.output.as_entire_binding()),
                (4, self.uniforms.as_entire_binding()),
                (5, wgpu::BindingResource::TextureView(&self.grid)),
                (6, job.pyramid.as_entire_binding()),
            ],
            job.quads,
            &job.output,
        )?;
        job.image(bytes)
    }

    /// The map of `view` as the GPU computes it for [`GpuCorrector::correct`], read back.
    pub fn map<V: View + ?Sized>(&self, view: &V) -> Result<Map> {
        let view_uniforms = self.view_uniforms(view)?;
        let (width, height) = view.size();
        let pixels = u32::try_from(width as u64 * height as u64)
            .map_err(|_| Error::Gpu(format!("a {width}x{height} map is too large")))?;
        let (pw, ph) = self.photo;
        if pixels == 0 {
            return Ok(Map::from_fn(width, height, pw, ph, |_, _| None));
        }
        let params = Params {
            source_width: pw,
            source_height: ph,
            pixels,
            channels: 0,
            interpolation: 0,
            fill: 0,
            width,
            _pad: 0,
        };
        let params = self.gpu.buffer(
            "params",
            bytemuck::bytes_of(&params),
            wgpu::BufferUsages::UNIFORM,
        );
        let output = self.gpu.output(u64::from(pixels) * 8)?;
        let bytes = self.gpu.run(
            &self.gpu.map,
            &[
                (0, params.as_entire_binding()),
                (2, view_uniforms.as_entire_binding()),
                (3, output.as_entire_binding()),
                (4, self.uniforms.as_entire_binding()),
                (5, wgpu::BindingResource::TextureView(&self.grid)),
            ],
            pixels,
            &output,
        )?;
        let positions: &[[f32; 2]] = bytemuck::cast_slice(&bytes);
        Ok(Map::from_fn(width, height, pw, ph, |c, r| {
            let [x, y] = positions[r as usize * width as usize + c as usize];
            (!x.is_nan()).then(|| nalgebra::Point2::new(x, y))
        }))
    }

    fn view_uniforms<V: View + ?Sized>(&self, view: &V) -> Result<wgpu::Buffer> {
        let Some(uniforms) = view.shader_view() else {
            return Err(Error::Gpu(
                "this view has no shader formula (View::shader_view)".into(),
            ));
        };
        Ok(self.gpu.buffer(
            "view",
            bytemuck::bytes_of(&uniforms),
            wgpu::BufferUsages::UNIFORM,
        ))
    }
}
