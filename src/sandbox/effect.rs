//! What a tool's action did, for the status line: the state before the tick that applied its
//! events against the state after it, in units (blocks lost, integrity left, bones moved, the
//! largest change in |offset| in metres).
//!
//! The bones compared are only those the simulation wrote while the measurement was open (the
//! boxes each tick wrote, read after the tick by [`record_tick`]), so a measurement costs
//! what the action touched, not a walk of the grid (the grid's bones are copied once when the
//! measurement opens: a copy, not a walk). The round a Shoot fired keeps the
//! measurement open while it flies (until it is spent or out of range); the body a Throw threw
//! until its first contact (a bone moved or a block lost) or until it is gone; either at most
//! [`EFFECT_MAX_TICKS`] ticks. Nothing here writes simulated state.

use super::tools::Tool;
use bevy_ecs::prelude::*;
use dentlab_components::block::Integrity;
use dentlab_components::bones::BoneStorage;
use dentlab_components::config::SimulationConfiguration;
use dentlab_components::events::{Impactor, Projectile, SimulationTick, SpawnCounter};
use dentlab_components::grid::{BlockGrid, GridId};
use dentlab_systems::prelude::Simulation;
use glam::IVec3;
use std::collections::BTreeSet;

/// The most ticks a measurement stays open waiting for rounds and thrown bodies in flight;
/// then it reports what happened so far.
pub const EFFECT_MAX_TICKS: u64 = 600;

/// Boxes of bones written while a measurement is open, per grid entity (inclusive). Empty and
/// not recording otherwise.
#[derive(Resource, Default, Debug)]
pub struct EffectTouched {
    /// Whether the systems record (a measurement is open).
    pub on: bool,
    /// The boxes written since the measurement opened.
    pub boxes: Vec<(Entity, IVec3, IVec3)>,
}

/// Starts the [`EffectTouched`] log in `sim`'s world (nothing is added to its schedule:
/// [`record_tick`] reads each tick's boxes after the tick).
pub fn follow(sim: &mut Simulation) {
    sim.world.init_resource::<EffectTouched>();
}

/// Copies the boxes the tick just run wrote (`BoneStorage::written_last_tick`) into the log,
/// while a measurement is open. Call after every tick.
pub fn record_tick(world: &mut World) {
    if !world.get_resource::<EffectTouched>().is_some_and(|l| l.on) {
        return;
    }
    let mut q = world.query::<(Entity, &BoneStorage)>();
    let written: Vec<(Entity, IVec3, IVec3)> = q
        .iter(world)
        .flat_map(|(e, bones)| bones.written_last_tick().map(move |(lo, hi)| (e, lo, hi)))
        .collect();
    world.resource_mut::<EffectTouched>().boxes.extend(written);
}

/// A measurement opened when a tool's events were queued.
#[derive(Debug)]
pub struct Measuring {
    tool: Tool,
    grid: Entity,
    cell: IVec3,
    /// The tick whose run applies the events (1 = the first).
    applied_at: u64,
    blocks_before: usize,
    /// The targeted block's integrity before, if a block tool targets one.
    integrity_before: Option<f32>,
    bones_before: BoneStorage,
    /// The spawn number the action's round or body gets (or a later one).
    spawned_from: u64,
}

/// What an action did.
#[derive(Clone, Debug, PartialEq)]
pub struct Effect {
    /// The tool.
    pub tool: Tool,
    /// The cell clicked.
    pub cell: IVec3,
    /// The tick that applied the events.
    pub applied_at: u64,
    /// Whether a round or thrown body is still in flight (the numbers come when it is done).
    pub in_flight: bool,
    /// Blocks of the grid before minus after.
    pub blocks_lost: i64,
    /// The targeted block's integrity after and its type's full integrity (block tools,
    /// the block still standing).
    pub integrity_left: Option<(f32, f32)>,
    /// Bones whose offset changed.
    pub bones_moved: u64,
    /// The largest change in |offset| among them, metres.
    pub largest_dent_m: f32,
}

impl Effect {
    /// The status line: `destroy at cell (8, 8, 4): 1 block lost, 37 bones moved, largest
    /// dent 0.214 m`.
    pub fn text(&self) -> String {
        let tool = self.tool.label().to_ascii_lowercase();
        let head = if is_block_tool(self.tool) {
            let c = self.cell;
            format!("{tool} at cell ({}, {}, {})", c.x, c.y, c.z)
        } else {
            tool
        };
        if self.in_flight {
            return format!(
                "{head}: in flight since tick {} (results when it lands)",
                self.applied_at
            );
        }
        let mut parts = Vec::new();
        if let Some((left, full)) = self.integrity_left {
            parts.push(format!("integrity {} of {} left", number(left), number(full)));
        }
        let plural =
            |n: i64, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
        parts.push(plural(self.blocks_lost, "block lost", "blocks lost"));
        parts.push(plural(self.bones_moved as i64, "bone moved", "bones moved"));
        if self.bones_moved > 0 {
            parts.push(format!("largest dent {:.3} m", self.largest_dent_m));
        }
        format!("{head}: {}", parts.join(", "))
    }
}

