//! Turning a loaded scenario into a running simulation.

use super::spec::*;
use super::{LoadedScenario, ScenarioError};
use bevy_ecs::prelude::World;
use dentlab_components::config::FieldIssue;
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// A simulation built from a scenario, with its timeline.
pub struct BuiltScenario {
    /// The simulation, before its first tick.
    pub sim: Simulation,
    /// Events per tick, in order.
    pub timeline: Vec<(u64, SimEvent)>,
    /// The timeline's configuration changes (`Configure` events), in order: each applied
    /// over the configuration in force before the systems of its tick run.
    pub configs: Vec<(u64, ConfigSections)>,
}

fn v3(m: Metres) -> Vec3 {
    Vec3::new(m.0, m.1, m.2)
}
fn c3(c: Cell) -> IVec3 {
    IVec3::new(c.0, c.1, c.2)
}

/// Every block a spec places: (minimum cell). A spec with a zero count places nothing and
/// walks nothing (`count: (0, 2147483647, 2147483647)` must not loop over its other axes).
fn expand(spec: &BlockSpec) -> (String, BlockSize, Vec<IVec3>) {
    let mut out = Vec::new();
    let empty = match spec {
        BlockSpec::Block { .. } => false,
        BlockSpec::Fill { count, .. } | BlockSpec::Hull { count, .. } => {
            count.0 <= 0 || count.1 <= 0 || count.2 <= 0
        }
        BlockSpec::Wall { count, .. } => count.0 <= 0 || count.1 <= 0,
        BlockSpec::Row { count, .. } => *count <= 0,
    };
    if empty {
        let (BlockSpec::Block { kind, size, .. }
        | BlockSpec::Fill { kind, size, .. }
        | BlockSpec::Hull { kind, size, .. }
        | BlockSpec::Wall { kind, size, .. }
        | BlockSpec::Row { kind, size, .. }) = spec;
        return (kind.clone(), *size, out);
    }
    match spec {
        BlockSpec::Block { kind, size, at } => (kind.clone(), *size, vec![c3(*at)]),
        BlockSpec::Fill { kind, size, from, count } => {
            let n = size.cells();
            for z in 0..count.2 {
                for y in 0..count.1 {
                    for x in 0..count.0 {
                        out.push(c3(*from) + IVec3::new(x, y, z) * n);
                    }
                }
            }
            (kind.clone(), *size, out)
        }
        BlockSpec::Hull { kind, size, from, count, thickness } => {
            let n = size.cells();
            let t = *thickness;
            for z in 0..count.2 {
                for y in 0..count.1 {
                    for x in 0..count.0 {
                        let edge = |v: i32, c: i32| v < t || v >= c - t;
                        if edge(x, count.0) || edge(y, count.1) || edge(z, count.2) {
                            out.push(c3(*from) + IVec3::new(x, y, z) * n);
                        }
                    }
                }
            }
            (kind.clone(), *size, out)
        }
        BlockSpec::Wall { kind, size, from, normal, count } => {
            let n = size.cells();
            let (a, b) = match normal {
                Axis::X => (1, 2),
                Axis::Y => (0, 2),
                Axis::Z => (0, 1),
            };
            for j in 0..count.1 {
                for i in 0..count.0 {
                    let mut o = IVec3::ZERO;
                    o[a] = i * n;
                    o[b] = j * n;
                    out.push(c3(*from) + o);
                }
            }
            (kind.clone(), *size, out)
        }
        BlockSpec::Row { kind, size, from, axis, count } => {
            for i in 0..*count {
                let mut o = IVec3::ZERO;
                o[axis.index()] = i * size.cells();
                out.push(c3(*from) + o);
            }
            (kind.clone(), *size, out)
        }
    }
}

/// Whether an event's points are in world metres (`world: true`).
fn in_world(e: &ScenarioEvent) -> bool {
    matches!(
        e,
        ScenarioEvent::Explosion { world: true, .. }
            | ScenarioEvent::Fire { world: true, .. }
            | ScenarioEvent::Impact { world: true, .. }
            | ScenarioEvent::Throw { world: true, .. }
    )
}

