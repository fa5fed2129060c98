//! Configuration, with the seed document's names: every number a designer tunes.
//!
//! Loaded from RON; every section and field has a default, so a file names only what it
//! changes. [`SimulationConfiguration::validate`] reports every bad value with its field path.

use crate::block::{BlockDefinition, BlockKindId, BlockSize, default_block_definitions};
use crate::falloff::Falloff;
use crate::limits;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// Everything the simulation reads, as one resource.
#[derive(Resource, Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationConfiguration {
    /// The corner/edge destruction pattern.
    pub cube_grid_deformation: CubeGridDeformationConfiguration,
    /// Limits on bone offsets.
    pub bone_deformation: BoneDeformationConfiguration,
    /// The seeded random pass after a destruction pattern.
    pub random_deformation: RandomDeformationConfiguration,
    /// Explosion types.
    pub explosion: ExplosionConfiguration,
    /// Projectile types.
    pub projectiles: ProjectileConfiguration,
    /// Light impacts: cosmetic dents between a minimum and a maximum impulse.
    pub grid_impact_damage_settings: GridImpactDamageSettingsConfiguration,
    /// Block types at each size.
    pub blocks: Vec<BlockDefinition>,
}

/// How strongly the bones around a destroyed block's corner are pulled (0 = not at all,
/// 1 = the maximum, `MaxBoneOffset`, for a 2.5 m block).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CornerDeformationIntensities {
    /// The bone that represents the block's corner in the bone storage.
    pub corner_bone_intensity: f32,
    /// The neighbouring bone closer to the block's corner.
    pub closer_bone_intensity: f32,
    /// The neighbouring bone further from the block's corner.
    pub further_bone_intensity: f32,
}

impl CornerDeformationIntensities {
    /// Intensities `(corner, closer, further)`.
    pub const fn new(corner: f32, closer: f32, further: f32) -> Self {
        Self {
            corner_bone_intensity: corner,
            closer_bone_intensity: closer,
            further_bone_intensity: further,
        }
    }
}

/// One row of the deformation table: a corner position in the bone storage and its
/// intensities.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CornerTableEntry {
    /// `(min(ou, ov), max(ou, ov))`: cells from the corner, into the block, to the first
    /// lattice line on each axis (spec §3.3).
    pub offset: (u8, u8),
    /// Its intensities.
    pub intensities: CornerDeformationIntensities,
}

/// The ten table keys, in the order the table is shown and stored.
pub const CORNER_TABLE_KEYS: [(u8, u8); 10] =
    [(0, 0), (0, 1), (0, 2), (0, 3), (1, 1), (1, 2), (1, 3), (2, 2), (2, 3), (3, 3)];

/// The table key of a corner position `(ou, ov)`: mirrored positions share an entry.
pub const fn corner_table_key(ou: u8, ov: u8) -> (u8, u8) {
    if ou <= ov { (ou, ov) } else { (ov, ou) }
}

/// The shipped table. Entry (1,2) is the seed document's; the other nine were fitted by
/// `dentlab calibrate` so that all 16 corner positions pull the corner point equally far and
/// bend the exposed faces alike (see `docs/calibration.md`, which shows the numbers).
pub const DEFAULT_CORNER_DEFORMATION_INTENSITIES: [CornerDeformationIntensities; 10] = [
    CornerDeformationIntensities::new(0.461, 0.153, 0.153),
    CornerDeformationIntensities::new(0.567, 0.141, 0.175),
    CornerDeformationIntensities::new(0.549, 0.371, 0.169),
    CornerDeformationIntensities::new(0.399, 0.481, 0.155),
    CornerDeformationIntensities::new(0.686, 0.199, 0.199),
    CornerDeformationIntensities::new(0.8, 0.3, 0.375),
    CornerDeformationIntensities::new(0.469, 0.636, 0.224),
    CornerDeformationIntensities::new(0.701, 0.565, 0.565),
    CornerDeformationIntensities::new(0.333, 0.922, 0.555),
    CornerDeformationIntensities::new(0.979, 1.0, 1.0),
];

/// The corner/edge destruction pattern's settings (seed: `CubeGridDeformationConfiguration`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CubeGridDeformationConfiguration {
    /// The deformation table: ten entries, one per corner position key.
    pub corner_deformation_intensities: Vec<CornerTableEntry>,
    /// The block edge, in metres, that does full deformation; smaller blocks scale down
    /// proportionally (spec §2). Default 2.5.
    pub calibration_block_size_m: f32,
}