/// Whether `tool` targets the block clicked (its integrity is reported).
fn is_block_tool(tool: Tool) -> bool {
    matches!(tool, Tool::Destroy | Tool::Remove | Tool::Grind | Tool::Damage | Tool::Repair)
}

/// A number without a needless fraction: `40`, `12.5`.
fn number(v: f32) -> String {
    if v == v.round() { format!("{v:.0}") } else { format!("{v:.2}") }
}

fn integrity_at(world: &World, grid: Entity, cell: IVec3) -> Option<f32> {
    let (e, _) = world.get::<BlockGrid>(grid)?.block_at(cell)?;
    world.get::<Integrity>(e).map(|i| i.0)
}

/// Whether a round or body spawned at or after `from` is still in flight.
fn in_flight(world: &mut World, from: u64) -> bool {
    world.query::<&Projectile>().iter(world).any(|p| p.id >= from)
        || world.query::<&Impactor>().iter(world).any(|i| i.id >= from)
}

impl Measuring {
    /// Opens a measurement of `tool`'s events on `cell` of `grid`, to be applied by the next
    /// tick of `world` (copies the grid's bones as they are, and starts the touched log).
    pub fn open(world: &mut World, tool: Tool, grid: GridId, cell: IVec3) -> Option<Self> {
        let entity = world.query::<(Entity, &GridId)>().iter(world).find(|(_, g)| **g == grid)?.0;
        let blocks_before = world.get::<BlockGrid>(entity)?.len();
        let bones_before = world.get::<BoneStorage>(entity)?.clone();
        let integrity_before =
            if is_block_tool(tool) { integrity_at(world, entity, cell) } else { None };
        let applied_at = world.resource::<SimulationTick>().0 + 1;
        let spawned_from = world.get_resource::<SpawnCounter>().map_or(0, |c| c.0);
        let mut log = world.get_resource_or_insert_with(EffectTouched::default);
        log.on = true;
        log.boxes.clear();
        Some(Self {
            tool,
            grid: entity,
            cell,
            applied_at,
            blocks_before,
            integrity_before,
            bones_before,
            spawned_from,
        })
    }

    /// After a tick of `world` (its tick count `tick`): what happened, and whether the
    /// measurement is done (then the touched log is emptied and stops).
    pub fn after_tick(&self, world: &mut World, tick: u64) -> Effect {
        let mut effect = Effect {
            tool: self.tool,
            cell: self.cell,
            applied_at: self.applied_at,
            in_flight: false,
            blocks_lost: 0,
            integrity_left: None,
            bones_moved: 0,
            largest_dent_m: 0.0,
        };
        let blocks_after = world.get::<BlockGrid>(self.grid).map_or(0, BlockGrid::len);
        let open = tick < self.applied_at + EFFECT_MAX_TICKS
            && match self.tool {
                Tool::Shoot => in_flight(world, self.spawned_from),
                Tool::Throw => {
                    let touched = world
                        .get_resource::<EffectTouched>()
                        .is_some_and(|l| l.boxes.iter().any(|(e, _, _)| *e == self.grid));
                    !touched
                        && blocks_after == self.blocks_before
                        && in_flight(world, self.spawned_from)
                }
                _ => false,
            };
        if open {
            effect.in_flight = true;
            return effect;
        }
        effect.blocks_lost = self.blocks_before as i64 - blocks_after as i64;
        if self.integrity_before.is_some()
            && let Some(now) = integrity_at(world, self.grid, self.cell)
            && let Some((_, block)) =
                world.get::<BlockGrid>(self.grid).and_then(|g| g.block_at(self.cell))
        {
            let full = world.resource::<SimulationConfiguration>().block(block.kind).integrity;
            effect.integrity_left = Some((now, full));
        }
        let boxes = {
            let mut log = world.resource_mut::<EffectTouched>();
            log.on = false;
            std::mem::take(&mut log.boxes)
        };
        let mut boxes: Vec<(IVec3, IVec3)> = boxes
            .into_iter()
            .filter(|(e, _, _)| *e == self.grid)
            .map(|(_, lo, hi)| (lo, hi))
            .collect();
        boxes.sort_by_key(|(lo, hi)| (lo.to_array(), hi.to_array()));
        boxes.dedup();
        if let Some(after) = world.get::<BoneStorage>(self.grid) {
            let mut moved: BTreeSet<[i32; 3]> = BTreeSet::new();
            let mut largest = 0.0f32;
            for (lo, hi) in boxes {
                for z in lo.z..=hi.z {
                    for y in lo.y..=hi.y {
                        for x in lo.x..=hi.x {
                            let b = IVec3::new(x, y, z);
                            let (was, now) = (self.bones_before.get(b), after.get(b));
                            if was != now && moved.insert(b.to_array()) {
                                largest = largest.max((now.length() - was.length()).abs());
                            }
                        }
                    }
                }
            }
            effect.bones_moved = moved.len() as u64;
            effect.largest_dent_m = largest;
        }
        effect
    }
}
