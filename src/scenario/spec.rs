//! The scenario schema (see `docs/scenarios.md`).

use super::{
    MAX_BLOCKS, MAX_CONFIGURE_EVENTS, MAX_EVENTS, MAX_EXPECTATIONS, MAX_GRIDS, MAX_INDEX_SLOTS,
    MAX_OCCUPANCY_BYTES,
};
use dentlab_components::config::*;
use dentlab_components::limits;
use dentlab_components::limits::MAX_COORD;
use dentlab_components::{
    AxisRotation, BlockDefinition, BlockSize, Direction, Falloff, GridPlacement,
};
use glam::{IVec3, Vec3};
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
    /// A model map (RON), relative to the scenario file: the models its pictures draw blocks
    /// with (docs/rendering.md). Pictures only: the simulation never reads it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub models: Option<String>,
    /// A snapshot file (`dentlab run --save-state`), relative to the scenario file, to start
    /// from instead of building grids: its world, configuration, seed and tick rate are in
    /// force, and the scenario's ticks (events, `ticks`, expectations) count from it. Such a
    /// scenario has no grids, `config_file` or `config` of its own (docs/scenarios.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_from: Option<String>,
    /// The grids and their blocks (none when the scenario has `start_from`, so it may be left
    /// out).
    #[serde(default)]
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

    /// Whether the section named `name` (a field of [`SimulationConfiguration`]) is given.
    pub fn gives(&self, name: &str) -> bool {
        macro_rules! given {
            ($($f:ident),*) => { $( (stringify!($f) == name && self.$f.is_some()) )||* };
        }
        config_sections!(given)
    }

    /// Writes the given sections over `cfg`.
    pub fn apply(&self, cfg: &mut SimulationConfiguration) {
        macro_rules! take {
            ($($f:ident),*) => {$( if let Some(v) = &self.$f { cfg.$f = v.clone(); } )*};
        }
        config_sections!(take);
    }
}

/// One grid. In a file, an entry of `grids` is either a grid, `(id: 0, blocks: [...])`, or a
/// blueprint, `Blueprint(file: "ship.sbc", map: "map.ron", first_id: 0)`, which loading
/// replaces by the blueprint's grids (see [`BlueprintSource`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridSpec {
    /// Its id (events name it). Default 0.
    pub id: u32,
    /// Where it sits in the world; absent, at the origin unrotated (its metres are the
    /// world's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub placement: Option<PlacementSpec>,
    /// What to place, in order.
    pub blocks: Vec<BlockSpec>,
    /// Set on an entry written `Blueprint(...)` until loading expands it into grids (its
    /// `id` and `blocks` are then unused); `None` on every grid of a loaded scenario.
    #[serde(skip)]
    pub blueprint: Option<BlueprintSource>,
}

/// A `grids` entry naming a Space Engineers blueprint (docs/import.md): each of its grids
/// becomes a grid, ids `first_id`, `first_id + 1`, ... in file order, placed where the
/// blueprint puts it (relative to its first grid).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BlueprintSource {
    /// The `.sbc` file, relative to the scenario file.
    pub file: String,
    /// A mapping file (RON), relative to the scenario file; the built-in default if absent.
    pub map: Option<String>,
    /// The id of its first grid (default 0).
    pub first_id: u32,
}

