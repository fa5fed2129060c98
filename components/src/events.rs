//! Simulation inputs and the per-tick resources that carry them.

use bevy_ecs::prelude::*;
use glam::{IVec3, Vec3};
use serde::{Deserialize, Serialize};

use crate::falloff::Falloff;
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
    /// Welded: every bone of the block moves this fraction (0..=1) of the way back to rest.
    Repair(f32),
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

/// An explosion (spec §5), fully specified.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Explosion {
    /// The grid it hits.
    pub grid: GridId,
    /// Centre in grid metres.
    pub centre_m: Vec3,
    /// Radius `R` in metres.
    pub radius_m: f32,
    /// Damage at the centre.
    pub damage: f32,
    /// Deformation intensity `S` at the centre, 0..1 of `MaxBoneOffset`.
    pub deformation_intensity: f32,
    /// Decay of damage and deformation with `d / R`.
    pub falloff: Falloff,
}

/// A light impact on a grid's surface (spec §7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Impact {
    /// The grid hit.
    pub grid: GridId,
    /// Point of impact in grid metres, on the block's surface.
    pub point_m: Vec3,
    /// Outward surface normal at the point (unit).
    pub normal: Vec3,
    /// Impulse `J` in N·s.
    pub impulse: f32,
}

/// A projectile fired this tick (spec §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FireProjectile {
    /// The grid it flies at.
    pub grid: GridId,
    /// Muzzle position in grid metres.
    pub origin_m: Vec3,
    /// Direction of flight (normalised on firing).
    pub direction: Vec3,
    /// Projectile type name (`projectiles.definitions`).
    pub kind: String,
    /// Muzzle speed in m/s; the type's speed when `None`.
    pub speed_mps: Option<f32>,
}

/// A body thrown at the grid: a sphere that makes impacts on contact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThrowImpactor {
    /// The grid it flies at.
    pub grid: GridId,
    /// Start position of its centre in grid metres.
    pub origin_m: Vec3,
    /// Velocity in m/s.
    pub velocity_mps: Vec3,
    /// Mass in kg.
    pub mass_kg: f32,
    /// Radius in metres.
    pub radius_m: f32,
    /// 0: stops on contact; 1: bounces back at full normal speed.
    pub restitution: f32,
}

/// Any input event.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SimEvent {
    /// Something happens to one block.
    Block(BlockEvent),
    /// An explosion.
    Explosion(Explosion),
    /// A light impact.
    Impact(Impact),
    /// A projectile is fired.
    FireProjectile(FireProjectile),
    /// A body is thrown.
    ThrowImpactor(ThrowImpactor),
}

impl From<BlockEvent> for SimEvent {
    fn from(e: BlockEvent) -> Self {
        Self::Block(e)
    }
}
impl From<Explosion> for SimEvent {
    fn from(e: Explosion) -> Self {
        Self::Explosion(e)
    }
}
impl From<Impact> for SimEvent {
    fn from(e: Impact) -> Self {
        Self::Impact(e)
    }
}
impl From<FireProjectile> for SimEvent {
    fn from(e: FireProjectile) -> Self {
        Self::FireProjectile(e)
    }
}
impl From<ThrowImpactor> for SimEvent {
    fn from(e: ThrowImpactor) -> Self {
        Self::ThrowImpactor(e)
    }
}

/// Events to apply at the start of the next tick, in order (scripted or from the user).
#[derive(Resource, Default, Debug)]
pub struct PendingEvents(pub Vec<SimEvent>);

/// Explosions to run in this tick's explosion phase, in order.
#[derive(Resource, Default, Debug)]
pub struct ExplosionQueue(pub Vec<Explosion>);

/// Impacts to run in this tick's impact phase, in order (events first, then contacts made by
/// impactors this tick in impactor order).
#[derive(Resource, Default, Debug)]
pub struct ImpactQueue(pub Vec<Impact>);

/// The fixed simulation step in seconds (1 / tick rate).
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct FixedStep(pub f32);

impl Default for FixedStep {
    fn default() -> Self {
        Self(1.0 / 60.0)
    }
}

/// Hands out spawn numbers, so projectiles and impactors are processed in the order they were
/// made whatever their entity ids.
#[derive(Resource, Default, Debug)]
pub struct SpawnCounter(pub u64);

/// A projectile in flight (spec §6).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct Projectile {
    /// Spawn number: processing order.
    pub id: u64,
    /// The grid it flies at.
    pub grid: GridId,
    /// Position in grid metres.
    pub position_m: Vec3,
    /// Velocity in m/s.
    pub velocity_mps: Vec3,
    /// Damage it still carries.
    pub damage: f32,
    /// `k`.
    pub deformation_coefficient: f32,
    /// Dent radius in metres.
    pub soft_radius_m: f32,
    /// Dent falloff.
    pub falloff: Falloff,
    /// Distance flown so far.
    pub travelled_m: f32,
    /// Distance after which it despawns.
    pub max_range_m: f32,
}

/// A thrown body in flight.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct Impactor {
    /// Spawn number: processing order.
    pub id: u64,
    /// The grid it flies at.
    pub grid: GridId,
    /// Centre in grid metres.
    pub position_m: Vec3,
    /// Velocity in m/s.
    pub velocity_mps: Vec3,
    /// Mass in kg.
    pub mass_kg: f32,
    /// Radius in metres.
    pub radius_m: f32,
    /// Coefficient of restitution, 0..=1.
    pub restitution: f32,
    /// Ticks flown (despawns after a limit).
    pub age_ticks: u32,
}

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
