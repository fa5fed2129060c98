//! The sandbox's tools: what a click on a picked cell turns into. Every tool but Place and
//! Inspect makes [`SimEvent`]s, exactly those a scenario's timeline makes, so a session is a
//! replay; Place edits the scenario's start and re-runs the session (see
//! [`super::session::Session::replace_scenario`]).

use super::view::Hit;
use crate::scenario::{BlockSpec, Cell, LoadedScenario, ScenarioEvent};
use dentlab_components::config::SimulationConfiguration;
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// A tool of the toolbar.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tool {
    /// Look at a bone: its offset and which triggers moved it.
    #[default]
    Inspect,
    /// Destroy the block by damage (corner/edge pattern and random pass).
    Destroy,
    /// Remove the block (no bone moves).
    Remove,
    /// Grind the block by an amount of integrity.
    Grind,
    /// Deal an amount of damage.
    Damage,
    /// Repair the block's bones by a fraction.
    Repair,
    /// Fire a projectile from the camera at the point.
    Shoot,
    /// An explosion at the point.
    Explosion,
    /// A light impact at the point.
    Impact,
    /// Throw a body from the camera at the point.
    Throw,
    /// Place a block on the face clicked.
    Place,
}

impl Tool {
    /// Every tool, in toolbar order.
    pub const ALL: [Tool; 11] = [
        Tool::Inspect,
        Tool::Destroy,
        Tool::Remove,
        Tool::Grind,
        Tool::Damage,
        Tool::Repair,
        Tool::Shoot,
        Tool::Explosion,
        Tool::Impact,
        Tool::Throw,
        Tool::Place,
    ];

    /// Toolbar label.
    pub fn label(self) -> &'static str {
        match self {
            Tool::Inspect => "Inspect",
            Tool::Destroy => "Destroy",
            Tool::Remove => "Remove",
            Tool::Grind => "Grind",
            Tool::Damage => "Damage",
            Tool::Repair => "Repair",
            Tool::Shoot => "Shoot",
            Tool::Explosion => "Explode",
            Tool::Impact => "Impact",
            Tool::Throw => "Throw",
            Tool::Place => "Place",
        }
    }

    /// Keyboard shortcut (digit row, then letters).
    pub fn key(self) -> &'static str {
        match self {
            Tool::Inspect => "1",
            Tool::Destroy => "2",
            Tool::Remove => "3",
            Tool::Grind => "4",
            Tool::Damage => "5",
            Tool::Repair => "6",
            Tool::Shoot => "7",
            Tool::Explosion => "8",
            Tool::Impact => "9",
            Tool::Throw => "0",
            Tool::Place => "B",
        }
    }

    /// One line on what it does.
    pub fn help(self) -> &'static str {
        match self {
            Tool::Inspect => "click a bone: its offset and the triggers that moved it",
            Tool::Destroy => "destroy the block by damage: corner/edge pattern + random pass",
            Tool::Remove => "remove the block (as a player would): no bone moves",
            Tool::Grind => "grind the block by an amount of integrity; removed at zero",
            Tool::Damage => "deal damage; destroyed by damage at zero integrity",
            Tool::Repair => "weld: the block's bones move a fraction of the way back to rest",
            Tool::Shoot => "fire a projectile from the camera through the cursor",
            Tool::Explosion => "explode at the point (the rings show the falloff)",
            Tool::Impact => "a light impact on the face (cosmetic dent or damage)",
            Tool::Throw => "throw a body from the camera at the point",
            Tool::Place => "place a block on the face clicked (edits the scenario's start)",
        }
    }
}

/// The tools' parameters, as the side panel edits them.
#[derive(Clone, Debug, PartialEq)]
pub struct ToolParams {
    /// Grind amount (integrity).
    pub grind: f32,
    /// Damage amount.
    pub damage: f32,
    /// Repair fraction, 0..=1.
    pub repair: f32,
    /// Projectile type name.
    pub projectile: String,
    /// Muzzle speed, m/s (`None`: the type's).
    pub projectile_speed: Option<f32>,
    /// Explosion radius, m.
    pub explosion_radius: f32,
    /// Explosion damage at the centre.
    pub explosion_damage: f32,
    /// Explosion deformation intensity, 0..=1 of `MaxBoneOffset`.
    pub explosion_intensity: f32,
    /// Explosion falloff.
    pub explosion_falloff: Falloff,
    /// Light impact impulse, N·s.
    pub impulse: f32,
    /// Thrown body: mass, radius, speed, restitution.
    pub throw_mass_kg: f32,
    /// Thrown body radius, m.
    pub throw_radius_m: f32,
    /// Thrown body speed, m/s.
    pub throw_speed: f32,
    /// Thrown body restitution.
    pub throw_restitution: f32,
    /// Block type to place.
    pub place_kind: String,
    /// Block size to place.
    pub place_size: BlockSize,
}

