//! Space Engineers ship blueprints (`bp.sbc`) as dentlab grids (docs/import.md).
//!
//! [`sbc`] reads the file, [`map`] says what each block subtype becomes, and [`convert`]
//! turns the blueprint's grids into scenario grids in dentlab's axes, with a report of what
//! was read, approximated and dropped. `dentlab import` writes the result as a scenario;
//! a scenario may also name a blueprint in its `grids` (`Blueprint(file: "ship.sbc")`).

pub mod map;
pub mod sbc;

use crate::scenario::{
    BlockSpec, GridSpec, MAX_BLOCKS, MAX_OCCUPANCY_BYTES, PlacementSpec, Scenario, ScenarioError,
};
use dentlab_components::config::SimulationConfiguration;
use dentlab_components::{AxisRotation, BlockSize, GridPlacement};
use glam::Vec3;
pub use map::BlueprintMap;
pub use sbc::{Blueprint, GameDirection, GridSize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

/// The cosine of the largest angle a grid's axis may be off an axis and still be snapped to
/// it (5°).
pub const SNAP_MIN_COS: f32 = 0.9962;

/// How many blocks of one subtype.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SubtypeCount {
    /// The subtype name (`(none)` for a block without one).
    pub subtype: String,
    /// Blocks of it.
    pub blocks: u64,
}

/// A multi-cube subtype split into its cubes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitCount {
    /// The subtype name.
    pub subtype: String,
    /// Blocks of it imported.
    pub blocks: u64,
    /// Cubes each one became.
    pub cubes_each: u64,
}

/// One imported grid.
#[derive(Clone, Debug, PartialEq)]
pub struct GridReport {
    /// Its dentlab grid id.
    pub id: u32,
    /// Its cube size.
    pub size: GridSize,
    /// Blocks read of it.
    pub blocks_read: u64,
    /// Blocks imported (not dropped as overlapping).
    pub blocks_imported: u64,
    /// Dentlab blocks made (a multi-cube block makes several).
    pub cubes: u64,
    /// Where it sits relative to the first grid (`None`: where the first grid is).
    pub placement: Option<PlacementSpec>,
    /// Whether its rotation snapped to one of the 24 axis rotations (when not, it is placed
    /// unrotated).
    pub snapped: bool,
}

/// What an import read, made and left out: printed by `dentlab import`, shown by the sandbox.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportReport {
    /// The blueprint file.
    pub source: PathBuf,
    /// The map used (a file, or the built-in default).
    pub map: String,
    /// The blueprint's `Id Subtype`.
    pub blueprint: String,
    /// Its `DisplayName`.
    pub display_name: String,
    /// Blocks in the file (of its first `ShipBlueprint`).
    pub blocks_read: u64,
    /// Blocks imported.
    pub blocks_imported: u64,
    /// Dentlab blocks made.
    pub cubes: u64,
    /// Non-cube shapes imported as full cubes, per subtype.
    pub approximated: Vec<SubtypeCount>,
    /// Subtypes no rule matched (each block one cube of the fallback kind), per subtype.
    pub unknown: Vec<SubtypeCount>,
    /// Multi-cube blocks imported as their cubes, per subtype.
    pub split: Vec<SplitCount>,
    /// Blocks dropped because a cube of theirs was already taken by an earlier block of the
    /// grid (the first one in the file is kept), per subtype.
    pub overlaps: Vec<SubtypeCount>,
    /// The grids, in file order.
    pub grids: Vec<GridReport>,
    /// The box of every imported block, world metres (min, max); `None` with no block.
    pub bounds_m: Option<([f32; 3], [f32; 3])>,
    /// Block kinds of the map added to the configuration (name and size).
    pub kinds_added: Vec<String>,
    /// Further `ShipBlueprint` elements of the file, not imported.
    pub more_blueprints: usize,
}

fn total(v: &[SubtypeCount]) -> u64 {
    v.iter().map(|c| c.blocks).sum()
}

