//! The corrected view on the GPU: the photo and the stored table's residual grid as textures,
//! the table and the view as uniforms (lut-core's [`ShaderTable`](lut_core::shader::ShaderTable) and
//! [`ViewUniforms`]), drawn by lut-core's `TABLE_WGSL` and `view.wgsl` inside egui through an
//! `egui_wgpu` paint callback.

use eframe::egui_wgpu::{self, RenderState, wgpu};
use lut_core::{
    Interpolation, Table,
    shader::{AREA_WGSL, TABLE_WGSL, ViewUniforms},
};

/// The uniform block of `view.wgsl`, `Params`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ViewParams {
    view: ViewUniforms,
    photo: [f32; 2],
    interpolation: u32,
    /// The photo texture's mip levels (set when the frame is drawn).
    levels: u32,
    fill: [f32; 4],
}

impl ViewParams {
    /// The uniforms for `view` of a `width x height` photo: the view as lut-core's shader
    /// formula has it, and the sampling.
    pub fn new(
        view: &lut_core::AnyView,
        (width, height): (u32, u32),
        interpolation: Interpolation,
    ) -> Self {
        ViewParams {
            view: view
                .as_view()
                .shader_view()
                .expect("every view of the page has a shader formula"),
            photo: [width as f32, height as f32],
            interpolation: match interpolation {
                Interpolation::Nearest => 0,
                Interpolation::Bilinear => 1,
                Interpolation::Area => 3,
                _ => 2,
            },
            levels: 1,
            fill: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

/// The GPU objects, kept in egui_wgpu's callback resources.
struct Resources {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniforms: wgpu::Buffer,
    /// The table's uniforms and its residual grid.
    table: Option<(wgpu::Buffer, wgpu::Texture)>,
    photo: Option<wgpu::Texture>,
    bind_group: Option<wgpu::BindGroup>,
}

/// Creates the pipeline for the render target of `render_state`. Call once at start.
pub fn init(render_state: &RenderState) {
    let device = &render_state.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("lut-web view"),
        source: wgpu::ShaderSource::Wgsl(
            [TABLE_WGSL, AREA_WGSL, include_str!("view.wgsl")]
                .concat()
                .into(),
        ),
    });
    let texture_entry = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            multisampled: false,
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    };
    let uniform_entry = |binding, size: usize| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: std::num::NonZeroU64::new(size as u64),
        },
        count: None,
    };
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("lut-web view"),
        entries: &[
            uniform_entry(0, std::mem::size_of::<ViewParams>()),
            texture_entry(1),
            texture_entry(2),
            uniform_entry(3, std::mem::size_of::<lut_core::shader::TableUniforms>()),
        ],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("lut-web view"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("lut-web view"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            buffers: &[],
            compilation_options: wgpu::PipelineCompilationOptions::default(),
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            targets: &[Some(render_state.target_format.into())],
            compilation_options: wgpu::PipelineCompilationOptions::default(),
        }),
        multiview_mask: None,
        cache: None,
    });
    let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("lut-web view"),
        size: std::mem::size_of::<ViewParams>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    render_state
        .renderer
        .write()
        .callback_resources
        .insert(Resources {
            pipeline,
            layout,
            uniforms,
            table: None,
            photo: None,
            bind_group: None,
        });
}

/// The largest photo side the GPU takes; a larger photo is shown from a smaller copy (the
/// download always uses the photo itself).
pub fn max_texture_side(render_state: &RenderState) -> u32 {
    render_state.device.limits().max_texture_dimension_2d
}

/// A texture of `format` with `levels` as its mip levels (each `(width, height, bytes)`).
fn upload(
    render_state: &RenderState,
    format: wgpu::TextureFormat,
    levels: &[(u32, u32, &[u8])],
) -> wgpu::Texture {
    let extent = |(width, height): (u32, u32)| wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let texture = render_state
        .device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("lut-web"),
            size: extent((levels[0].0, levels[0].1)),
            mip_level_count: levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
    let texel = format.block_copy_size(None).unwrap_or(4);
    for (level, &(width, height, bytes)) in levels.iter().enumerate() {
        render_state.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(texel * width),
                rows_per_image: Some(height),
            },
            extent((width, height)),
        );
    }
    texture
}