impl Default for CubeGridDeformationConfiguration {
    fn default() -> Self {
        Self {
            corner_deformation_intensities: CORNER_TABLE_KEYS
                .iter()
                .zip(DEFAULT_CORNER_DEFORMATION_INTENSITIES)
                .map(|(&offset, intensities)| CornerTableEntry { offset, intensities })
                .collect(),
            calibration_block_size_m: 2.5,
        }
    }
}

impl CubeGridDeformationConfiguration {
    /// The entry for key `(a, b)` (`a ≤ b`), if the table has it.
    pub fn entry(&self, key: (u8, u8)) -> Option<CornerDeformationIntensities> {
        self.corner_deformation_intensities.iter().find(|e| e.offset == key).map(|e| e.intensities)
    }

    /// A 4×4 lookup by corner position `(ou, ov)`, with mirrored positions sharing entries;
    /// missing entries read as zero (validation reports them).
    pub fn lookup(&self) -> CornerLookup {
        let mut t = [[CornerDeformationIntensities::new(0.0, 0.0, 0.0); 4]; 4];
        for (ou, row) in t.iter_mut().enumerate() {
            for (ov, cell) in row.iter_mut().enumerate() {
                if let Some(e) = self.entry(corner_table_key(ou as u8, ov as u8)) {
                    *cell = e;
                }
            }
        }
        CornerLookup(t)
    }

    /// The calibration scale `s(n)` of a block size (spec §2).
    pub fn scale(&self, size: BlockSize) -> f32 {
        size.metres() / self.calibration_block_size_m
    }
}

/// The deformation table expanded to all 16 corner positions, indexed `[ou][ov]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerLookup(pub [[CornerDeformationIntensities; 4]; 4]);

/// Limits on bone offsets (seed: `BoneDeformationConfiguration`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoneDeformationConfiguration {
    /// `MaxBoneOffset`: metres of the maximal deformation, and the longest any bone's offset
    /// may become. Default 1.0.
    pub max_bone_offset_m: f32,
    /// Smallest distance, in metres, two bones adjacent along an axis keep between their
    /// deformed positions along that axis (the no-inverted-cell guard). Default 0.1.
    pub min_bone_gap_m: f32,
}

impl Default for BoneDeformationConfiguration {
    fn default() -> Self {
        Self { max_bone_offset_m: 1.0, min_bone_gap_m: 0.1 }
    }
}

/// The seeded random pass after a destruction pattern (spec §4): each bone of the destroyed
/// block moves in a uniformly random direction by `U(min, max) · s(n) · MaxBoneOffset`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RandomDeformationConfiguration {
    /// Lower end of the random intensity, 0..1. Default 0.02.
    pub min_intensity: f32,
    /// Upper end of the random intensity, 0..1. Default 0.08.
    pub max_intensity: f32,
}

impl Default for RandomDeformationConfiguration {
    fn default() -> Self {
        Self { min_intensity: 0.02, max_intensity: 0.08 }
    }
}

/// A named explosion: what a warhead or scripted blast does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExplosionType {
    /// Name used by scenarios and the UI.
    pub name: String,
    /// Radius `R` in metres.
    pub radius_m: f32,
    /// Damage at the centre.
    pub damage: f32,
    /// Deformation intensity `S` at the centre, 0..1 of `MaxBoneOffset`.
    pub deformation_intensity: f32,
    /// Decay of damage and deformation with distance.
    #[serde(default)]
    pub falloff: Falloff,
}

/// Explosion types (spec §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExplosionConfiguration {
    /// The available explosion types.
    pub types: Vec<ExplosionType>,
}

impl Default for ExplosionConfiguration {
    fn default() -> Self {
        Self {
            types: vec![
                ExplosionType {
                    name: "warhead".into(),
                    radius_m: 10.0,
                    damage: 5000.0,
                    deformation_intensity: 0.5,
                    falloff: Falloff::Linear,
                },
                ExplosionType {
                    name: "grenade".into(),
                    radius_m: 3.0,
                    damage: 600.0,
                    deformation_intensity: 0.2,
                    falloff: Falloff::Quadratic,
                },
                ExplosionType {
                    name: "missile_warhead".into(),
                    radius_m: 4.0,
                    damage: 400.0,
                    deformation_intensity: 0.3,
                    falloff: Falloff::Smoothstep,
                },
            ],
        }
    }
}

