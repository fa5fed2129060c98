//! The scenario schema (see `docs/scenarios.md`).

use super::{MAX_BLOCKS, MAX_CELLS, MAX_COORD, MAX_EVENTS, MAX_TICKS};
use dentlab_components::config::*;
use dentlab_components::{BlockDefinition, BlockSize, Falloff};
use serde::{Deserialize, Serialize};

/// Integer cell coordinates `(x, y, z)`.
pub type Cell = (i32, i32, i32);
/// A point or vector in metres `(x, y, z)`.
pub type Metres = (f32, f32, f32);

fn default_tick_rate() -> u32 {
    60
}

/// A scenario: what to build, what happens when, how long to run, what to expect.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// What it shows.
    #[serde(default)]
    pub description: String,
    /// Seed of every random stream.
    #[serde(default)]
    pub seed: u64,
    /// Ticks per simulated second (1..=1000). Default 60.
    #[serde(default = "default_tick_rate")]
    pub tick_rate: u32,
    /// A configuration file (RON), relative to the scenario file.
    #[serde(default)]
    pub config_file: Option<String>,
    /// Inline configuration sections; each one given replaces the file's (or default) section.
    #[serde(default)]
    pub config: Option<ConfigSections>,
    /// The grids and their blocks.
    pub grids: Vec<GridSpec>,
    /// The timeline, in tick order.
    #[serde(default)]
    pub events: Vec<TimedEvent>,
    /// How many ticks to run.
    pub ticks: u64,
    /// Checks that must hold.
    #[serde(default)]
    pub expect: Vec<Expectation>,
    /// Where the renderer's camera is (`dentlab run --png`); framed automatically if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraSpec>,
}

fn default_fov_deg() -> f32 {
    45.0
}

/// A camera: eye and target in grid metres, vertical field of view in degrees (default 45).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Eye position.
    pub eye: Metres,
    /// The point at the centre of the picture.
    pub target: Metres,
    /// Vertical field of view, 1..=170 degrees.
    #[serde(default = "default_fov_deg")]
    pub fov_deg: f32,
}

/// Configuration sections given inline in a scenario.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConfigSections {
    /// Replaces `cube_grid_deformation`.
    pub cube_grid_deformation: Option<CubeGridDeformationConfiguration>,
    /// Replaces `bone_deformation`.
    pub bone_deformation: Option<BoneDeformationConfiguration>,
    /// Replaces `random_deformation`.
    pub random_deformation: Option<RandomDeformationConfiguration>,
    /// Replaces `explosion`.
    pub explosion: Option<ExplosionConfiguration>,
    /// Replaces `projectiles`.
    pub projectiles: Option<ProjectileConfiguration>,
    /// Replaces `grid_impact_damage_settings`.
    pub grid_impact_damage_settings: Option<GridImpactDamageSettingsConfiguration>,
    /// Replaces `blocks`.
    pub blocks: Option<Vec<BlockDefinition>>,
}

impl ConfigSections {
    /// Every section of a resolved configuration: a scenario carrying these needs no file.
    pub fn all_of(c: &SimulationConfiguration) -> Self {
        Self {
            cube_grid_deformation: Some(c.cube_grid_deformation.clone()),
            bone_deformation: Some(c.bone_deformation.clone()),
            random_deformation: Some(c.random_deformation.clone()),
            explosion: Some(c.explosion.clone()),
            projectiles: Some(c.projectiles.clone()),
            grid_impact_damage_settings: Some(c.grid_impact_damage_settings.clone()),
            blocks: Some(c.blocks.clone()),
        }
    }
}

/// Calls the macro `$m` with the names of every configuration section.
macro_rules! config_sections {
    ($m:ident) => {
        $m!(
            cube_grid_deformation,
            bone_deformation,
            random_deformation,
            explosion,
            projectiles,
            grid_impact_damage_settings,
            blocks
        )
    };
}