impl<'de> Deserialize<'de> for GridSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, MapAccess, Visitor};
        const FIELDS: &[&str] = &["id", "placement", "blocks", "file", "map", "first_id"];
        #[derive(Clone, Copy)]
        enum Field {
            Id,
            Placement,
            Blocks,
            File,
            Map,
            FirstId,
        }
        struct Entry;
        impl<'de> Visitor<'de> for Entry {
            type Value = GridSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a grid `(id: 0, blocks: [...])` or a blueprint `Blueprint(file: \"ship.sbc\")`",
                )
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<GridSpec, A::Error> {
                let (mut id, mut placement, mut blocks) = (None, None, None);
                let (mut file, mut map, mut first_id) = (None, None, None);
                // Which form the first field named: a grid's or a blueprint's.
                let mut blueprint_form: Option<bool> = None;
                fn once<T, E: Error>(
                    slot: &mut Option<T>,
                    v: T,
                    name: &'static str,
                ) -> Result<(), E> {
                    if slot.is_some() {
                        return Err(E::duplicate_field(name));
                    }
                    *slot = Some(v);
                    Ok(())
                }
                while let Some(key) = m.next_key::<String>()? {
                    let k = match key.as_str() {
                        "id" => Field::Id,
                        "placement" => Field::Placement,
                        "blocks" => Field::Blocks,
                        "file" => Field::File,
                        "map" => Field::Map,
                        "first_id" => Field::FirstId,
                        other => {
                            return Err(A::Error::custom(format!(
                                "unknown field `{other}` of a grid entry: a grid has `id`, \
                                 `placement` and `blocks`, a `Blueprint(...)` entry `file`, `map` \
                                 and `first_id`"
                            )));
                        }
                    };
                    let (is_bp, name) = match k {
                        Field::Id => (false, "id"),
                        Field::Placement => (false, "placement"),
                        Field::Blocks => (false, "blocks"),
                        Field::File => (true, "file"),
                        Field::Map => (true, "map"),
                        Field::FirstId => (true, "first_id"),
                    };
                    match blueprint_form {
                        Some(f) if f != is_bp => {
                            // A grid's fields and a blueprint's do not mix.
                            let (what, allowed) = if f {
                                ("a Blueprint(...) entry", &FIELDS[3..])
                            } else {
                                ("a grid", &FIELDS[..3])
                            };
                            return Err(A::Error::custom(format!(
                                "field `{name}` does not belong to {what}, which has `{}`",
                                allowed.join("`, `")
                            )));
                        }
                        _ => blueprint_form = Some(is_bp),
                    }
                    match k {
                        Field::Id => once(&mut id, m.next_value()?, name)?,
                        Field::Placement => {
                            once(&mut placement, m.next_value::<Option<PlacementSpec>>()?, name)?
                        }
                        Field::Blocks => once(&mut blocks, m.next_value()?, name)?,
                        Field::File => once(&mut file, m.next_value()?, name)?,
                        Field::Map => once(&mut map, m.next_value::<Option<String>>()?, name)?,
                        Field::FirstId => once(&mut first_id, m.next_value()?, name)?,
                    }
                }
                if blueprint_form == Some(true) {
                    let file = file.ok_or_else(|| {
                        A::Error::custom("a Blueprint(...) entry needs `file` (the .sbc file)")
                    })?;
                    let first_id = first_id.unwrap_or(0);
                    return Ok(GridSpec {
                        id: first_id,
                        placement: None,
                        blocks: Vec::new(),
                        blueprint: Some(BlueprintSource { file, map: map.flatten(), first_id }),
                    });
                }
                Ok(GridSpec {
                    id: id.unwrap_or(0),
                    placement: placement.flatten(),
                    blocks: blocks.ok_or_else(|| {
                        A::Error::custom("a grid needs `blocks` (a list, `[]` for none)")
                    })?,
                    blueprint: None,
                })
            }
        }
        d.deserialize_any(Entry)
    }
}

/// Where a grid sits in the world: `placement: (at: (10.0, 0.0, 0.0), x: PlusY, y: MinusX)`
/// turns it so that its x axis points along the world's +y and its y axis along −x (its z
/// axis along x × y: never a mirror), then moves its origin to `at`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementSpec {
    /// Where the grid's origin is, world metres (default the origin).
    #[serde(default)]
    pub at: (f32, f32, f32),
    /// The world direction of the grid's x axis (default `PlusX`).
    #[serde(default = "plus_x")]
    pub x: Direction,
    /// The world direction of the grid's y axis (default `PlusY`); perpendicular to `x`.
    #[serde(default = "plus_y")]
    pub y: Direction,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn plus_x() -> Direction {
    Direction::PlusX
}