impl fmt::Display for ImportReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = if self.display_name.is_empty() { &self.blueprint } else { &self.display_name };
        writeln!(
            f,
            "{}: blueprint {:?} ({:?}), map {}",
            self.source.display(),
            name,
            self.blueprint,
            self.map
        )?;
        writeln!(
            f,
            "  blocks: {} read, {} imported as {} dentlab blocks",
            self.blocks_read, self.blocks_imported, self.cubes
        )?;
        let list = |f: &mut fmt::Formatter<'_>, title: &str, v: &[SubtypeCount]| -> fmt::Result {
            if v.is_empty() {
                return writeln!(f, "  {title}: none");
            }
            writeln!(f, "  {title}: {} block(s)", total(v))?;
            for c in v {
                writeln!(f, "    {} × {}", c.blocks, c.subtype)?;
            }
            Ok(())
        };
        list(
            f,
            "approximated (a shape other than a cube, imported as a full cube)",
            &self.approximated,
        )?;
        list(f, "unknown subtypes (one rigid cube of the fallback kind each)", &self.unknown)?;
        if self.split.is_empty() {
            writeln!(f, "  multi-cube blocks: none")?;
        } else {
            let n: u64 = self.split.iter().map(|s| s.blocks).sum();
            writeln!(
                f,
                "  multi-cube blocks: {n}, each imported as its cubes (separate blocks of its \
                 kind, which do not fall together)"
            )?;
            for s in &self.split {
                writeln!(f, "    {} × {} ({} cubes each)", s.blocks, s.subtype, s.cubes_each)?;
            }
        }
        list(
            f,
            "overlaps resolved (the first block in the file kept, a later one overlapping it dropped)",
            &self.overlaps,
        )?;
        writeln!(f, "  grids: {}", self.grids.len())?;
        for g in &self.grids {
            let size = match g.size {
                GridSize::Large => "large (2.5 m)",
                GridSize::Small => "small (0.5 m)",
            };
            let at = match &g.placement {
                None => "at the first grid's origin, unrotated".to_string(),
                Some(p) => format!(
                    "at ({:.3}, {:.3}, {:.3}) m, x {:?}, y {:?}",
                    p.at.0, p.at.1, p.at.2, p.x, p.y
                ),
            };
            let snap = if g.snapped {
                ""
            } else {
                " (its rotation is not within 5° of an axis rotation: placed unrotated)"
            };
            writeln!(
                f,
                "    grid {}: {size}, {} blocks read, {} imported, {} dentlab blocks, {at}{snap}",
                g.id, g.blocks_read, g.blocks_imported, g.cubes
            )?;
        }
        match self.bounds_m {
            None => writeln!(f, "  bounding box: empty")?,
            Some((lo, hi)) => writeln!(
                f,
                "  bounding box: ({:.2}, {:.2}, {:.2}) to ({:.2}, {:.2}, {:.2}) m, {:.2} × {:.2} × {:.2} m",
                lo[0],
                lo[1],
                lo[2],
                hi[0],
                hi[1],
                hi[2],
                hi[0] - lo[0],
                hi[1] - lo[1],
                hi[2] - lo[2]
            )?,
        }
        if !self.kinds_added.is_empty() {
            writeln!(f, "  block kinds added from the map: {}", self.kinds_added.join(", "))?;
        }
        if self.more_blueprints > 0 {
            writeln!(
                f,
                "  {} further ShipBlueprint(s) in the file not imported",
                self.more_blueprints
            )?;
        }
        Ok(())
    }
}

/// A blueprint as dentlab grids.
#[derive(Debug)]
pub struct ImportedShip {
    /// The grids, ids from the first one given.
    pub grids: Vec<GridSpec>,
    /// The configuration with the map's kinds added.
    pub config: SimulationConfiguration,
    /// What was done.
    pub report: ImportReport,
    /// The first block past a scenario limit, as an error, if any ([`Self::check_limits`]).
    over_limit: Option<ScenarioError>,
}

impl ImportedShip {
    /// Refuses a ship beyond the scenario limits ([`MAX_BLOCKS`] blocks,
    /// [`MAX_OCCUPANCY_BYTES`] bytes of cell occupancy), naming the first block past them.
    pub fn check_limits(self) -> Result<Self, ScenarioError> {
        match self.over_limit {
            Some(e) => Err(e),
            None => Ok(self),
        }
    }