impl ConfigSections {
    /// The sections of `after` that differ from `before` (the others `None`).
    pub fn changed(before: &SimulationConfiguration, after: &SimulationConfiguration) -> Self {
        macro_rules! diff {
            ($($f:ident),*) => {
                Self { $( $f: (before.$f != after.$f).then(|| after.$f.clone()), )* }
            };
        }
        config_sections!(diff)
    }

    /// Writes the given sections over `cfg`.
    pub fn apply(&self, cfg: &mut SimulationConfiguration) {
        macro_rules! take {
            ($($f:ident),*) => {$( if let Some(v) = &self.$f { cfg.$f = v.clone(); } )*};
        }
        config_sections!(take);
    }
}

/// One grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Its id (events name it). Default 0.
    #[serde(default)]
    pub id: u32,
    /// What to place, in order.
    pub blocks: Vec<BlockSpec>,
}

/// Axis names for builders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Something to place. `kind` is a block type name; `size` in metres (0.25, 0.5, 1, 2.5);
/// `at` / `from` are minimum cells (0.25 m units); `count` is in blocks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BlockSpec {
    /// One block.
    Block {
        /// Type name.
        kind: String,
        /// Edge.
        size: BlockSize,
        /// Minimum cell.
        at: Cell,
    },
    /// A solid box of `count` blocks.
    Fill {
        /// Type name.
        kind: String,
        /// Edge.
        size: BlockSize,
        /// Minimum cell of the first block.
        from: Cell,
        /// Blocks along x, y, z.
        count: Cell,
    },
    /// The shell of a box: `count` blocks per axis, `thickness` blocks deep.
    Hull {
        /// Type name.
        kind: String,
        /// Edge.
        size: BlockSize,
        /// Minimum cell of the first block.
        from: Cell,
        /// Blocks along x, y, z.
        count: Cell,
        /// Shell thickness in blocks (default 1).
        #[serde(default = "one")]
        thickness: i32,
    },
    /// A wall one block thick, facing `normal`: `count` blocks along the other two axes (in
    /// x, y, z order).
    Wall {
        /// Type name.
        kind: String,
        /// Edge.
        size: BlockSize,
        /// Minimum cell of the first block.
        from: Cell,
        /// The wall's normal axis.
        normal: Axis,
        /// Blocks along the other two axes.
        count: (i32, i32),
    },
    /// A row of `count` blocks along `axis` — the seed's "padding" (e.g. three 0.25 m blocks
    /// before a 2.5 m one).
    Row {
        /// Type name.
        kind: String,
        /// Edge.
        size: BlockSize,
        /// Minimum cell of the first block.
        from: Cell,
        /// Direction of the row.
        axis: Axis,
        /// Blocks in the row.
        count: i32,
    },
}

fn one() -> i32 {
    1
}

/// An event at a tick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimedEvent {
    /// Tick at whose start it happens (0 = the first tick).
    pub tick: u64,
    /// What happens.
    pub event: ScenarioEvent,
}