/// A projectile type (spec §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectileDefinition {
    /// Name used by scenarios and the UI.
    pub name: String,
    /// Damage carried into the first block hit.
    pub damage: f32,
    /// Muzzle speed in m/s.
    pub speed_mps: f32,
    /// `k`: how much the projectile dents along its direction, 0..1 of `MaxBoneOffset`.
    pub deformation_coefficient: f32,
    /// Radius in metres around the hit point whose bones are dented.
    pub soft_radius_m: f32,
    /// Decay of the dent over the soft radius.
    #[serde(default)]
    pub falloff: Falloff,
    /// Distance after which it despawns, in metres.
    pub max_range_m: f32,
    /// What it carries besides its kinetic damage: an explosion it sets off (`None`: a plain
    /// round, which only dents, damages and penetrates).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warhead: Option<Warhead>,
}

/// A projectile's warhead: on its first hit (or at its fuse) the round stops and sets off an
/// explosion of a configured type at that point, run in the same tick's explosion phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Warhead {
    /// The explosion it sets off: an `explosion.types` name.
    pub explosion: String,
    /// When it detonates besides on its first hit. Default `Impact`.
    #[serde(default)]
    pub fuse: Fuse,
}

/// When a warhead detonates. Every fuse detonates on the round's first hit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Fuse {
    /// Only on the first hit; a round that hits nothing vanishes at its range.
    #[default]
    Impact,
    /// Also in the air, after this many metres of flight, if nothing was hit first.
    Distance(f32),
    /// Also where its range runs out (`max_range_m`), instead of vanishing.
    EndOfRange,
}

/// Projectile types.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProjectileConfiguration {
    /// The available projectile types.
    pub definitions: Vec<ProjectileDefinition>,
}

impl Default for ProjectileConfiguration {
    fn default() -> Self {
        Self {
            definitions: vec![
                ProjectileDefinition {
                    name: "small_caliber".into(),
                    damage: 60.0,
                    speed_mps: 400.0,
                    deformation_coefficient: 0.02,
                    soft_radius_m: 0.75,
                    falloff: Falloff::Linear,
                    max_range_m: 800.0,
                    warhead: None,
                },
                ProjectileDefinition {
                    name: "large_caliber".into(),
                    damage: 800.0,
                    speed_mps: 300.0,
                    deformation_coefficient: 0.08,
                    soft_radius_m: 1.5,
                    falloff: Falloff::Linear,
                    max_range_m: 1400.0,
                    warhead: None,
                },
                // A slow guided round: its casing deals a little kinetic damage and makes no
                // kinetic dent (k = 0); the dent is its warhead's blast.
                ProjectileDefinition {
                    name: "missile".into(),
                    damage: 50.0,
                    speed_mps: 150.0,
                    deformation_coefficient: 0.0,
                    soft_radius_m: 0.75,
                    falloff: Falloff::Linear,
                    max_range_m: 3000.0,
                    warhead: Some(Warhead {
                        explosion: "missile_warhead".into(),
                        fuse: Fuse::Impact,
                    }),
                },
            ],
        }
    }
}

/// Light impacts (seed: `GridImpactDamageSettingsConfiguration`, spec §7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridImpactDamageSettingsConfiguration {
    /// `MinCosmeticDeformationImpulse`, N·s: below it an impact does nothing.
    pub min_cosmetic_deformation_impulse: f32,
    /// `MaxCosmeticDeformationImpulse`, N·s: at it the cosmetic dent is full.
    pub max_cosmetic_deformation_impulse: f32,
    /// N·s at and above which an impact is damage, not cosmetic (≥ the maximum).
    pub damage_impulse_threshold: f32,
    /// At or above the threshold an impact deals `J · damage_per_impulse` damage.
    pub damage_per_impulse: f32,
    /// Radius in metres around the impact point whose bones are dented.
    pub cosmetic_radius_m: f32,
    /// Depth of a full cosmetic dent, 0..1 of `MaxBoneOffset`.
    pub cosmetic_max: f32,
    /// Decay of the dent over the cosmetic radius.
    pub falloff: Falloff,
}