/// The events a timeline entry makes in `world` (its grids built): [`to_sim_event`]'s for an
/// event in grid metres; for one in world metres (`world: true`), its points turned into the
/// named grid's metres by the grid's placement (directions, normals and velocities turned
/// only), and an explosion one per grid within its radius
/// ([`crate::world::world_explosion`], in [`GridId`] order; none when it reaches no grid).
pub fn to_sim_events(
    e: &ScenarioEvent,
    config: &SimulationConfiguration,
    world: &mut World,
) -> Vec<SimEvent> {
    let Some(event) = to_sim_event(e, config) else {
        return Vec::new();
    };
    if !in_world(e) {
        return vec![event];
    }
    let p = |world: &mut World, grid: GridId| crate::world::placement_of(world, grid);
    match event {
        SimEvent::Explosion(x) => crate::world::world_explosion(world, x.centre_m, &x),
        SimEvent::FireProjectile(mut f) => {
            let p = p(world, f.grid);
            f.origin_m = p.to_grid(f.origin_m);
            f.direction = p.direction_to_grid(f.direction);
            vec![SimEvent::FireProjectile(f)]
        }
        SimEvent::Impact(mut i) => {
            let p = p(world, i.grid);
            i.point_m = p.to_grid(i.point_m);
            i.normal = p.direction_to_grid(i.normal);
            vec![SimEvent::Impact(i)]
        }
        SimEvent::ThrowImpactor(mut t) => {
            let p = p(world, t.grid);
            t.origin_m = p.to_grid(t.origin_m);
            t.velocity_mps = p.direction_to_grid(t.velocity_mps);
            vec![SimEvent::ThrowImpactor(t)]
        }
        other => vec![other],
    }
}

/// The event a timeline entry makes (`None` for `Configure`, which changes the configuration
/// rather than making an event; see [`BuiltScenario::configs`]), its points as given (for an
/// event in world metres, [`to_sim_events`] turns them into the grids').
pub fn to_sim_event(e: &ScenarioEvent, config: &SimulationConfiguration) -> Option<SimEvent> {
    let block = |grid: u32, cell: Cell, action| {
        SimEvent::Block(BlockEvent { grid: GridId(grid), cell: c3(cell), action })
    };
    Some(match e.clone() {
        ScenarioEvent::Configure { .. } => return None,
        ScenarioEvent::DestroyByDamage { grid, cell } => {
            block(grid, cell, BlockAction::DestroyByDamage)
        }
        ScenarioEvent::Damage { grid, cell, amount } => {
            block(grid, cell, BlockAction::Damage(amount))
        }
        ScenarioEvent::Remove { grid, cell } => block(grid, cell, BlockAction::Remove),
        ScenarioEvent::Grind { grid, cell, amount } => {
            block(grid, cell, BlockAction::Grind(amount))
        }
        ScenarioEvent::Repair { grid, cell, fraction } => {
            block(grid, cell, BlockAction::Repair(fraction))
        }
        ScenarioEvent::Explosion {
            grid,
            at,
            kind,
            radius_m,
            damage,
            deformation_intensity,
            falloff,
            ..
        } => {
            let t = config.explosion.types.iter().find(|t| t.name == kind).cloned().unwrap_or(
                ExplosionType {
                    name: kind,
                    radius_m: 1.0,
                    damage: 0.0,
                    deformation_intensity: 0.0,
                    falloff: Falloff::Linear,
                },
            );
            SimEvent::Explosion(Explosion {
                grid: GridId(grid),
                centre_m: v3(at),
                radius_m: radius_m.unwrap_or(t.radius_m),
                damage: damage.unwrap_or(t.damage),
                deformation_intensity: deformation_intensity.unwrap_or(t.deformation_intensity),
                falloff: falloff.unwrap_or(t.falloff),
            })
        }
        ScenarioEvent::Fire { grid, from, direction, kind, speed_mps, .. } => {
            SimEvent::FireProjectile(FireProjectile {
                grid: GridId(grid),
                origin_m: v3(from),
                direction: v3(direction),
                kind,
                speed_mps,
            })
        }
        ScenarioEvent::Impact { grid, at, normal, impulse, .. } => SimEvent::Impact(Impact {
            grid: GridId(grid),
            point_m: v3(at),
            normal: v3(normal).normalize_or_zero(),
            impulse,
        }),
        ScenarioEvent::Throw { grid, from, velocity, mass_kg, radius_m, restitution, .. } => {
            SimEvent::ThrowImpactor(ThrowImpactor {
                grid: GridId(grid),
                origin_m: v3(from),
                velocity_mps: v3(velocity),
                mass_kg,
                radius_m,
                restitution,
            })
        }
    })
}