impl ToolParams {
    /// Defaults from a configuration (its first projectile and explosion types).
    pub fn from_config(c: &SimulationConfiguration) -> Self {
        let x = c.explosion.types.first();
        Self {
            grind: 50.0,
            damage: 100.0,
            repair: 0.5,
            projectile: c
                .projectiles
                .definitions
                .first()
                .map(|p| p.name.clone())
                .unwrap_or_default(),
            projectile_speed: None,
            explosion_radius: x.map_or(5.0, |t| t.radius_m),
            explosion_damage: x.map_or(300.0, |t| t.damage),
            explosion_intensity: x.map_or(0.5, |t| t.deformation_intensity),
            explosion_falloff: x.map_or(Falloff::Linear, |t| t.falloff.clone()),
            impulse: (c.grid_impact_damage_settings.min_cosmetic_deformation_impulse
                + c.grid_impact_damage_settings.max_cosmetic_deformation_impulse)
                * 0.5,
            throw_mass_kg: 200.0,
            throw_radius_m: 0.5,
            throw_speed: 20.0,
            throw_restitution: 0.2,
            place_kind: c.blocks.first().map(|b| b.name.clone()).unwrap_or_default(),
            place_size: BlockSize::One,
        }
    }
}

/// What a click does.
#[derive(Clone, Debug, PartialEq)]
pub enum ToolAction {
    /// Inputs for the next tick.
    Events(Vec<SimEvent>),
    /// A block to add to the scenario's start.
    Place(BlockSpec),
    /// Inspect this bone of this grid.
    Inspect(GridId, IVec3),
    /// Nothing: the parameters make an input the checks refuse (what was expected, for the
    /// status line).
    Refused(String),
    /// Nothing.
    None,
}

/// What `tool` does on `hit`, seen from `eye`, under `config` (the configuration in force):
/// the events it makes pass the checks every input passes ([`SimEvent::check`]), a block to
/// place lies within the coordinate limit, or nothing happens and [`ToolAction::Refused`]
/// says why.
pub fn act(
    tool: Tool,
    p: &ToolParams,
    hit: &Hit,
    eye: Vec3,
    config: &SimulationConfiguration,
) -> ToolAction {
    let action = make(tool, p, hit, eye);
    let mut issues = Vec::new();
    match &action {
        ToolAction::Events(events) => {
            for e in events {
                e.check(config, tool.label(), &mut issues);
            }
        }
        ToolAction::Place(BlockSpec::Block { at, .. }) => {
            dentlab_components::limits::cell(&mut issues, "place", [at.0, at.1, at.2]);
        }
        _ => {}
    }
    match issues.first() {
        None => action,
        Some(i) => ToolAction::Refused(format!("not done: {i}")),
    }
}

/// What `tool` does on `hit` in `world`, seen from `eye_world` (world metres): [`act`] with
/// the eye in the hit grid's metres (its placement), so Shoot and Throw come from the camera
/// whatever the grid's place; an explosion reaches every grid whose placed box is within its
/// radius ([`crate::world::world_explosion`]), each grid's event in its own metres.
pub fn act_in(
    tool: Tool,
    p: &ToolParams,
    hit: &Hit,
    eye_world: Vec3,
    config: &SimulationConfiguration,
    world: &mut bevy_ecs::world::World,
) -> ToolAction {
    let placement = crate::world::placement_of(world, hit.grid);
    let action = act(tool, p, hit, placement.to_grid(eye_world), config);
    match action {
        ToolAction::Events(events) if tool == Tool::Explosion => {
            let Some(SimEvent::Explosion(x)) = events.first() else {
                return ToolAction::Events(events);
            };
            let mut all = crate::world::world_explosion(world, placement.to_world(x.centre_m), x);
            // The hit grid's own event as the click made it (not through world metres and
            // back, which may round); it is always within reach (the centre is on its face).
            all.retain(|e| !matches!(e, SimEvent::Explosion(o) if o.grid == hit.grid));
            let at =
                all.partition_point(|e| matches!(e, SimEvent::Explosion(o) if o.grid < hit.grid));
            all.insert(at, events[0].clone());
            // The other grids' events pass the same checks as the hit grid's.
            let mut issues = Vec::new();
            for e in &all {
                e.check(config, tool.label(), &mut issues);
            }
            match issues.first() {
                None => ToolAction::Events(all),
                Some(i) => ToolAction::Refused(format!("not done: {i}")),
            }
        }
        other => other,
    }
}