/// Uploads the photo (RGBA8, gamma-encoded as egui expects it).
pub fn set_photo(render_state: &RenderState, photo: &image::RgbaImage) {
    // On an sRGB target the photo must be read linear, so that the target encodes it back.
    let format = if render_state.target_format.is_srgb() {
        wgpu::TextureFormat::Rgba8UnormSrgb
    } else {
        wgpu::TextureFormat::Rgba8Unorm
    };
    // With the box-filtered levels that area sampling reads, as mip levels. A texture's level
    // k is floor(side / 2^k) wide where lut-core's is rounded up; texel i covers the same photo
    // pixels in both, so each of lut-core's levels is cropped to the texture's size (dropping
    // at most the last, partial texel of a row or column).
    let pyramid: Vec<image::RgbaImage> = lut_core::area_pyramid(photo)
        .iter()
        .enumerate()
        .map_while(|(k, level)| {
            let (w, h) = (photo.width() >> (k + 1), photo.height() >> (k + 1));
            (w > 0 && h > 0).then(|| image::imageops::crop_imm(level, 0, 0, w, h).to_image())
        })
        .collect();
    let levels: Vec<(u32, u32, &[u8])> = std::iter::once(photo)
        .chain(&pyramid)
        .map(|l| (l.width(), l.height(), l.as_raw().as_slice()))
        .collect();
    let texture = upload(render_state, format, &levels);
    let mut renderer = render_state.renderer.write();
    if let Some(r) = renderer.callback_resources.get_mut::<Resources>() {
        r.photo = Some(texture);
        rebind(&render_state.device, r);
    }
}

/// Uploads the table (scaled to the photo): its uniforms and its stored residual's texture.
pub fn set_table(render_state: &RenderState, table: &Table) {
    let shader = table.shader_table();
    let grid = upload(
        render_state,
        wgpu::TextureFormat::Rg32Float,
        &[(
            shader.texture_size.0,
            shader.texture_size.1,
            bytemuck::cast_slice(&shader.texels),
        )],
    );
    let uniforms = wgpu::util::DeviceExt::create_buffer_init(
        &render_state.device,
        &wgpu::util::BufferInitDescriptor {
            label: Some("lut-web table"),
            contents: bytemuck::bytes_of(&shader.uniforms),
            usage: wgpu::BufferUsages::UNIFORM,
        },
    );
    let mut renderer = render_state.renderer.write();
    if let Some(r) = renderer.callback_resources.get_mut::<Resources>() {
        r.table = Some((uniforms, grid));
        rebind(&render_state.device, r);
    }
}

fn rebind(device: &wgpu::Device, r: &mut Resources) {
    let (Some((table, grid)), Some(photo)) = (&r.table, &r.photo) else {
        r.bind_group = None;
        return;
    };
    let grid_view = grid.create_view(&wgpu::TextureViewDescriptor::default());
    let photo_view = photo.create_view(&wgpu::TextureViewDescriptor::default());
    r.bind_group = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("lut-web view"),
        layout: &r.layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: r.uniforms.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(&grid_view),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(&photo_view),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: table.as_entire_binding(),
            },
        ],
    }));
}

/// The paint callback of one frame: the view's uniforms.
pub struct ViewCallback(pub ViewParams);

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        _device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen_descriptor: &egui_wgpu::ScreenDescriptor,
        _egui_encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(r) = resources.get::<Resources>() {
            let params = ViewParams {
                levels: r.photo.as_ref().map_or(1, wgpu::Texture::mip_level_count),
                ..self.0
            };
            queue.write_buffer(&r.uniforms, 0, bytemuck::bytes_of(&params));
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: eframe::egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(r) = resources.get::<Resources>() else {
            return;
        };
        let Some(bind_group) = &r.bind_group else {
            return;
        };
        render_pass.set_pipeline(&r.pipeline);
        render_pass.set_bind_group(0, bind_group, &[]);
        render_pass.draw(0..3, 0..1);
    }
}
