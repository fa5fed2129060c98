//! Simulation inputs and the per-tick resources that carry them.

use bevy_ecs::prelude::*;
use glam::IVec3;
use serde::{Deserialize, Serialize};

use crate::grid::GridId;

/// What happens to the block covering a cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum BlockAction {
    /// Destroyed by damage: integrity to zero, then the corner/edge pattern and random pass.
    DestroyByDamage,
    /// Takes this much damage; destroyed by damage if integrity reaches zero.
    Damage(f32),
    /// Removed by the player: gone, no bone moves.
    Remove,
    /// Ground down by this much integrity; removed at zero. Grinding never moves a bone.
    Grind(f32),
}

/// An input event aimed at the block covering `cell` of grid `grid`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlockEvent {
    /// The grid.
    pub grid: GridId,
    /// Any cell of the target block.
    pub cell: IVec3,
    /// What happens to it.
    pub action: BlockAction,
}

/// Events to apply at the start of the next tick, in order (scripted or from the user).
#[derive(Resource, Default, Debug)]
pub struct PendingEvents(pub Vec<BlockEvent>);

/// Number of ticks simulated so far.
#[derive(Resource, Default, Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimulationTick(pub u64);

/// The scenario's seed: with the event identity it seeds every random stream.
#[derive(Resource, Default, Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScenarioSeed(pub u64);

/// Blocks whose integrity reached zero from damage this tick; the destruction system runs
/// their patterns and removes them.
#[derive(Resource, Default, Debug)]
pub struct DestructionQueue(pub Vec<Entity>);

/// What one destruction pattern did, for summaries and the inspector.
#[derive(Clone, Debug, PartialEq)]
pub struct DestructionRecord {
    /// Tick of the destruction.
    pub tick: u64,
    /// Grid of the block.
    pub grid: GridId,
    /// The destroyed block's minimum cell.
    pub min: IVec3,
    /// Its size in cells.
    pub cells: i32,
    /// Which of the 12 edges qualified (bit per edge, see the destruction module).
    pub qualified_edges: u16,
    /// Bone writes by the corner/edge pattern.
    pub pattern_bone_writes: u32,
    /// Bone writes by the random pass.
    pub random_bone_writes: u32,
}

/// The log of this tick's destructions (cleared at the start of each tick).
#[derive(Resource, Default, Debug)]
pub struct DestructionLog(pub Vec<DestructionRecord>);