/// What can happen. `grid` defaults to 0; cells are any cell of the target block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ScenarioEvent {
    /// Destroyed by damage (trigger 1).
    DestroyByDamage {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// A cell of the block.
        cell: Cell,
    },
    /// This much damage.
    Damage {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// A cell of the block.
        cell: Cell,
        /// Damage.
        amount: f32,
    },
    /// Removed: no dent.
    Remove {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// A cell of the block.
        cell: Cell,
    },
    /// Ground down by this much integrity: no dent.
    Grind {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// A cell of the block.
        cell: Cell,
        /// Integrity removed.
        amount: f32,
    },
    /// Repaired this fraction of the way back to rest.
    Repair {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// A cell of the block.
        cell: Cell,
        /// 0..=1.
        fraction: f32,
    },
    /// An explosion of a configured type, with optional overrides.
    Explosion {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// Centre in metres.
        at: Metres,
        /// Type name (`explosion.types`).
        kind: String,
        /// Overrides the type's radius.
        #[serde(default)]
        radius_m: Option<f32>,
        /// Overrides the type's damage.
        #[serde(default)]
        damage: Option<f32>,
        /// Overrides the type's deformation intensity.
        #[serde(default)]
        deformation_intensity: Option<f32>,
        /// Overrides the type's falloff.
        #[serde(default)]
        falloff: Option<Falloff>,
    },
    /// A projectile of a configured type.
    Fire {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// Muzzle in metres.
        from: Metres,
        /// Direction.
        direction: Metres,
        /// Type name (`projectiles.definitions`).
        kind: String,
        /// Overrides the type's speed.
        #[serde(default)]
        speed_mps: Option<f32>,
    },
    /// A light impact.
    Impact {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// Point on the surface, metres.
        at: Metres,
        /// Outward normal.
        normal: Metres,
        /// Impulse, N·s.
        impulse: f32,
    },
    /// A configuration change: from this tick on (before any of the tick's systems run, so
    /// every event of the tick sees it), each section given replaces that section of the
    /// configuration in force, as the scenario's top-level `config` does for the start.
    Configure {
        /// The sections to replace.
        config: ConfigSections,
    },
    /// A thrown body.
    Throw {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// Start of its centre, metres.
        from: Metres,
        /// Velocity, m/s.
        velocity: Metres,
        /// Mass, kg.
        mass_kg: f32,
        /// Radius, m.
        radius_m: f32,
        /// Restitution 0..=1 (default 0: it stops).
        #[serde(default)]
        restitution: f32,
    },
}

/// A check on a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Expectation {
    /// The state hash after `tick` ticks, as printed by `dentlab run --hash`.
    Hash {
        /// Ticks run.
        tick: u64,
        /// `0x` and 16 hex digits.
        hash: String,
    },
    /// At the end, bone `bone` of grid `grid` is at least `metres` off rest.
    BoneMovedAtLeast {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// Lattice index.
        bone: Cell,
        /// Metres.
        metres: f32,
    },
    /// At the end, bone `bone` is at rest (within 1 µm).
    BoneAtRest {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// Lattice index.
        bone: Cell,
    },
    /// At the end, no block covers `cell`.
    BlockGone {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// Cell.
        cell: Cell,
    },
    /// At the end, a block covers `cell`.
    BlockPresent {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// Cell.
        cell: Cell,
    },
}

/// Walks a timeline in tick order, giving each tick the configuration in force there: the
/// start configuration with every `Configure` event up to and including that tick applied, in
/// order. Holds one configuration whatever the number of changes.
pub struct ConfigCursor<'a> {
    events: &'a [TimedEvent],
    next: usize,
    current: SimulationConfiguration,
}

impl<'a> ConfigCursor<'a> {
    /// A cursor over `scenario`'s timeline from `start`.
    pub fn new(scenario: &'a Scenario, start: &SimulationConfiguration) -> Self {
        Self { events: &scenario.events, next: 0, current: start.clone() }
    }

    /// The configuration in force at `tick` (0-based, the tick about to run); ask in
    /// non-decreasing tick order (a timeline out of order is an error reported by
    /// [`Scenario::check`]).
    pub fn at(&mut self, tick: u64) -> &SimulationConfiguration {
        while let Some(e) = self.events.get(self.next).filter(|e| e.tick <= tick) {
            if let ScenarioEvent::Configure { config } = &e.event {
                config.apply(&mut self.current);
            }
            self.next += 1;
        }
        &self.current
    }
}

/// Parses `0x…` (or plain) 64-bit hex.
pub fn parse_hash(s: &str) -> Option<u64> {
    u64::from_str_radix(s.trim().trim_start_matches("0x"), 16).ok()
}

struct Check<'a> {
    issues: &'a mut Vec<FieldIssue>,
}