impl Default for GridImpactDamageSettingsConfiguration {
    fn default() -> Self {
        Self {
            min_cosmetic_deformation_impulse: 500.0,
            max_cosmetic_deformation_impulse: 5000.0,
            damage_impulse_threshold: 8000.0,
            damage_per_impulse: 0.1,
            cosmetic_radius_m: 0.75,
            cosmetic_max: 0.05,
            falloff: Falloff::Smoothstep,
        }
    }
}

impl SimulationConfiguration {
    /// The shipped defaults, including light and heavy armour at four sizes.
    pub fn standard() -> Self {
        Self { blocks: default_block_definitions(), ..Self::default() }
    }

    /// Each block kind's effective deformation multiplier (spec §2), by kind id: what
    /// [`crate::BlockGrid::set_kind_multipliers`] takes.
    pub fn kind_multipliers(&self) -> Vec<f32> {
        self.blocks.iter().map(BlockDefinition::effective_multiplier).collect()
    }

    /// The id of block type `name` at `size`.
    pub fn block_kind(&self, name: &str, size: BlockSize) -> Option<BlockKindId> {
        self.blocks
            .iter()
            .position(|d| d.name == name && d.size == size)
            .map(|i| BlockKindId(i as u16))
    }

    /// The definition of a block kind.
    pub fn block(&self, id: BlockKindId) -> &BlockDefinition {
        &self.blocks[id.0 as usize]
    }

    /// Parses RON text (missing fields take their defaults; an empty `blocks` list takes the
    /// standard blocks) and validates it.
    pub fn from_ron_str(text: &str) -> Result<Self, ConfigError> {
        let mut cfg: Self = ron::from_str(text).map_err(ConfigError::Parse)?;
        if cfg.blocks.is_empty() {
            cfg.blocks = default_block_definitions();
        }
        cfg.validate().map_err(ConfigError::Invalid)?;
        Ok(cfg)
    }

    /// The configuration as pretty RON.
    pub fn to_ron_string(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .expect("configuration always serialises")
    }

    /// Whether `self` may replace `before` during a run: placed blocks name their type by its
    /// place in `blocks` ([`BlockKindId`]), so every type of `before` must keep its place
    /// (name and size); its values may change and new types may follow. One issue per type
    /// that moved or went, with its field path (`blocks[i]`).
    pub fn keeps_block_kinds_of(&self, before: &Self) -> Result<(), ValidationErrors> {
        let issues: Vec<FieldIssue> = before
            .blocks
            .iter()
            .enumerate()
            .filter(|(i, old)| {
                self.blocks.get(*i).is_none_or(|new| new.name != old.name || new.size != old.size)
            })
            .map(|(i, old)| FieldIssue {
                path: format!("blocks[{i}]"),
                message: format!(
                    "was {} at {} m: during a run every block type must keep its place in the \
                     list (placed blocks refer to it by place); change its values, or add new \
                     types at the end",
                    old.name,
                    f32::from(old.size)
                ),
            })
            .collect();
        if issues.is_empty() { Ok(()) } else { Err(ValidationErrors(issues)) }
    }

    /// Every problem with the values, each with its field path; empty means valid. Every
    /// value is bounded by the same checks ([`crate::limits`]) as the events that use it.
    pub fn validate(&self) -> Result<(), ValidationErrors> {
        let mut v = Vec::new();
        self.check(&mut v);
        if v.is_empty() { Ok(()) } else { Err(ValidationErrors(v)) }
    }

    /// Things that are valid but probably not what a designer wants (the UI shows them).
    pub fn warnings(&self) -> Vec<FieldIssue> {
        let mut out = Vec::new();
        for (i, e) in self.cube_grid_deformation.corner_deformation_intensities.iter().enumerate() {
            let c = e.intensities;
            if e.offset.0 == e.offset.1 && c.closer_bone_intensity != c.further_bone_intensity {
                out.push(FieldIssue {
                    path: format!("cube_grid_deformation.corner_deformation_intensities[{i}]"),
                    message: format!(
                        "offset {:?} is on the diagonal: closer ({}) and further ({}) should be equal or the two mirrored corners look different",
                        e.offset, c.closer_bone_intensity, c.further_bone_intensity
                    ),
                });
            }
        }
        out
    }

