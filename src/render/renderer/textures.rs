//! The armour's texture layers on the GPU (with their mip chain), and the face UVs the
//! shader's globals carry.

use crate::render::Gpu;
use crate::render::assets::{RenderAssets, TEXTURE_EDGE};

/// Uploads the texture layers with a box-filtered mip chain; a linear, repeating sampler.
pub(super) fn upload_textures(
    gpu: &Gpu,
    assets: &RenderAssets,
) -> (wgpu::TextureView, wgpu::Sampler) {
    let layers = assets.textures.names.len().max(1) as u32;
    let mips = TEXTURE_EDGE.ilog2() + 1;
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("armour"),
        size: wgpu::Extent3d {
            width: TEXTURE_EDGE,
            height: TEXTURE_EDGE,
            depth_or_array_layers: layers,
        },
        mip_level_count: mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let layer_bytes = (TEXTURE_EDGE * TEXTURE_EDGE * 4) as usize;
    for layer in 0..layers {
        let start = layer as usize * layer_bytes;
        let mut level: Vec<u8> = match assets.textures.rgba.get(start..start + layer_bytes) {
            Some(px) => px.to_vec(),
            None => vec![200; layer_bytes],
        };
        let mut edge = TEXTURE_EDGE;
        for mip in 0..mips {
            gpu.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: mip,
                    origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
                    aspect: wgpu::TextureAspect::All,
                },
                &level,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(edge * 4),
                    rows_per_image: Some(edge),
                },
                wgpu::Extent3d { width: edge, height: edge, depth_or_array_layers: 1 },
            );
            if edge > 1 {
                level = halve(&level, edge as usize);
                edge /= 2;
            }
        }
    }
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    });
    let sampler = gpu.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("armour"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default()
    });
    (view, sampler)
}

/// The armour mesh's UVs per face corner, packed two corners to a `vec4` as the shader's
/// `Globals` reads them.
pub(super) fn face_uv(assets: &RenderAssets) -> [[f32; 4]; 12] {
    let mut face_uv = [[0.0; 4]; 12];
    for (f, corners) in assets.mesh.face_uv.iter().enumerate() {
        for (c, uv) in corners.iter().enumerate() {
            let i = f * 4 + c;
            face_uv[i / 2][(i % 2) * 2] = uv[0];
            face_uv[i / 2][(i % 2) * 2 + 1] = uv[1];
        }
    }
    face_uv
}

/// A 2×2 box filter of a square RGBA8 image of edge `edge`.
fn halve(px: &[u8], edge: usize) -> Vec<u8> {
    let h = edge / 2;
    let mut out = vec![0u8; h * h * 4];
    for y in 0..h {
        for x in 0..h {
            for c in 0..4 {
                let at = |xx: usize, yy: usize| px[(yy * edge + xx) * 4 + c] as u32;
                let s = at(2 * x, 2 * y)
                    + at(2 * x + 1, 2 * y)
                    + at(2 * x, 2 * y + 1)
                    + at(2 * x + 1, 2 * y + 1);
                out[(y * h + x) * 4 + c] = ((s + 2) / 4) as u8;
            }
        }
    }
    out
}
