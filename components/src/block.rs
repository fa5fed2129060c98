//! Blocks: sizes, definitions (armour types) and the block components.

use bevy_ecs::prelude::*;
use glam::{IVec3, Vec3};
use serde::{Deserialize, Serialize};

/// Edge of one grid cell, the smallest block, in metres.
pub const CELL_SIZE_M: f32 = 0.25;

/// The four standard block edges: 1, 2, 4 and 10 cells (0.25, 0.5, 1 and 2.5 m).
///
/// Written in configuration and scenario files as metres (`0.25`, `0.5`, `1.0`, `2.5`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "f32", into = "f32")]
pub enum BlockSize {
    /// 0.25 m, one cell.
    Quarter,
    /// 0.5 m, two cells.
    Half,
    /// 1 m, four cells: one bone spacing.
    One,
    /// 2.5 m, ten cells: the size the deformation table is calibrated for.
    TwoAndHalf,
}

impl BlockSize {
    /// All sizes, smallest first.
    pub const ALL: [BlockSize; 4] = [Self::Quarter, Self::Half, Self::One, Self::TwoAndHalf];

    /// Edge length in cells (`n` in the spec).
    pub const fn cells(self) -> i32 {
        match self {
            Self::Quarter => 1,
            Self::Half => 2,
            Self::One => 4,
            Self::TwoAndHalf => 10,
        }
    }

    /// Edge length in metres.
    pub fn metres(self) -> f32 {
        self.cells() as f32 * CELL_SIZE_M
    }
}

/// A block size that is not one of 0.25, 0.5, 1 or 2.5 m.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("block size {0} m is not one of 0.25, 0.5, 1, 2.5")]
pub struct BadBlockSize(pub f32);

impl TryFrom<f32> for BlockSize {
    type Error = BadBlockSize;
    fn try_from(m: f32) -> Result<Self, BadBlockSize> {
        // Exact comparisons: the four sizes are exact binary fractions.
        Self::ALL.into_iter().find(|s| s.metres() == m).ok_or(BadBlockSize(m))
    }
}

impl From<BlockSize> for f32 {
    fn from(s: BlockSize) -> f32 {
        s.metres()
    }
}

impl std::fmt::Display for BlockSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} m", self.metres())
    }
}

/// One block type at one size: how much damage it takes and how it deforms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockDefinition {
    /// Type name shared by all sizes of the type, e.g. `light_armor`.
    pub name: String,
    /// Edge of the block.
    pub size: BlockSize,
    /// Hit points of a new block; it is destroyed when damage brings them to zero.
    pub integrity: f32,
    /// How much cosmetic impacts deform it (SE1's `DeformationRatio`; 1 = light armour).
    pub deformation_ratio: f32,
    /// 0..1: how much of a projectile's deformation it resists (0 = all of it dents).
    pub deformation_resistance: f32,
    /// When false the block is rigid: its destruction runs no pattern and none of its bones
    /// ever moves (SE1's `UsesDeformation`; its multiplier is 0).
    pub uses_deformation: bool,
    /// `μ`, 0..=1 (spec §2, the seed's "multiplier that would specify how much should each
    /// block get deformed"): every push a bone gets from any trigger is scaled by the smallest
    /// multiplier among the blocks it belongs to. Default 1.
    #[serde(default = "full_deformation")]
    pub deformation_multiplier: f32,
}

fn full_deformation() -> f32 {
    1.0
}

impl BlockDefinition {
    /// The multiplier its bones are scaled by: `deformation_multiplier`, or 0 for a rigid
    /// type (`uses_deformation = false`).
    pub fn effective_multiplier(&self) -> f32 {
        if self.uses_deformation { self.deformation_multiplier } else { 0.0 }
    }
}

/// Index of a [`BlockDefinition`] in the configuration's `blocks` list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BlockKindId(pub u16);

/// A block of a grid: an axis-aligned cube of `size.cells()` cells whose minimum cell is `min`.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    /// The minimum cell the block occupies; it covers `[min, min + n)` on each axis.
    pub min: IVec3,
    /// Its edge.
    pub size: BlockSize,
    /// Its type.
    pub kind: BlockKindId,
}

impl Block {
    /// The exclusive maximum cell corner, `min + n`.
    pub fn max_exclusive(&self) -> IVec3 {
        self.min + IVec3::splat(self.size.cells())
    }

    /// Centre of the block in grid metres.
    pub fn centre_m(&self) -> Vec3 {
        (self.min.as_vec3() + Vec3::splat(self.size.cells() as f32 * 0.5)) * CELL_SIZE_M
    }
}

/// Remaining hit points of a block.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Integrity(pub f32);

/// The grid entity a block belongs to.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridMember(pub Entity);

/// Default block definitions: light and heavy armour at the four sizes.
///
/// Integrity grows with face area (armour is a plate); heavy armour has four times the
/// integrity, deforms 0.4 as much from impacts (SE1's ratio) and resists projectiles more.
pub fn default_block_definitions() -> Vec<BlockDefinition> {
    let mut defs = Vec::new();
    for (name, integrity_2_5, ratio, resistance) in
        [("light_armor", 1000.0, 1.0, 0.2), ("heavy_armor", 4000.0, 0.4, 0.6)]
    {
        for size in BlockSize::ALL {
            let area = size.metres() / 2.5;
            defs.push(BlockDefinition {
                name: name.to_string(),
                size,
                integrity: integrity_2_5 * area * area,
                deformation_ratio: ratio,
                deformation_resistance: resistance,
                uses_deformation: true,
                deformation_multiplier: 1.0,
            });
        }
    }
    defs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_round_trip_through_metres() {
        for s in BlockSize::ALL {
            assert_eq!(BlockSize::try_from(s.metres()), Ok(s));
        }
        assert_eq!(BlockSize::try_from(0.75), Err(BadBlockSize(0.75)));
    }

    #[test]
    fn defaults_hold_light_and_heavy_armour_at_four_sizes() {
        let defs = default_block_definitions();
        for name in ["light_armor", "heavy_armor"] {
            for s in BlockSize::ALL {
                assert!(defs.iter().any(|d| d.name == name && d.size == s), "{name} {s}");
            }
        }
    }
}