impl Check<'_> {
    fn err(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.issues.push(FieldIssue { path: path.into(), message: message.into() });
    }
    fn cell(&mut self, path: &str, c: Cell) {
        if [c.0, c.1, c.2].iter().any(|v| v.abs() > MAX_COORD) {
            self.err(path, format!("{c:?} is beyond ±{MAX_COORD} cells"));
        }
    }
    fn finite(&mut self, path: &str, v: f32) {
        if !v.is_finite() {
            self.err(path, format!("{v} is not a finite number"));
        }
    }
    fn metres(&mut self, path: &str, m: Metres) {
        if ![m.0, m.1, m.2].iter().all(|v| v.is_finite() && v.abs() <= 1e6) {
            self.err(path, format!("{m:?} must be finite and within 1000 km"));
        }
    }
}

impl Scenario {
    /// Appends every problem to `issues`, with field paths.
    pub fn check(&self, config: &SimulationConfiguration, issues: &mut Vec<FieldIssue>) {
        let mut c = Check { issues };
        if !(1..=1000).contains(&self.tick_rate) {
            c.err("tick_rate", format!("{} must be in 1..=1000", self.tick_rate));
        }
        if self.ticks > MAX_TICKS {
            c.err("ticks", format!("{} is over the limit of {MAX_TICKS}", self.ticks));
        }
        if self.events.len() > MAX_EVENTS {
            c.err(
                "events",
                format!("{} events is over the limit of {MAX_EVENTS}", self.events.len()),
            );
        }
        if let Some(cam) = &self.camera {
            c.metres("camera.eye", cam.eye);
            c.metres("camera.target", cam.target);
            if cam.eye == cam.target {
                c.err("camera", "eye and target must differ".to_string());
            }
            if !(cam.fov_deg.is_finite() && (1.0..=170.0).contains(&cam.fov_deg)) {
                c.err("camera.fov_deg", format!("{} must be in 1..=170", cam.fov_deg));
            }
        }
        let grid_ids: Vec<u32> = self.grids.iter().map(|g| g.id).collect();
        for (i, g) in self.grids.iter().enumerate() {
            if grid_ids[..i].contains(&g.id) {
                c.err(format!("grids[{i}].id"), format!("grid {} is defined twice", g.id));
            }
        }
        let mut total: u64 = 0;
        let mut cells: u64 = 0;
        for (gi, g) in self.grids.iter().enumerate() {
            for (bi, b) in g.blocks.iter().enumerate() {
                let p = format!("grids[{gi}].blocks[{bi}]");
                let (kind, size, from, count) = match b {
                    BlockSpec::Block { kind, size, at } => (kind, size, *at, 1i64),
                    BlockSpec::Fill { kind, size, from, count }
                    | BlockSpec::Hull { kind, size, from, count, .. } => {
                        if count.0 < 0 || count.1 < 0 || count.2 < 0 {
                            c.err(format!("{p}.count"), format!("{count:?} must not be negative"));
                        }
                        (
                            kind,
                            size,
                            *from,
                            count.0.max(0) as i64 * count.1.max(0) as i64 * count.2.max(0) as i64,
                        )
                    }
                    BlockSpec::Wall { kind, size, from, count, .. } => {
                        if count.0 < 0 || count.1 < 0 {
                            c.err(format!("{p}.count"), format!("{count:?} must not be negative"));
                        }
                        (kind, size, *from, count.0.max(0) as i64 * count.1.max(0) as i64)
                    }
                    BlockSpec::Row { kind, size, from, count, .. } => {
                        if *count < 0 {
                            c.err(format!("{p}.count"), format!("{count} must not be negative"));
                        }
                        (kind, size, *from, (*count).max(0) as i64)
                    }
                };
                if let BlockSpec::Hull { thickness, .. } = b
                    && *thickness < 1
                {
                    c.err(format!("{p}.thickness"), format!("{thickness} must be at least 1"));
                }
                if config.block_kind(kind, *size).is_none() {
                    c.err(format!("{p}.kind"), format!("no block type {kind:?} at {size}"));
                }
                c.cell(&format!("{p}.from"), from);
                total = total.saturating_add(count as u64);
                let n = size.cells() as u64;
                cells = cells.saturating_add((count as u64).saturating_mul(n * n * n));
                if total > MAX_BLOCKS {
                    c.err(p.clone(), format!("more than {MAX_BLOCKS} blocks in the scenario"));
                    break;
                }
                if cells > MAX_CELLS {
                    c.err(p.clone(), format!("the blocks cover more than {MAX_CELLS} cells of 0.25 m (256 MiB of occupancy)"));
                    break;
                }
            }
        }
        let mut last_tick = 0;
        let start = config;
        let mut in_force = ConfigCursor::new(self, start);
        // The configuration after each `Configure` event so far, in file order (validated at
        // the event that makes it).
        let mut running: Option<SimulationConfiguration> = None;
        for (i, e) in self.events.iter().enumerate() {
            let p = format!("events[{i}]");
            if e.tick < last_tick {
                c.err(
                    format!("{p}.tick"),
                    format!(
                        "tick {} comes after tick {last_tick}: events must be in tick order",
                        e.tick
                    ),
                );
            }
            last_tick = last_tick.max(e.tick);
            if e.tick >= self.ticks.max(1) {
                c.err(
                    format!("{p}.tick"),
                    format!("tick {} is not before the run's end ({})", e.tick, self.ticks),
                );
            }
            // Events of a tick see the configuration every `Configure` up to it made.
            let config = in_force.at(e.tick);
            let grid = match &e.event {
                ScenarioEvent::Configure { config: sections } => {
                    let mut cfg = running.take().unwrap_or_else(|| start.clone());
                    let before = cfg.clone();
                    sections.apply(&mut cfg);
                    let checks = [cfg.validate(), cfg.keeps_block_kinds_of(&before)];
                    for errs in checks.into_iter().filter_map(Result::err) {
                        for issue in errs.0 {
                            c.err(format!("{p}.event.config.{}", issue.path), issue.message);
                        }
                    }
                    running = Some(cfg);
                    continue;
                }
                ScenarioEvent::DestroyByDamage { grid, cell }
                | ScenarioEvent::Remove { grid, cell } => {
                    c.cell(&format!("{p}.event.cell"), *cell);
                    *grid
                }
                ScenarioEvent::Damage { grid, cell, amount }
                | ScenarioEvent::Grind { grid, cell, amount } => {
                    c.cell(&format!("{p}.event.cell"), *cell);
                    c.finite(&format!("{p}.event.amount"), *amount);
                    *grid
                }
                ScenarioEvent::Repair { grid, cell, fraction } => {
                    c.cell(&format!("{p}.event.cell"), *cell);
                    if !(0.0..=1.0).contains(fraction) {
                        c.err(
                            format!("{p}.event.fraction"),
                            format!("{fraction} must be in 0..=1"),
                        );
                    }
                    *grid
                }
                ScenarioEvent::Explosion {
                    grid,
                    at,
                    kind,
                    radius_m,
                    damage,
                    deformation_intensity,
                    falloff,
                } => {
                    c.metres(&format!("{p}.event.at"), *at);
                    if !config.explosion.types.iter().any(|t| &t.name == kind) {
                        c.err(format!("{p}.event.kind"), format!("no explosion type {kind:?}"));
                    }
                    if let Some(r) = radius_m
                        && !(r.is_finite() && *r > 0.0 && *r <= 1000.0)
                    {
                        c.err(format!("{p}.event.radius_m"), format!("{r} must be in (0, 1000]"));
                    }
                    if let Some(d) = damage {
                        c.finite(&format!("{p}.event.damage"), *d);
                    }
                    if let Some(s) = deformation_intensity
                        && !(0.0..=1.0).contains(s)
                    {
                        c.err(
                            format!("{p}.event.deformation_intensity"),
                            format!("{s} must be in 0..=1"),
                        );
                    }
                    if let Some(f) = falloff {
                        for m in f.problems() {
                            c.err(format!("{p}.event.falloff"), m);
                        }
                    }
                    *grid
                }
                ScenarioEvent::Fire { grid, from, direction, kind, speed_mps } => {
                    c.metres(&format!("{p}.event.from"), *from);
                    c.metres(&format!("{p}.event.direction"), *direction);
                    if *direction == (0.0, 0.0, 0.0) {
                        c.err(format!("{p}.event.direction"), "must not be zero");
                    }
                    if !config.projectiles.definitions.iter().any(|d| &d.name == kind) {
                        c.err(format!("{p}.event.kind"), format!("no projectile type {kind:?}"));
                    }
                    if let Some(v) = speed_mps
                        && !(v.is_finite() && *v > 0.0 && *v <= 100_000.0)
                    {
                        c.err(
                            format!("{p}.event.speed_mps"),
                            format!("{v} must be in (0, 100000]"),
                        );
                    }
                    *grid
                }
                ScenarioEvent::Impact { grid, at, normal, impulse } => {
                    c.metres(&format!("{p}.event.at"), *at);
                    c.metres(&format!("{p}.event.normal"), *normal);
                    if *normal == (0.0, 0.0, 0.0) {
                        c.err(format!("{p}.event.normal"), "must not be zero");
                    }
                    c.finite(&format!("{p}.event.impulse"), *impulse);
                    *grid
                }
                ScenarioEvent::Throw { grid, from, velocity, mass_kg, radius_m, restitution } => {
                    c.metres(&format!("{p}.event.from"), *from);
                    c.metres(&format!("{p}.event.velocity"), *velocity);
                    let speed2 =
                        velocity.0 * velocity.0 + velocity.1 * velocity.1 + velocity.2 * velocity.2;
                    if speed2 > 1e8 {
                        c.err(format!("{p}.event.velocity"), "must be at most 10 km/s");
                    }
                    if !(mass_kg.is_finite() && *mass_kg > 0.0) {
                        c.err(format!("{p}.event.mass_kg"), format!("{mass_kg} must be > 0"));
                    }
                    // Contact tests scan the cells around the sphere: keep it ship-sized.
                    if !(radius_m.is_finite() && *radius_m > 0.0 && *radius_m <= 5.0) {
                        c.err(
                            format!("{p}.event.radius_m"),
                            format!("{radius_m} must be in (0, 5]"),
                        );
                    }
                    if !(0.0..=1.0).contains(restitution) {
                        c.err(
                            format!("{p}.event.restitution"),
                            format!("{restitution} must be in 0..=1"),
                        );
                    }
                    *grid
                }
            };
            if !grid_ids.contains(&grid) {
                c.err(format!("{p}.event.grid"), format!("no grid {grid}"));
            }
        }
        for (i, x) in self.expect.iter().enumerate() {
            let p = format!("expect[{i}]");
            match x {
                Expectation::Hash { tick, hash } => {
                    if *tick > self.ticks {
                        c.err(
                            format!("{p}.tick"),
                            format!("tick {tick} is after the run's end ({})", self.ticks),
                        );
                    }
                    if parse_hash(hash).is_none() {
                        c.err(format!("{p}.hash"), format!("{hash:?} is not a 64-bit hex number"));
                    }
                }
                Expectation::BoneMovedAtLeast { grid, metres, .. } => {
                    c.finite(&format!("{p}.metres"), *metres);
                    if !grid_ids.contains(grid) {
                        c.err(format!("{p}.grid"), format!("no grid {grid}"));
                    }
                }
                Expectation::BoneAtRest { grid, .. }
                | Expectation::BlockGone { grid, .. }
                | Expectation::BlockPresent { grid, .. } => {
                    if !grid_ids.contains(grid) {
                        c.err(format!("{p}.grid"), format!("no grid {grid}"));
                    }
                }
            }
        }
    }
}