fn make(tool: Tool, p: &ToolParams, hit: &Hit, eye: Vec3) -> ToolAction {
    let block = |action| {
        ToolAction::Events(vec![SimEvent::Block(BlockEvent {
            grid: hit.grid,
            cell: hit.cell,
            action,
        })])
    };
    let dir = (hit.point - eye).normalize_or(-hit.normal);
    match tool {
        Tool::Inspect => ToolAction::Inspect(hit.grid, super::view::nearest_bone(hit.point)),
        Tool::Destroy => block(BlockAction::DestroyByDamage),
        Tool::Remove => block(BlockAction::Remove),
        Tool::Grind => block(BlockAction::Grind(p.grind)),
        Tool::Damage => block(BlockAction::Damage(p.damage)),
        Tool::Repair => block(BlockAction::Repair(p.repair.clamp(0.0, 1.0))),
        Tool::Shoot => ToolAction::Events(vec![SimEvent::FireProjectile(FireProjectile {
            grid: hit.grid,
            // From a little in front of the face, so the round starts outside the grid.
            origin_m: hit.point - dir * 3.0,
            direction: dir,
            kind: p.projectile.clone(),
            speed_mps: p.projectile_speed,
        })]),
        Tool::Explosion => ToolAction::Events(vec![SimEvent::Explosion(Explosion {
            grid: hit.grid,
            centre_m: hit.point,
            radius_m: p.explosion_radius,
            damage: p.explosion_damage,
            deformation_intensity: p.explosion_intensity,
            falloff: p.explosion_falloff.clone(),
        })]),
        Tool::Impact => ToolAction::Events(vec![SimEvent::Impact(Impact {
            grid: hit.grid,
            point_m: hit.point,
            normal: hit.normal,
            impulse: p.impulse,
        })]),
        Tool::Throw => {
            let start = hit.point - dir * (3.0 + p.throw_radius_m);
            ToolAction::Events(vec![SimEvent::ThrowImpactor(ThrowImpactor {
                grid: hit.grid,
                origin_m: start,
                velocity_mps: dir * p.throw_speed,
                mass_kg: p.throw_mass_kg,
                radius_m: p.throw_radius_m,
                restitution: p.throw_restitution,
            })])
        }
        Tool::Place => {
            let at = place_min(p.place_size, hit);
            ToolAction::Place(BlockSpec::Block {
                kind: p.place_kind.clone(),
                size: p.place_size,
                at: (at.x, at.y, at.z),
            })
        }
    }
}

/// The minimum cell of the block of `size` Place puts on `hit`'s face: the cell just outside
/// the face clicked, snapped to the size's own grid, kept off the clicked cell's block along
/// the normal.
pub fn place_min(size: BlockSize, hit: &Hit) -> IVec3 {
    let n = size.cells();
    let nrm = hit.normal.round().as_ivec3();
    let outside = hit.cell + nrm;
    let mut at = outside.div_euclid(IVec3::splat(n)) * n;
    for a in 0..3 {
        if nrm[a] > 0 {
            at[a] = at[a].max(outside[a]);
        } else if nrm[a] < 0 {
            at[a] = at[a].min(outside[a] - n + 1);
        }
    }
    at
}

/// The scenario with `spec` added to grid `grid`'s blocks (`None` if there is no such grid).
pub fn with_block(
    loaded: &LoadedScenario,
    grid: GridId,
    spec: BlockSpec,
) -> Option<LoadedScenario> {
    let mut l = loaded.clone();
    let g = l.scenario.grids.iter_mut().find(|g| g.id == grid.0)?;
    g.blocks.push(spec);
    Some(l)
}

/// A session input as a scenario timeline event (for "export as scenario").
pub fn to_scenario_event(e: &SimEvent, config: &SimulationConfiguration) -> ScenarioEvent {
    let m = |v: Vec3| (v.x, v.y, v.z);
    match e.clone() {
        SimEvent::Block(b) => {
            let (grid, cell): (u32, Cell) = (b.grid.0, (b.cell.x, b.cell.y, b.cell.z));
            match b.action {
                BlockAction::DestroyByDamage => ScenarioEvent::DestroyByDamage { grid, cell },
                BlockAction::Damage(amount) => ScenarioEvent::Damage { grid, cell, amount },
                BlockAction::Remove => ScenarioEvent::Remove { grid, cell },
                BlockAction::Grind(amount) => ScenarioEvent::Grind { grid, cell, amount },
                BlockAction::Repair(fraction) => ScenarioEvent::Repair { grid, cell, fraction },
            }
        }
        SimEvent::Explosion(x) => ScenarioEvent::Explosion {
            grid: x.grid.0,
            at: m(x.centre_m),
            kind: config.explosion.types.first().map(|t| t.name.clone()).unwrap_or_default(),
            radius_m: Some(x.radius_m),
            damage: Some(x.damage),
            deformation_intensity: Some(x.deformation_intensity),
            falloff: Some(x.falloff),
            world: false,
        },
        SimEvent::Impact(i) => ScenarioEvent::Impact {
            grid: i.grid.0,
            at: m(i.point_m),
            normal: m(i.normal),
            impulse: i.impulse,
            world: false,
        },
        SimEvent::FireProjectile(f) => ScenarioEvent::Fire {
            grid: f.grid.0,
            from: m(f.origin_m),
            direction: m(f.direction),
            kind: f.kind,
            speed_mps: f.speed_mps,
            world: false,
        },
        SimEvent::ThrowImpactor(t) => ScenarioEvent::Throw {
            grid: t.grid.0,
            from: m(t.origin_m),
            velocity: m(t.velocity_mps),
            mass_kg: t.mass_kg,
            radius_m: t.radius_m,
            restitution: t.restitution,
            world: false,
        },
    }
}