    fn check(&self, v: &mut Vec<FieldIssue>) {
        let err = |v: &mut Vec<FieldIssue>, path: String, message: String| {
            v.push(FieldIssue { path, message });
        };
        let cg = &self.cube_grid_deformation;
        let table = "cube_grid_deformation.corner_deformation_intensities";
        // More entries than the 16 corner positions cannot be right: say so once.
        if limits::count(v, table, cg.corner_deformation_intensities.len(), 16) {
            for (i, e) in cg.corner_deformation_intensities.iter().enumerate() {
                let p = format!("{table}[{i}]");
                let (a, b) = e.offset;
                if a > 3 || b > 3 {
                    err(
                        v,
                        format!("{p}.offset"),
                        format!("{:?}: each coordinate must be 0..=3", e.offset),
                    );
                } else if a > b {
                    err(
                        v,
                        format!("{p}.offset"),
                        format!(
                            "{:?} is the mirror of ({b}, {a}): write the smaller first",
                            e.offset
                        ),
                    );
                }
                if cg.corner_deformation_intensities[..i].iter().any(|o| o.offset == e.offset) {
                    err(v, format!("{p}.offset"), format!("{:?} appears more than once", e.offset));
                }
                let c = e.intensities;
                for (name, x) in [
                    ("corner_bone_intensity", c.corner_bone_intensity),
                    ("closer_bone_intensity", c.closer_bone_intensity),
                    ("further_bone_intensity", c.further_bone_intensity),
                ] {
                    limits::unit(v, &format!("{p}.intensities.{name}"), x);
                }
            }
            for key in CORNER_TABLE_KEYS {
                if cg.entry(key).is_none() {
                    err(
                        v,
                        table.to_string(),
                        format!("no entry for offset {key:?} (the table needs all ten)"),
                    );
                }
            }
        }
        limits::in_range(
            v,
            "cube_grid_deformation.calibration_block_size_m",
            cg.calibration_block_size_m,
            limits::MIN_CALIBRATION_BLOCK_M,
            limits::MAX_CALIBRATION_BLOCK_M,
        );

        let bd = &self.bone_deformation;
        limits::positive_up_to(
            v,
            "bone_deformation.max_bone_offset_m",
            bd.max_bone_offset_m,
            limits::MAX_BONE_OFFSET_M,
        );
        if !(bd.min_bone_gap_m.is_finite() && (0.0..1.0).contains(&bd.min_bone_gap_m)) {
            err(
                v,
                "bone_deformation.min_bone_gap_m".into(),
                format!("{:?} must be in 0..1 m (the bone spacing)", bd.min_bone_gap_m),
            );
        }

        let rd = &self.random_deformation;
        limits::unit(v, "random_deformation.min_intensity", rd.min_intensity);
        limits::unit(v, "random_deformation.max_intensity", rd.max_intensity);
        if rd.min_intensity > rd.max_intensity {
            err(
                v,
                "random_deformation".into(),
                format!(
                    "min_intensity {} exceeds max_intensity {}",
                    rd.min_intensity, rd.max_intensity
                ),
            );
        }

        let types = &self.explosion.types;
        // Warheads name explosion types: looked up only in a list that is not refused whole.
        let types_listed = limits::count(v, "explosion.types", types.len(), limits::MAX_TYPES);
        if types_listed {
            for (i, t) in types.iter().enumerate() {
                let p = format!("explosion.types[{i}]");
                unique(v, &p, &t.name, types[..i].iter().map(|o| &o.name));
                limits::explosion_radius(v, &format!("{p}.radius_m"), t.radius_m);
                limits::amount(v, &format!("{p}.damage"), t.damage);
                limits::unit(v, &format!("{p}.deformation_intensity"), t.deformation_intensity);
                limits::falloff(v, &format!("{p}.falloff"), &t.falloff);
            }
        }
        let defs = &self.projectiles.definitions;
        if limits::count(v, "projectiles.definitions", defs.len(), limits::MAX_TYPES) {
            for (i, d) in defs.iter().enumerate() {
                let p = format!("projectiles.definitions[{i}]");
                unique(v, &p, &d.name, defs[..i].iter().map(|o| &o.name));
                limits::amount(v, &format!("{p}.damage"), d.damage);
                limits::speed(v, &format!("{p}.speed_mps"), d.speed_mps);
                limits::unit(v, &format!("{p}.deformation_coefficient"), d.deformation_coefficient);
                limits::dent_radius(v, &format!("{p}.soft_radius_m"), d.soft_radius_m);
                limits::range(v, &format!("{p}.max_range_m"), d.max_range_m);
                limits::falloff(v, &format!("{p}.falloff"), &d.falloff);
                if let Some(w) = &d.warhead {
                    let p = format!("{p}.warhead");
                    if types_listed && !types.iter().any(|t| t.name == w.explosion) {
                        err(
                            v,
                            format!("{p}.explosion"),
                            format!(
                                "no explosion type {:?} in explosion.types (it has {}): a list \
                                 given there replaces the shipped one whole, so it must hold \
                                 every type the warheads name (the shipped missile's is \
                                 \"missile_warhead\")",
                                w.explosion,
                                types
                                    .iter()
                                    .map(|t| format!("{:?}", t.name))
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        );
                    }
                    if let Fuse::Distance(m) = w.fuse {
                        limits::range(v, &format!("{p}.fuse"), m);
                    }
                }
            }
        }

        let gi = &self.grid_impact_damage_settings;
        let p = "grid_impact_damage_settings";
        limits::impulse(
            v,
            &format!("{p}.min_cosmetic_deformation_impulse"),
            gi.min_cosmetic_deformation_impulse,
        );
        limits::impulse(
            v,
            &format!("{p}.max_cosmetic_deformation_impulse"),
            gi.max_cosmetic_deformation_impulse,
        );
        limits::impulse(v, &format!("{p}.damage_impulse_threshold"), gi.damage_impulse_threshold);
        if gi.min_cosmetic_deformation_impulse >= gi.max_cosmetic_deformation_impulse {
            err(
                v,
                format!("{p}.max_cosmetic_deformation_impulse"),
                format!(
                    "{} must exceed min_cosmetic_deformation_impulse {}",
                    gi.max_cosmetic_deformation_impulse, gi.min_cosmetic_deformation_impulse
                ),
            );
        }
        if gi.damage_impulse_threshold < gi.max_cosmetic_deformation_impulse {
            err(
                v,
                format!("{p}.damage_impulse_threshold"),
                format!(
                    "{} must be at least max_cosmetic_deformation_impulse {}",
                    gi.damage_impulse_threshold, gi.max_cosmetic_deformation_impulse
                ),
            );
        }
        limits::in_range(
            v,
            &format!("{p}.damage_per_impulse"),
            gi.damage_per_impulse,
            0.0,
            limits::MAX_DAMAGE_PER_IMPULSE,
        );
        limits::dent_radius(v, &format!("{p}.cosmetic_radius_m"), gi.cosmetic_radius_m);
        limits::unit(v, &format!("{p}.cosmetic_max"), gi.cosmetic_max);
        limits::falloff(v, &format!("{p}.falloff"), &gi.falloff);

        if limits::count(v, "blocks", self.blocks.len(), limits::MAX_TYPES) {
            for (i, b) in self.blocks.iter().enumerate() {
                let p = format!("blocks[{i}]");
                if self.blocks[..i].iter().any(|o| o.name == b.name && o.size == b.size) {
                    err(v, p.to_string(), format!("{} at {} is defined twice", b.name, b.size));
                }
                limits::integrity(v, &format!("{p}.integrity"), b.integrity);
                limits::in_range(
                    v,
                    &format!("{p}.deformation_ratio"),
                    b.deformation_ratio,
                    0.0,
                    limits::MAX_DEFORMATION_RATIO,
                );
                limits::unit(v, &format!("{p}.deformation_resistance"), b.deformation_resistance);
                limits::unit(v, &format!("{p}.deformation_multiplier"), b.deformation_multiplier);
            }
        }
    }
}

fn unique<'a>(
    v: &mut Vec<FieldIssue>,
    path: &str,
    name: &str,
    mut before: impl Iterator<Item = &'a String>,
) {
    if name.is_empty() {
        v.push(FieldIssue { path: format!("{path}.name"), message: "must not be empty".into() });
    } else if before.any(|o| o == name) {
        v.push(FieldIssue {
            path: format!("{path}.name"),
            message: format!("{name:?} is defined twice"),
        });
    }
}

