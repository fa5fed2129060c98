//! The render pipelines and the layouts of their bind groups, and the face shader's text.

use super::COLOR_FORMAT;
use super::frame::DEPTH_FORMAT;
use super::gizmos::LineVertex;
use super::models::ModelInstance;
use crate::render::mesh::FaceQuad;
use crate::render::model_split::ModelGpuVertex;

/// The pipelines a picture is drawn with, and the layouts of the bind groups they read.
pub(super) struct Pipelines {
    /// Plain quads, as 4-vertex strips.
    pub(super) strip: wgpu::RenderPipeline,
    /// Split quads, as 48-vertex triangle lists (fans).
    pub(super) fan: wgpu::RenderPipeline,
    /// Gizmo lines, over the faces.
    pub(super) line: wgpu::RenderPipeline,
    /// Model faces.
    pub(super) model: wgpu::RenderPipeline,
    /// Model faces' edges (the wireframe view).
    pub(super) model_edge: wgpu::RenderPipeline,
    /// Group 0: the picture's globals, the texture layers and their sampler.
    pub(super) globals_layout: wgpu::BindGroupLayout,
    /// Group 1: a grid's `GridInfo`, bones, previous bones and placement.
    pub(super) grid_layout: wgpu::BindGroupLayout,
}

impl Pipelines {
    /// Compiles the face shader and makes every pipeline on `device`.
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let src = draw_shader_source();
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("draw"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[
                uniform_entry(0, vf),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let grid_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("grid"),
            entries: &[
                uniform_entry(0, wgpu::ShaderStages::VERTEX),
                bones_entry(1),
                // The previous tick's bones (the current ones when not kept).
                bones_entry(2),
                // Where the grid sits in the world.
                uniform_entry(3, wgpu::ShaderStages::VERTEX),
            ],
        });
        let face_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("faces"),
            bind_group_layouts: &[Some(&globals_layout), Some(&grid_layout)],
            immediate_size: 0,
        });
        let line_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lines"),
            bind_group_layouts: &[Some(&globals_layout)],
            immediate_size: 0,
        });
        let target = [Some(wgpu::ColorTargetState {
            format: COLOR_FORMAT,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let quad_attrs = wgpu::vertex_attr_array![0 => Sint32x3, 1 => Uint32, 2 => Uint32];
        let faces = |label, topology| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&face_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_face"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: size_of::<FaceQuad>() as u64,
                        step_mode: wgpu::VertexStepMode::Instance,
                        attributes: &quad_attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: Some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_face"),
                    compilation_options: Default::default(),
                    targets: &target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        // Plain quads as 4-vertex strips, split quads as 48-vertex triangle lists (fans).
        let strip_pipeline = faces("quads", wgpu::PrimitiveTopology::TriangleStrip);
        let face_pipeline = faces("fans", wgpu::PrimitiveTopology::TriangleList);
        let model_attrs = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Unorm8x4, 4 => Uint32
        ];
        let instance_attrs = wgpu::vertex_attr_array![5 => Sint32x3, 6 => Uint32];
        let model_buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: size_of::<ModelGpuVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &model_attrs,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: size_of::<ModelInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attrs,
            }),
        ];
        let models = |label, topology, vs, fs, cull_mode| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&face_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &model_buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let model_pipeline = models(
            "models",
            wgpu::PrimitiveTopology::TriangleList,
            "vs_model",
            "fs_model",
            Some(wgpu::Face::Back),
        );
        let model_edge_pipeline = models(
            "model edges",
            wgpu::PrimitiveTopology::LineList,
            "vs_model_edge",
            "fs_model_edge",
            None,
        );
        let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let line_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("lines"),
            layout: Some(&line_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_line"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: size_of::<LineVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &line_attrs,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::LineList,
                ..Default::default()
            },
            // Gizmos are drawn over the faces, whatever is in front.
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_line"),
                compilation_options: Default::default(),
                targets: &target,
            }),
            multiview_mask: None,
            cache: None,
        });
        Self {
            strip: strip_pipeline,
            fan: face_pipeline,
            line: line_pipeline,
            model: model_pipeline,
            model_edge: model_edge_pipeline,
            globals_layout,
            grid_layout,
        }
    }
}

/// The face shader: the lattice functions of `bones.wgsl`, their twins reading the previous
/// tick's bones (the same text with `bones` read as `previous`, so the two sample bit for bit
/// alike), and `draw.wgsl`.
pub fn draw_shader_source() -> String {
    let lattice = include_str!("../shaders/bones.wgsl");
    let from = lattice.find("fn bone_at(").expect("bones.wgsl defines bone_at");
    let to = lattice.find("// Per-vertex colour").expect("bones.wgsl: sample_cause_colour");
    let twin = lattice[from..to]
        .replace("bones[", "previous[")
        .replace("bone_at(", "previous_at(")
        .replace("fn sample_offset(", "fn sample_previous_offset(");
    format!(
        "{lattice}\n// Generated: the functions above reading the previous tick's bones.\n{twin}\n{}",
        include_str!("../shaders/draw.wgsl")
    )
}

/// A uniform buffer for the `visibility` stages, at `binding`.
fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A read-only storage buffer of bones for the vertex stage, at `binding`.
fn bones_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}
