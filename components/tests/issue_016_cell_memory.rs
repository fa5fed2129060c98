//! Memory per block of a grid's occupancy: a solid box of blocks of each size (0.25, 0.5, 1
//! and 2.5 m) placed in one batch, its `BlockGrid::memory_bytes` per block printed (run with
//! `cargo test -p dentlab_components --release --test issue_016_cell_memory -- --nocapture`)
//! and held under a bound worked out by hand from the layout: a 16³-cell chunk lists the
//! blocks that meet it when they are at most 255 (one byte a cell), else stores a 4-byte
//! slot a cell; every chunk also has 1.5 KiB of occupancy bit rows.

use bevy_ecs::entity::Entity;
use dentlab_components::{Block, BlockGrid, BlockKindId, BlockSize};
use glam::IVec3;

/// A solid box of `count³` blocks of `size` from cell 0, one batch.
fn solid(count: i32, size: BlockSize) -> BlockGrid {
    let n = size.cells();
    let mut blocks = Vec::new();
    for z in 0..count {
        for y in 0..count {
            for x in 0..count {
                let min = IVec3::new(x, y, z) * n;
                let e = Entity::from_raw_u32(blocks.len() as u32 + 1).unwrap();
                blocks.push((e, Block { min, size, kind: BlockKindId(0) }));
            }
        }
    }
    let mut g = BlockGrid::new();
    g.insert_many(&blocks).unwrap();
    g
}

#[test]
fn memory_per_block_of_a_solid_box_is_at_most_its_layouts() {
    // Each box spans whole chunks: 64 cells (4³ chunks) for the three smaller sizes, 160
    // cells (10³ chunks) for 2.5 m. Per block, the cells' share of their chunks (a chunk's
    // entry in the grid's list of them is 40 bytes):
    // - 0.25 m: 4,096 blocks a chunk, a slot a cell: (16,384 + 1,536 + 40) / 4,096 = 4.4 B;
    // - 0.5 m: 512 a chunk, a slot a cell: 17,960 / 512 = 35.1 B;
    // - 1 m: 64 a chunk, listed (with entry 0, 65 entries): (4,096 + 65 · 4 + 1,536 + 40) / 64
    //   = 92.7 B;
    // - 2.5 m: 1,000 / 4,096 of a chunk, which lists up to 27 blocks (28 entries):
    //   (4,096 + 28 · 4 + 1,536 + 40) · 1,000 / 4,096 = 1,413 B.
    // Then the slot (24 B) and the bones' owner counts and multipliers, 6 B a bone in 8³
    // chunks: 17³ bones (27 chunks: 82,944 B) for the 64-cell boxes, 41³ (216 chunks:
    // 663,552 B) for 2.5 m, shared by the box's blocks: 0.3 B, 2.5 B, 20.3 B and 162 B a
    // block. Bounds: their sums, and 2 B (2.5 m: 12 B) for the index and spare capacity.
    let cases = [
        (BlockSize::Quarter, 64, 4.4 + 24.0 + 0.3 + 2.0),
        (BlockSize::Half, 32, 35.1 + 24.0 + 2.5 + 2.0),
        (BlockSize::One, 16, 92.7 + 24.0 + 20.3 + 2.0),
        (BlockSize::TwoAndHalf, 16, 1_413.0 + 24.0 + 162.0 + 12.0),
    ];
    println!(
        "{:<8} {:>8} {:>12} {:>12} {:>12}",
        "block", "blocks", "bytes", "bytes/block", "cells/block"
    );
    for (size, count, bound) in cases {
        let g = solid(count, size);
        let blocks = g.len() as f64;
        let bytes = g.memory_bytes();
        let per = bytes as f64 / blocks;
        let cells = g.cell_memory_bytes() as f64 / blocks;
        println!("{:<8} {blocks:>8} {bytes:>12} {per:>12.1} {cells:>12.1}", size.to_string());
        assert!(per <= bound, "{size}: {per:.1} bytes a block, over {bound}");
    }
}