fn plus_y() -> Direction {
    Direction::PlusY
}

impl PlacementSpec {
    /// The placement it gives; `None` when `x` and `y` are not perpendicular.
    pub fn placement(&self) -> Option<GridPlacement> {
        Some(GridPlacement {
            translation_m: Vec3::new(self.at.0, self.at.1, self.at.2),
            rotation: AxisRotation::from_axes(self.x, self.y)?,
        })
    }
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
        /// `true`: the points and directions are in world metres, not the grid's (docs/scenarios.md: the explosion then reaches every grid within its radius, and `grid` is not used).
        #[serde(default, skip_serializing_if = "is_false")]
        world: bool,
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
        /// `true`: the points and directions are in world metres, not the grid's (turned into grid `grid`'s by its placement).
        #[serde(default, skip_serializing_if = "is_false")]
        world: bool,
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
        /// `true`: the points and directions are in world metres, not the grid's (turned into grid `grid`'s by its placement).
        #[serde(default, skip_serializing_if = "is_false")]
        world: bool,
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
        /// `true`: the points and directions are in world metres, not the grid's (turned into grid `grid`'s by its placement).
        #[serde(default, skip_serializing_if = "is_false")]
        world: bool,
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
    /// At the end, the pushes `trigger` asked of bone `bone` of grid `grid` (its cause
    /// attribution, before the clamp) sum to at least `metres`: what dented it, not only how far.
    BonePushedBy {
        /// Grid id.
        #[serde(default)]
        grid: u32,
        /// Lattice index.
        bone: Cell,
        /// `Destruction`, `Explosion`, `Projectile`, `Impact` or `Repair`.
        trigger: dentlab_components::bones::Trigger,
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

fn c3(c: Cell) -> [i32; 3] {
    [c.0, c.1, c.2]
}
fn m3(m: Metres) -> [f32; 3] {
    [m.0, m.1, m.2]
}

impl Scenario {
    /// Appends every problem to `issues`, with field paths. Every value goes through the
    /// check of its kind in [`dentlab_components::limits`], the one replays, the sandbox and
    /// the command line use too.
    pub fn check(&self, config: &SimulationConfiguration, issues: &mut Vec<FieldIssue>) {
        let c = issues;
        let err = |c: &mut Vec<FieldIssue>, path: String, message: String| {
            c.push(FieldIssue { path, message });
        };
        if !(1..=1000).contains(&self.tick_rate) {
            err(c, "tick_rate".into(), format!("{} must be in 1..=1000", self.tick_rate));
        }
        limits::ticks(c, "ticks", self.ticks);
        limits::count(c, "events", self.events.len(), MAX_EVENTS);
        limits::count(c, "expect", self.expect.len(), MAX_EXPECTATIONS);
        if let Some(cam) = &self.camera {
            limits::metres(c, "camera.eye", m3(cam.eye));
            limits::metres(c, "camera.target", m3(cam.target));
            if cam.eye == cam.target {
                err(c, "camera".into(), "eye and target must differ".to_string());
            }
            limits::in_range(c, "camera.fov_deg", cam.fov_deg, 1.0, 170.0);
        }
        if !limits::count(c, "grids", self.grids.len(), MAX_GRIDS) {
            return;
        }
        let mut grid_ids = std::collections::BTreeSet::new();
        for (i, g) in self.grids.iter().enumerate() {
            if !grid_ids.insert(g.id) {
                err(c, format!("grids[{i}].id"), format!("grid {} is defined twice", g.id));
            }
        }
        let mut total: u64 = 0;
        // Bytes of cell occupancy the blocks need (`limits::block_occupancy_bytes`).
        let mut occupancy: u64 = 0;
        // Index slots of every grid's cell chunks (over the box of its blocks) so far.
        let mut index_slots: u64 = 0;
        for (gi, g) in self.grids.iter().enumerate() {
            if let Some(pl) = &g.placement {
                let at = [pl.at.0, pl.at.1, pl.at.2];
                // A grid placed as far out as its cells may reach (0.25 m a cell).
                let far = MAX_COORD as f32 * 0.25;
                for (i, v) in at.iter().enumerate() {
                    limits::in_range(c, &format!("grids[{gi}].placement.at.{i}"), *v, -far, far);
                }
                if pl.placement().is_none() {
                    err(
                        c,
                        format!("grids[{gi}].placement.y"),
                        format!(
                            "the grid's y axis ({:?}) must be perpendicular to its x axis ({:?})",
                            pl.y, pl.x
                        ),
                    );
                }
            }
        }
        'grids: for (gi, g) in self.grids.iter().enumerate() {
            // The box of this grid's cells, in 16-cell chunks.
            let mut chunks: Option<(IVec3, IVec3)> = None;
            for (bi, b) in g.blocks.iter().enumerate() {
                let p = format!("grids[{gi}].blocks[{bi}]");
                let (kind, size, from) = match b {
                    BlockSpec::Block { kind, size, at } => (kind, size, *at),
                    BlockSpec::Fill { kind, size, from, .. }
                    | BlockSpec::Hull { kind, size, from, .. }
                    | BlockSpec::Wall { kind, size, from, .. }
                    | BlockSpec::Row { kind, size, from, .. } => (kind, size, *from),
                };
                // The blocks it iterates over, along which axes (a hull's whole box: its
                // shell is found by walking it).
                let counts: Vec<(usize, i32)> = match b {
                    BlockSpec::Block { .. } => vec![(0, 1), (1, 1), (2, 1)],
                    BlockSpec::Fill { count, .. } | BlockSpec::Hull { count, .. } => {
                        vec![(0, count.0), (1, count.1), (2, count.2)]
                    }
                    BlockSpec::Wall { normal, count, .. } => {
                        let (a, b) = match normal {
                            Axis::X => (1, 2),
                            Axis::Y => (0, 2),
                            Axis::Z => (0, 1),
                        };
                        vec![(a, count.0), (b, count.1)]
                    }
                    BlockSpec::Row { axis, count, .. } => vec![(axis.index(), *count)],
                };
                if let BlockSpec::Hull { thickness, .. } = b
                    && *thickness < 1
                {
                    err(c, format!("{p}.thickness"), format!("{thickness} must be at least 1"));
                }
                if config.block_kind(kind, *size).is_none() {
                    err(c, format!("{p}.kind"), format!("no block type {kind:?} at {size}"));
                }
                let at = if matches!(b, BlockSpec::Block { .. }) { "at" } else { "from" };
                if !limits::cell(c, &format!("{p}.{at}"), c3(from)) {
                    continue;
                }
                let Some(count) = limits::extent(c, &p, c3(from), &counts, size.cells()) else {
                    continue;
                };
                if count > 0 {
                    let first = IVec3::from_array(c3(from));
                    let mut last = first;
                    for &(axis, k) in &counts {
                        last[axis] += k * size.cells() - 1;
                    }
                    if counts.len() < 3 {
                        // A wall or row is one block deep across its other axes.
                        for axis in 0..3 {
                            if counts.iter().all(|&(a, _)| a != axis) {
                                last[axis] += size.cells() - 1;
                            }
                        }
                    }
                    let chunk = IVec3::splat(16);
                    let (lo, hi) = (first.div_euclid(chunk), last.div_euclid(chunk));
                    chunks = Some(chunks.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
                }
                total = total.saturating_add(count);
                // The blocks placed: a hull's are its box less the inside (at most the box).
                let placed = match b {
                    BlockSpec::Hull { count: n, thickness, .. } if count > 0 => {
                        // Each side's inside at most the side (a thickness below 1 is
                        // refused above): the product at most `count`.
                        let inside = |k: i32| {
                            (i64::from(k) - 2 * i64::from(*thickness)).clamp(0, i64::from(k))
                        };
                        count - (inside(n.0) * inside(n.1) * inside(n.2)) as u64
                    }
                    _ => count,
                };
                let bytes = placed.saturating_mul(limits::block_occupancy_bytes(*size));
                occupancy = occupancy.saturating_add(bytes);
                if total > MAX_BLOCKS {
                    err(c, p, format!("more than {MAX_BLOCKS} blocks in the scenario"));
                    break 'grids;
                }
                if occupancy > MAX_OCCUPANCY_BYTES {
                    err(
                        c,
                        p,
                        format!(
                            "the blocks need more than {MAX_OCCUPANCY_BYTES} bytes (512 MiB) of \
                             cell occupancy ({} bytes a block of {size})",
                            limits::block_occupancy_bytes(*size)
                        ),
                    );
                    break 'grids;
                }
            }
            if let Some((lo, hi)) = chunks {
                let d = (hi - lo + IVec3::ONE).as_i64vec3();
                index_slots = index_slots.saturating_add((d.x * d.y * d.z) as u64);
                if index_slots > MAX_INDEX_SLOTS {
                    err(
                        c,
                        format!("grids[{gi}]"),
                        format!(
                            "the grids' blocks spread over more than {MAX_INDEX_SLOTS} chunks of \
                             16³ cells in all (each grid indexes the box of its blocks: keep a \
                             grid's blocks together, or split it into grids)"
                        ),
                    );
                    break 'grids;
                }
            }
        }
        let mut last_tick = 0;
        let start = config;
        let mut in_force = ConfigCursor::new(self, start);
        // The configuration after each `Configure` event so far, in file order (validated at
        // the event that makes it).
        let mut running: Option<SimulationConfiguration> = None;
        let mut configures = 0usize;
        for (i, e) in self.events.iter().enumerate() {
            let p = format!("events[{i}]");
            if e.tick < last_tick {
                err(
                    c,
                    format!("{p}.tick"),
                    format!(
                        "tick {} comes after tick {last_tick}: events must be in tick order",
                        e.tick
                    ),
                );
            }
            last_tick = last_tick.max(e.tick);
            if e.tick >= self.ticks.max(1) {
                err(
                    c,
                    format!("{p}.tick"),
                    format!("tick {} is not before the run's end ({})", e.tick, self.ticks),
                );
            }
            let ev = format!("{p}.event");
            let f = |name: &str| format!("{ev}.{name}");
            // Events of a tick see the configuration every `Configure` up to it made.
            let config = in_force.at(e.tick);
            let grid = match &e.event {
                ScenarioEvent::Configure { config: sections } => {
                    configures += 1;
                    if configures > MAX_CONFIGURE_EVENTS {
                        err(
                            c,
                            ev,
                            format!(
                                "more than {MAX_CONFIGURE_EVENTS} Configure events in the \
                                 scenario"
                            ),
                        );
                        continue;
                    }
                    let mut cfg = running.take().unwrap_or_else(|| start.clone());
                    let before = cfg.clone();
                    sections.apply(&mut cfg);
                    let checks = [cfg.validate(), cfg.keeps_block_kinds_of(&before)];
                    for errs in checks.into_iter().filter_map(Result::err) {
                        for issue in errs.0 {
                            err(c, format!("{ev}.config.{}", issue.path), issue.message);
                        }
                    }
                    running = Some(cfg);
                    continue;
                }
                ScenarioEvent::DestroyByDamage { grid, cell }
                | ScenarioEvent::Remove { grid, cell } => {
                    limits::cell(c, &f("cell"), c3(*cell));
                    *grid
                }
                ScenarioEvent::Damage { grid, cell, amount }
                | ScenarioEvent::Grind { grid, cell, amount } => {
                    limits::cell(c, &f("cell"), c3(*cell));
                    limits::amount(c, &f("amount"), *amount);
                    *grid
                }
                ScenarioEvent::Repair { grid, cell, fraction } => {
                    limits::cell(c, &f("cell"), c3(*cell));
                    limits::unit(c, &f("fraction"), *fraction);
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
                    world,
                } => {
                    limits::metres(c, &f("at"), m3(*at));
                    if !config.explosion.types.iter().any(|t| &t.name == kind) {
                        err(c, f("kind"), format!("no explosion type {kind:?}"));
                    }
                    if let Some(r) = radius_m {
                        limits::explosion_radius(c, &f("radius_m"), *r);
                    }
                    if let Some(d) = damage {
                        limits::amount(c, &f("damage"), *d);
                    }
                    if let Some(s) = deformation_intensity {
                        limits::unit(c, &f("deformation_intensity"), *s);
                    }
                    if let Some(fo) = falloff {
                        limits::falloff(c, &f("falloff"), fo);
                    }
                    // A world explosion names no grid: it reaches every grid in its radius.
                    if *world {
                        continue;
                    }
                    *grid
                }
                ScenarioEvent::Fire { grid, from, direction, kind, speed_mps, .. } => {
                    limits::metres(c, &f("from"), m3(*from));
                    limits::direction(c, &f("direction"), m3(*direction));
                    if !config.projectiles.definitions.iter().any(|d| &d.name == kind) {
                        err(c, f("kind"), format!("no projectile type {kind:?}"));
                    }
                    if let Some(v) = speed_mps {
                        limits::speed(c, &f("speed_mps"), *v);
                    }
                    *grid
                }
                ScenarioEvent::Impact { grid, at, normal, impulse, .. } => {
                    limits::metres(c, &f("at"), m3(*at));
                    limits::direction(c, &f("normal"), m3(*normal));
                    limits::impulse(c, &f("impulse"), *impulse);
                    *grid
                }
                ScenarioEvent::Throw {
                    grid,
                    from,
                    velocity,
                    mass_kg,
                    radius_m,
                    restitution,
                    ..
                } => {
                    limits::metres(c, &f("from"), m3(*from));
                    limits::throw_velocity(c, &f("velocity"), m3(*velocity));
                    limits::mass(c, &f("mass_kg"), *mass_kg);
                    limits::throw_radius(c, &f("radius_m"), *radius_m);
                    limits::unit(c, &f("restitution"), *restitution);
                    *grid
                }
            };
            if !grid_ids.contains(&grid) {
                err(c, f("grid"), format!("no grid {grid}"));
            }
        }
        for (i, x) in self.expect.iter().enumerate() {
            let p = format!("expect[{i}]");
            let grid = match x {
                Expectation::Hash { tick, hash } => {
                    if *tick > self.ticks {
                        err(
                            c,
                            format!("{p}.tick"),
                            format!("tick {tick} is after the run's end ({})", self.ticks),
                        );
                    }
                    if parse_hash(hash).is_none() {
                        err(c, format!("{p}.hash"), format!("{hash:?} is not a 64-bit hex number"));
                    }
                    continue;
                }
                Expectation::BoneMovedAtLeast { grid, bone, metres }
                | Expectation::BonePushedBy { grid, bone, metres, .. } => {
                    limits::cell(c, &format!("{p}.bone"), c3(*bone));
                    limits::in_range(
                        c,
                        &format!("{p}.metres"),
                        *metres,
                        -limits::MAX_POSITION_M,
                        limits::MAX_POSITION_M,
                    );
                    grid
                }
                Expectation::BoneAtRest { grid, bone } => {
                    limits::cell(c, &format!("{p}.bone"), c3(*bone));
                    grid
                }
                Expectation::BlockGone { grid, cell }
                | Expectation::BlockPresent { grid, cell } => {
                    limits::cell(c, &format!("{p}.cell"), c3(*cell));
                    grid
                }
            };
            if !grid_ids.contains(grid) {
                err(c, format!("{p}.grid"), format!("no grid {grid}"));
            }
        }
    }
}