    /// Whether the ship is within the scenario limits.
    pub fn within_limits(&self) -> bool {
        self.over_limit.is_none()
    }
}

/// The game's axes (y up) to dentlab's (z up): `(x, y, z)` → `(x, −z, y)`, a rotation (the
/// game's forward, −z, becomes dentlab's +y; its up, +y, dentlab's +z).
pub fn game_to_dentlab(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[2], v[1]]
}

fn cube_of(size: GridSize) -> (BlockSize, f64) {
    match size {
        GridSize::Large => (BlockSize::TwoAndHalf, 2.5),
        GridSize::Small => (BlockSize::Half, 0.5),
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let l = dot(a, a).sqrt();
    (l.is_finite() && l > 1e-9).then(|| [a[0] / l, a[1] / l, a[2] / l])
}

/// A grid's frame in the game: the world directions of its x (right), y (up) and z
/// (backward) axes, orthonormal; `None` when Forward and Up are zero or parallel.
fn game_frame(forward: [f64; 3], up: [f64; 3]) -> Option<[[f64; 3]; 3]> {
    let f = unit(forward)?;
    let u = unit(up)?;
    let r = unit(cross(f, u))?;
    // Up made exactly perpendicular to forward.
    let u = cross(r, f);
    Some([r, u, [-f[0], -f[1], -f[2]]])
}

/// `frame`ᵀ · v: a world vector in the frame's axes.
fn in_frame(frame: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [dot(frame[0], v), dot(frame[1], v), dot(frame[2], v)]
}

fn f32v(v: [f64; 3]) -> Vec3 {
    Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

/// Where a block's cubes are: its footprint along the game's x, y, z (its size turned by its
/// orientation: its x is Forward × Up, its y Up, its z −Forward).
fn footprint(size: (u32, u32, u32), forward: GameDirection, up: GameDirection) -> [i64; 3] {
    let f = forward.vector();
    let u = up.vector();
    let r = [f[1] * u[2] - f[2] * u[1], f[2] * u[0] - f[0] * u[2], f[0] * u[1] - f[1] * u[0]];
    let (sx, sy, sz) = (size.0 as i64, size.1 as i64, size.2 as i64);
    let mut out = [0; 3];
    for (a, o) in out.iter_mut().enumerate() {
        *o = sx * r[a].abs() as i64 + sy * u[a].abs() as i64 + sz * f[a].abs() as i64;
    }
    out
}

/// The blueprint's grids as dentlab grids under `map` and `config` (which the map's kinds
/// extend), ids from `first_id`. `source` and `text` name positions in errors; `map_name`
/// names the map in the report and `map_path` in its errors.
pub fn convert(
    source: &Path,
    text: &str,
    bp: &Blueprint,
    map: &BlueprintMap,
    map_path: &Path,
    config: &SimulationConfiguration,
    first_id: u32,
) -> Result<ImportedShip, ScenarioError> {
    let issues = map.check(config);
    if !issues.is_empty() {
        return Err(ScenarioError::Invalid { path: map_path.to_path_buf(), issues });
    }
    let extended = map.extend_config(config);
    if bp.grids.len() > crate::scenario::MAX_GRIDS {
        return Err(sbc::error_at(
            source,
            text,
            bp.grids[crate::scenario::MAX_GRIDS].offset,
            format!("more than {} grids (the scenario limit)", crate::scenario::MAX_GRIDS),
        ));
    }
    if first_id.checked_add(bp.grids.len() as u32).is_none() {
        return Err(sbc::error_at(source, text, 0, format!("grid ids from {first_id} overflow")));
    }
    // Each distinct subtype's rule, looked up once.
    let mut rules: BTreeMap<&str, Option<usize>> = BTreeMap::new();
    let mut approximated: BTreeMap<String, u64> = BTreeMap::new();
    let mut unknown: BTreeMap<String, u64> = BTreeMap::new();
    let mut split: BTreeMap<String, (u64, u64)> = BTreeMap::new();
    let mut overlaps: BTreeMap<String, u64> = BTreeMap::new();
    let label = |s: &str| if s.is_empty() { "(none)".to_string() } else { s.to_string() };
    let (mut blocks_read, mut blocks_imported, mut cubes_all, mut occupancy_all) =
        (0u64, 0u64, 0u64, 0u64);
    let mut over_limit = None;
    // The kinds the blocks use (name and size): the map's kinds among them are added.
    let mut used: BTreeSet<(&str, BlockSize)> = BTreeSet::new();
    let mut grids = Vec::with_capacity(bp.grids.len());
    let mut reports = Vec::with_capacity(bp.grids.len());
    let mut bounds: Option<([f32; 3], [f32; 3])> = None;
    // The first grid's frame: the world dentlab's axes are those of the first grid.
    let first = &bp.grids[0];
    let frame0 = game_frame(first.forward, first.up);
    let half0 = cube_of(first.size).1 * 0.5;
    let origin0 = [half0, -half0, half0];
    for (gi, g) in bp.grids.iter().enumerate() {
        let id = first_id + gi as u32;
        let (block_size, edge) = cube_of(g.size);
        let n = block_size.cells();
        // What one block takes of the occupancy, as validation counts it.
        let occupancy_per = dentlab_components::limits::block_occupancy_bytes(block_size);
        let mut taken: BTreeSet<(i32, i32, i32)> = BTreeSet::new();
        let mut blocks = Vec::with_capacity(g.blocks.len());
        let (mut imported, mut cubes) = (0u64, 0u64);
        let mut lo = [i32::MAX; 3];
        let mut hi = [i32::MIN; 3];
        for b in &g.blocks {
            blocks_read += 1;
            let rule = *rules.entry(b.subtype.as_str()).or_insert_with(|| map.rule_for(&b.subtype));
            let (kind, size) = match rule {
                Some(i) => {
                    let r = &map.rules[i];
                    if r.approximate {
                        *approximated.entry(label(&b.subtype)).or_default() += 1;
                    }
                    (r.kind.as_str(), r.size)
                }
                None => {
                    *unknown.entry(label(&b.subtype)).or_default() += 1;
                    (map.fallback.as_str(), (1, 1, 1))
                }
            };
            used.insert((kind, block_size));
            let ext = footprint(size, b.forward, b.up);
            let min = b.min.map(i64::from);
            // Its cubes in dentlab's axes: game (x, y, z) → (x, −z − 1, y) for the cube
            // [z, z + 1) along the game's z.
            let mut mine = Vec::with_capacity((ext[0] * ext[1] * ext[2]) as usize);
            for gz in min[2]..min[2] + ext[2] {
                for gy in min[1]..min[1] + ext[1] {
                    for gx in min[0]..min[0] + ext[0] {
                        mine.push((gx as i32, (-gz - 1) as i32, gy as i32));
                    }
                }
            }
            if mine.iter().any(|c| taken.contains(c)) {
                *overlaps.entry(label(&b.subtype)).or_default() += 1;
                continue;
            }
            imported += 1;
            if mine.len() > 1 {
                let e = split.entry(label(&b.subtype)).or_insert((0, mine.len() as u64));
                e.0 += 1;
            }
            for c in mine {
                taken.insert(c);
                let d = [c.0, c.1, c.2];
                for a in 0..3 {
                    lo[a] = lo[a].min(d[a]);
                    hi[a] = hi[a].max(d[a] + 1);
                }
                blocks.push(BlockSpec::Block {
                    kind: kind.to_string(),
                    size: block_size,
                    at: (c.0 * n, c.1 * n, c.2 * n),
                });
                cubes += 1;
                cubes_all += 1;
                occupancy_all = occupancy_all.saturating_add(occupancy_per);
                if cubes_all > MAX_BLOCKS {
                    // Past the block limit nothing more is made: the work stays bounded by
                    // it, whatever sizes the map gives.
                    return Err(sbc::error_at(
                        source,
                        text,
                        b.offset,
                        format!(
                            "the ship is beyond the scenario limits: with this block its grids \
                             hold more than {MAX_BLOCKS} dentlab blocks"
                        ),
                    ));
                }
                if over_limit.is_none() && occupancy_all > MAX_OCCUPANCY_BYTES {
                    let per = MAX_OCCUPANCY_BYTES / occupancy_per;
                    over_limit = Some(sbc::error_at(
                        source,
                        text,
                        b.offset,
                        format!(
                            "the ship is beyond the scenario limits: with this block its grids \
                             hold {cubes_all} dentlab blocks taking {occupancy_all} bytes of cell \
                             occupancy, past the scenario limits of {MAX_BLOCKS} blocks or \
                             {MAX_OCCUPANCY_BYTES} bytes (a {} block takes {occupancy_per} bytes: at \
                             most {per} of them)",
                            block_size
                        ),
                    ));
                }
            }
        }
        blocks_imported += imported;
        // Placement relative to the first grid, in dentlab's axes.
        let (placement, snapped) = {
            let frame = game_frame(g.forward, g.up);
            let rel = |v: [f64; 3]| match &frame0 {
                Some(f0) => in_frame(f0, v),
                None => v,
            };
            let rotation = match frame {
                Some(fr) if gi > 0 => {
                    // The grid's right and backward axes in the first grid's frame, then in
                    // dentlab's axes: dentlab x is the game's x, dentlab y the game's −z.
                    let x = game_to_dentlab(rel(fr[0]));
                    let back = game_to_dentlab(rel(fr[2]));
                    AxisRotation::snap(f32v(x), -f32v(back), SNAP_MIN_COS)
                }
                Some(_) => Some(AxisRotation::IDENTITY),
                None => None,
            };
            let snapped = rotation.is_some() || gi == 0;
            let rotation = rotation.unwrap_or(AxisRotation::IDENTITY);
            let half = edge * 0.5;
            let o = f32v([half, -half, half]);
            let t = game_to_dentlab(rel(sub(g.position, first.position)));
            let t =
                f32v([t[0] + origin0[0], t[1] + origin0[1], t[2] + origin0[2]]) - rotation.apply(o);
            let p = GridPlacement { translation_m: t, rotation };
            let spec = (!p.is_identity()).then(|| PlacementSpec {
                at: (t.x, t.y, t.z),
                x: rotation.x(),
                y: rotation.y(),
            });
            (spec, snapped)
        };
        if cubes > 0 {
            let p = placement.and_then(|s| s.placement()).unwrap_or_default();
            let e = (n as f32) * dentlab_components::CELL_SIZE_M;
            let a = p.to_world(Vec3::new(lo[0] as f32, lo[1] as f32, lo[2] as f32) * e);
            let z = p.to_world(Vec3::new(hi[0] as f32, hi[1] as f32, hi[2] as f32) * e);
            let (bl, bh) = (a.min(z).to_array(), a.max(z).to_array());
            bounds = Some(match bounds {
                None => (bl, bh),
                Some((l, h)) => (
                    [l[0].min(bl[0]), l[1].min(bl[1]), l[2].min(bl[2])],
                    [h[0].max(bh[0]), h[1].max(bh[1]), h[2].max(bh[2])],
                ),
            });
        }
        reports.push(GridReport {
            id,
            size: g.size,
            blocks_read: g.blocks.len() as u64,
            blocks_imported: imported,
            cubes,
            placement,
            snapped,
        });
        grids.push(GridSpec { id, placement, blocks, blueprint: None });
    }
    let mut config_out = config.clone();
    config_out.blocks.extend(
        extended.blocks[config.blocks.len()..]
            .iter()
            .filter(|k| used.contains(&(k.name.as_str(), k.size)))
            .cloned(),
    );
    let kinds_added = config_out.blocks[config.blocks.len()..]
        .iter()
        .map(|k| format!("{} ({})", k.name, k.size))
        .collect();
    let counts = |m: BTreeMap<String, u64>| {
        m.into_iter().map(|(subtype, blocks)| SubtypeCount { subtype, blocks }).collect()
    };
    let report = ImportReport {
        source: source.to_path_buf(),
        map: map_path.display().to_string(),
        blueprint: bp.name.clone(),
        display_name: bp.display_name.clone(),
        blocks_read,
        blocks_imported,
        cubes: cubes_all,
        approximated: counts(approximated),
        unknown: counts(unknown),
        split: split
            .into_iter()
            .map(|(subtype, (blocks, cubes_each))| SplitCount { subtype, blocks, cubes_each })
            .collect(),
        overlaps: counts(overlaps),
        grids: reports,
        bounds_m: bounds,
        kinds_added,
        more_blueprints: bp.more_blueprints,
    };
    Ok(ImportedShip { grids, config: config_out, report, over_limit })
}

/// The map a path names, or the built-in default (`None`), with the name its errors and the
/// report give it.
pub fn load_map(path: Option<&Path>) -> Result<(BlueprintMap, PathBuf), ScenarioError> {
    match path {
        Some(p) => Ok((BlueprintMap::load(p)?, p.to_path_buf())),
        None => {
            Ok((BlueprintMap::default_map(), PathBuf::from("(built-in assets/blueprint_map.ron)")))
        }
    }
}

/// Reads, maps and checks a blueprint file: the whole import of `dentlab import` and of a
/// scenario's `Blueprint` grids.
pub fn import_file(
    path: &Path,
    map_path: Option<&Path>,
    config: &SimulationConfiguration,
    first_id: u32,
) -> Result<ImportedShip, ScenarioError> {
    let (map, map_name) = load_map(map_path)?;
    let (text, bp) = sbc::read_blueprint_file(path)?;
    convert(path, &text, &bp, &map, &map_name, config, first_id)?.check_limits()
}

/// The scenario `dentlab import` writes: a commented header (the source, the blueprint, what
/// was approximated), the grids, the configuration's blocks when the map added kinds, and a
/// run of ten seconds with no events (the sandbox's tools, or events added, dent it).
pub fn scenario_text(ship: &ImportedShip) -> String {
    let r = &ship.report;
    let name = if r.display_name.is_empty() { r.blueprint.clone() } else { r.display_name.clone() };
    let name = if name.is_empty() { "imported blueprint".to_string() } else { name };
    let mut s: Scenario = crate::scenario::ron_options()
        .from_str("(name: \"\", ticks: 600)")
        .expect("a minimal scenario parses");
    s.name = name;
    s.description = format!(
        "Imported from {} by dentlab import: {} blocks as {} dentlab blocks in {} grid(s).",
        r.source
            .file_name()
            .map_or_else(|| r.source.display().to_string(), |f| f.to_string_lossy().into_owned()),
        r.blocks_imported,
        r.cubes,
        r.grids.len()
    );
    s.seed = 1;
    s.grids = ship.grids.clone();
    if !r.kinds_added.is_empty() {
        s.config = Some(crate::scenario::ConfigSections {
            blocks: Some(ship.config.blocks.clone()),
            ..Default::default()
        });
    }
    let pretty = ron::ser::PrettyConfig::default().depth_limit(3);
    let body = ron::ser::to_string_pretty(&s, pretty).expect("scenarios serialise");
    let mut head = String::new();
    for line in r.to_string().lines() {
        head.push_str("// ");
        head.push_str(line);
        head.push('\n');
    }
    format!(
        "// Written by `dentlab import`; run it with `dentlab run`, open it with `dentlab \
         sandbox`.\n{head}{body}\n"
    )
}

/// A blueprint file as a loaded scenario, with its report: what a sandbox opening an `.sbc`
/// runs (the scenario `dentlab import` would write, named as the blueprint with the
/// extension `.ron`, not written anywhere).
pub fn load_blueprint_scenario(
    path: &Path,
    map_path: Option<&Path>,
) -> Result<(crate::scenario::LoadedScenario, ImportReport), ScenarioError> {
    let ship = import_file(path, map_path, &SimulationConfiguration::standard(), 0)?;
    let text = scenario_text(&ship);
    let loaded = crate::scenario::parse_scenario(&path.with_extension("ron"), &text)?;
    Ok((loaded, ship.report))
}