/// One bad (or suspicious) value and where it is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldIssue {
    /// Field path, e.g. `bone_deformation.max_bone_offset_m`.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for FieldIssue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

/// Every validation failure at once.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{} invalid value(s):\n{}", .0.len(), .0.iter().map(|i| format!("  {i}")).collect::<Vec<_>>().join("\n"))]
pub struct ValidationErrors(pub Vec<FieldIssue>);

/// A configuration that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Not valid RON, or a field of the wrong type or name.
    #[error("{0}")]
    Parse(ron::error::SpannedError),
    /// Parsed, but with values out of range.
    #[error("{0}")]
    Invalid(ValidationErrors),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_round_trip_through_ron() {
        let cfg = SimulationConfiguration::standard();
        cfg.validate().unwrap();
        assert!(cfg.warnings().is_empty());
        let text = cfg.to_ron_string();
        assert_eq!(SimulationConfiguration::from_ron_str(&text).unwrap(), cfg);
    }

    #[test]
    fn a_partial_file_takes_defaults_for_the_rest() {
        let cfg =
            SimulationConfiguration::from_ron_str("(bone_deformation: (max_bone_offset_m: 0.5))")
                .unwrap();
        assert_eq!(cfg.bone_deformation.max_bone_offset_m, 0.5);
        assert_eq!(cfg.bone_deformation.min_bone_gap_m, 0.1);
        assert_eq!(cfg.blocks, default_block_definitions());
    }

    #[test]
    fn the_seed_entry_is_in_the_default_table() {
        let cfg = CubeGridDeformationConfiguration::default();
        assert_eq!(cfg.entry((1, 2)), Some(CornerDeformationIntensities::new(0.8, 0.3, 0.375)));
        // (2, 1) is the mirror of (1, 2): the lookup gives both the same entry.
        let l = cfg.lookup();
        assert_eq!(l.0[1][2], l.0[2][1]);
    }

    #[test]
    fn validation_reports_every_bad_value_with_its_path() {
        let mut cfg = SimulationConfiguration::standard();
        cfg.bone_deformation.max_bone_offset_m = f32::NAN;
        cfg.random_deformation.min_intensity = 0.5;
        cfg.random_deformation.max_intensity = 0.1;
        cfg.cube_grid_deformation.corner_deformation_intensities[3]
            .intensities
            .closer_bone_intensity = 1.5;
        cfg.cube_grid_deformation.corner_deformation_intensities[9].offset = (3, 2);
        cfg.grid_impact_damage_settings.damage_impulse_threshold = 10.0;
        cfg.blocks[2].integrity = -1.0;
        let errs = cfg.validate().unwrap_err().0;
        let paths: Vec<&str> = errs.iter().map(|e| e.path.as_str()).collect();
        for want in [
            "bone_deformation.max_bone_offset_m",
            "random_deformation",
            "cube_grid_deformation.corner_deformation_intensities[3].intensities.closer_bone_intensity",
            "cube_grid_deformation.corner_deformation_intensities[9].offset",
            "cube_grid_deformation.corner_deformation_intensities",
            "grid_impact_damage_settings.damage_impulse_threshold",
            "blocks[2].integrity",
        ] {
            assert!(paths.contains(&want), "missing {want} in {paths:?}");
        }
    }

    #[test]
    fn every_config_type_is_bounded_like_the_events_that_use_it() {
        let mut cfg = SimulationConfiguration::standard();
        cfg.explosion.types[0].radius_m = 1e30;
        cfg.explosion.types[1].damage = -1.0;
        cfg.projectiles.definitions[0].speed_mps = 1e9;
        cfg.projectiles.definitions[0].soft_radius_m = 1e6;
        cfg.projectiles.definitions[1].max_range_m = f32::INFINITY;
        cfg.grid_impact_damage_settings.cosmetic_radius_m = 500.0;
        cfg.blocks[0].integrity = 1e30;
        cfg.blocks[1].deformation_ratio = 1e30;
        cfg.bone_deformation.max_bone_offset_m = 1e30;
        cfg.cube_grid_deformation.calibration_block_size_m = 1e-30;
        let errs = cfg.validate().unwrap_err().0;
        let paths: Vec<&str> = errs.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "cube_grid_deformation.calibration_block_size_m",
                "bone_deformation.max_bone_offset_m",
                "explosion.types[0].radius_m",
                "explosion.types[1].damage",
                "projectiles.definitions[0].speed_mps",
                "projectiles.definitions[0].soft_radius_m",
                "projectiles.definitions[1].max_range_m",
                "grid_impact_damage_settings.cosmetic_radius_m",
                "blocks[0].integrity",
                "blocks[1].deformation_ratio",
            ]
        );
        assert_eq!(errs[2].message, "1e30 must be a finite number in (0, 1000]");
        assert_eq!(errs[4].message, "1000000000.0 must be a finite number in (0, 100000]");
    }

    #[test]
    fn long_lists_are_refused_once_not_checked_pairwise() {
        let mut cfg = SimulationConfiguration::standard();
        let t = cfg.explosion.types[0].clone();
        cfg.explosion.types =
            (0..300).map(|i| ExplosionType { name: i.to_string(), ..t.clone() }).collect();
        let errs = cfg.validate().unwrap_err().0;
        assert_eq!(errs.len(), 1);
        assert_eq!(errs[0].path, "explosion.types");
        assert_eq!(errs[0].message, "300 entries is over the limit of 256");
    }

    #[test]
    fn a_warhead_must_name_a_known_explosion_type_and_a_bounded_fuse() {
        let mut cfg = SimulationConfiguration::standard();
        assert_eq!(cfg.projectiles.definitions[2].name, "missile");
        cfg.projectiles.definitions[2].warhead =
            Some(Warhead { explosion: "nuke".into(), fuse: Fuse::Distance(f32::NAN) });
        cfg.projectiles.definitions[0].warhead =
            Some(Warhead { explosion: "grenade".into(), fuse: Fuse::Distance(-5.0) });
        cfg.projectiles.definitions[1].warhead =
            Some(Warhead { explosion: "grenade".into(), fuse: Fuse::Distance(2e6) });
        let errs = cfg.validate().unwrap_err().0;
        let got: Vec<(&str, &str)> =
            errs.iter().map(|e| (e.path.as_str(), e.message.as_str())).collect();
        assert_eq!(
            got,
            [
                (
                    "projectiles.definitions[0].warhead.fuse",
                    "-5.0 must be a finite number in (0, 1000000]"
                ),
                (
                    "projectiles.definitions[1].warhead.fuse",
                    "2000000.0 must be a finite number in (0, 1000000]"
                ),
                (
                    "projectiles.definitions[2].warhead.explosion",
                    "no explosion type \"nuke\" in explosion.types (it has \"warhead\", \
                     \"grenade\", \"missile_warhead\"): a list given there replaces the \
                     shipped one whole, so it must hold every type the warheads name (the \
                     shipped missile's is \"missile_warhead\")"
                ),
                (
                    "projectiles.definitions[2].warhead.fuse",
                    "NaN must be a finite number in (0, 1000000]"
                ),
            ]
        );
    }

    #[test]
    fn a_definition_without_a_warhead_still_loads_and_the_fuse_defaults_to_impact() {
        let cfg = SimulationConfiguration::from_ron_str(
            "(projectiles: (definitions: [
                (name: \"old\", damage: 1.0, speed_mps: 10.0, deformation_coefficient: 0.1,
                 soft_radius_m: 1.0, max_range_m: 100.0),
                (name: \"rocket\", damage: 1.0, speed_mps: 10.0, deformation_coefficient: 0.0,
                 soft_radius_m: 1.0, max_range_m: 100.0, warhead: Some((explosion: \"grenade\"))),
                (name: \"flak\", damage: 1.0, speed_mps: 10.0, deformation_coefficient: 0.0,
                 soft_radius_m: 1.0, max_range_m: 100.0,
                 warhead: Some((explosion: \"grenade\", fuse: Distance(40.0)))),
            ]))",
        )
        .unwrap();
        let d = &cfg.projectiles.definitions;
        assert_eq!(d[0].warhead, None);
        assert_eq!(d[1].warhead, Some(Warhead { explosion: "grenade".into(), fuse: Fuse::Impact }));
        assert_eq!(d[2].warhead.as_ref().unwrap().fuse, Fuse::Distance(40.0));
        // A plain round writes no `warhead` field, as before warheads existed.
        assert!(!cfg.to_ron_string().contains("warhead: None"));
    }

    #[test]
    fn syntax_errors_carry_a_position() {
        let err =
            SimulationConfiguration::from_ron_str("(bone_deformation: (max_bone_offset_m: ))")
                .unwrap_err();
        match err {
            ConfigError::Parse(e) => assert_eq!(e.span.start.line, 1),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unknown_fields_are_rejected() {
        assert!(
            SimulationConfiguration::from_ron_str("(bone_deformation: (max_offset: 1.0))").is_err()
        );
    }
}
