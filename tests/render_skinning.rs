//! GPU skinning equals the CPU: the vertex shader's `sample_offset` (run here in a compute
//! pass over the same WGSL) gives `BoneStorage::sample` within 1e-5 m, across chunk
//! boundaries, negative coordinates, lattice points and bones never stored.

mod render_support;

use dentlab::render::bones::{ChunkBox, sample_on_gpu};
use dentlab::render::gpu_or_skip;
use dentlab_components::bones::BoneStorage;
use glam::{IVec3, Vec3};

/// A small deterministic generator (xorshift), so the test needs no RNG crate.
fn next(s: &mut u64) -> f32 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    (*s >> 40) as f32 / (1u64 << 24) as f32
}

#[test]
fn gpu_deformation_equals_the_cpu_sample() {
    let Some(gpu) = gpu_or_skip("gpu_deformation_equals_the_cpu_sample") else { return };
    let (lo, hi) = (IVec3::new(-9, -3, -10), IVec3::new(9, 12, 6));
    let mut bones = BoneStorage::new();
    bones.ensure_box(lo, hi).unwrap();
    let mut s = 0x9e3779b97f4a7c15u64;
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            for x in lo.x..=hi.x {
                let v = Vec3::new(next(&mut s), next(&mut s), next(&mut s)) - 0.5;
                bones.set(IVec3::new(x, y, z), v * 0.8).unwrap();
            }
        }
    }
    let mut points = Vec::new();
    for _ in 0..4000 {
        let t = Vec3::new(next(&mut s), next(&mut s), next(&mut s));
        // Some points beyond the stored bones: both sides must read them as at rest.
        points.push((lo - 2).as_vec3() + t * (hi - lo + 4).as_vec3());
    }
    // Mesh vertices sit on the 0.25 m grid: lattice points, cell corners, block corners.
    for z in -12..12 {
        for y in -4..14 {
            points.push(Vec3::new(0.25 * y as f32 - 1.0, 0.25 * y as f32, 0.25 * z as f32));
        }
    }
    let chunk_box = ChunkBox::of_bones(lo, hi);
    let gpu_out = sample_on_gpu(&gpu, &bones, chunk_box, &points);
    assert_eq!(gpu_out.len(), points.len());
    let mut worst = 0.0f32;
    for (p, g) in points.iter().zip(&gpu_out) {
        let c = bones.sample(*p);
        let d = (c - *g).abs().max_element();
        worst = worst.max(d);
        assert!(d <= 1e-5, "at {p}: cpu {c}, gpu {g}");
    }
    eprintln!("{} points, worst difference {worst:e} m", points.len());
}