/// Builds the simulation; overlapping blocks are all reported, with their field paths.
pub fn build_simulation(
    loaded: &LoadedScenario,
    seed: Option<u64>,
) -> Result<BuiltScenario, ScenarioError> {
    let s = &loaded.scenario;
    let mut sim = match &s.start_from {
        // The snapshot's world, seed and step (`--seed` still overrides the seed).
        Some(file) => {
            let path = super::start_from_path(&loaded.path, file);
            let mut sim =
                crate::snapshot::load_state(&path)?.restore().map_err(|e| e.in_file(&path))?;
            if let Some(seed) = seed {
                sim.world.insert_resource(ScenarioSeed(seed));
            }
            sim
        }
        None => {
            let mut sim = Simulation::new(loaded.config.clone(), seed.unwrap_or(s.seed));
            sim.world.insert_resource(FixedStep(1.0 / s.tick_rate as f32));
            sim
        }
    };
    let mut issues = Vec::new();
    for (gi, g) in s.grids.iter().enumerate() {
        let grid = sim.spawn_grid(GridId(g.id));
        if let Some(p) = g.placement.as_ref().and_then(|p| p.placement()) {
            sim.world.entity_mut(grid).insert(p);
        }
        // Every block of the grid at once when all its kinds are known and it all fits (the
        // same world as placing them one by one); otherwise one by one, for every error.
        let config = sim.world.resource::<SimulationConfiguration>();
        let kinds: Option<Vec<(IVec3, BlockKindId)>> = g
            .blocks
            .iter()
            .map(|spec| {
                let (kind, size, mins) = expand(spec);
                let kind = config.block_kind(&kind, size)?;
                Some(mins.into_iter().map(move |m| (m, kind)))
            })
            .collect::<Option<Vec<_>>>()
            .map(|all| all.into_iter().flatten().collect());
        if kinds.is_some_and(|k| sim.place_many(grid, &k).is_ok()) {
            continue;
        }
        for (bi, spec) in g.blocks.iter().enumerate() {
            let (kind, size, mins) = expand(spec);
            for min in mins {
                if let Err(e) = sim.place(grid, &kind, size, min) {
                    issues.push(FieldIssue {
                        path: format!("grids[{gi}].blocks[{bi}]"),
                        message: e.to_string(),
                    });
                    if issues.len() >= 100 {
                        issues.push(FieldIssue {
                            path: "grids".into(),
                            message: "… stopping after 100 placement errors".into(),
                        });
                        return Err(ScenarioError::Invalid { path: loaded.path.clone(), issues });
                    }
                }
            }
        }
    }
    if !issues.is_empty() {
        return Err(ScenarioError::Invalid { path: loaded.path.clone(), issues });
    }
    // Each event is resolved (types to their values) under the configuration in force at its
    // tick.
    let mut in_force = ConfigCursor::new(s, &loaded.config);
    let mut timeline = Vec::new();
    for (i, e) in s.events.iter().enumerate() {
        let config = in_force.at(e.tick);
        let made = to_sim_events(&e.event, config, &mut sim.world);
        // An event in world metres is checked again in its grid's metres (a point within the
        // world's limits may lie beyond them from a grid placed far out).
        if in_world(&e.event) {
            for x in &made {
                x.check(config, &format!("events[{i}].event"), &mut issues);
            }
        }
        timeline.extend(made.into_iter().map(|x| (e.tick, x)));
    }
    if !issues.is_empty() {
        return Err(ScenarioError::Invalid { path: loaded.path.clone(), issues });
    }
    let configs = s
        .events
        .iter()
        .filter_map(|e| match &e.event {
            ScenarioEvent::Configure { config } => Some((e.tick, config.clone())),
            _ => None,
        })
        .collect();
    Ok(BuiltScenario { sim, timeline, configs })
}

impl BuiltScenario {
    /// Runs `ticks` ticks, feeding the timeline (its `Configure` changes at the start of their
    /// ticks, before any system runs); calls `each(tick_done, sim)` after every tick.
    pub fn run(&mut self, ticks: u64, each: impl FnMut(u64, &mut Simulation)) {
        self.run_range(0, ticks, each);
    }

    /// Runs ticks `from..to` (the simulation is at tick `from`, e.g. restored from a
    /// snapshot), feeding the timeline's entries of those ticks as [`Self::run`] does; the
    /// entries before `from` are taken as already applied.
    pub fn run_range(&mut self, from: u64, to: u64, mut each: impl FnMut(u64, &mut Simulation)) {
        let mut next = self.timeline.partition_point(|e| e.0 < from);
        let mut next_config = self.configs.partition_point(|c| c.0 < from);
        for t in from..to {
            self.configure(t, &mut next_config);
            while next < self.timeline.len() && self.timeline[next].0 == t {
                self.sim.push_event(self.timeline[next].1.clone());
                next += 1;
            }
            self.sim.step();
            each(t + 1, &mut self.sim);
        }
    }

    /// Applies the configuration changes of tick `t` (0-based, about to run), from `*next`
    /// on in [`Self::configs`] (advanced past them), over the simulation's configuration.
    /// Returns the configuration now in force if it changed (it is replaced only then).
    pub fn configure(&mut self, t: u64, next: &mut usize) -> Option<SimulationConfiguration> {
        let mut changed: Option<SimulationConfiguration> = None;
        while *next < self.configs.len() && self.configs[*next].0 <= t {
            if self.configs[*next].0 == t {
                let c = changed.get_or_insert_with(|| {
                    self.sim.world.resource::<SimulationConfiguration>().clone()
                });
                self.configs[*next].1.apply(c);
            }
            *next += 1;
        }
        let c = changed?;
        if *self.sim.world.resource::<SimulationConfiguration>() == c {
            return None;
        }
        self.sim.world.insert_resource(c.clone());
        Some(c)
    }
}
