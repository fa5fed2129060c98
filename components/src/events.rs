//! Simulation inputs and the per-tick resources that carry them.

use bevy_ecs::prelude::*;
use glam::{IVec3, Vec3};
use serde::{Deserialize, Serialize};

use crate::config::{FieldIssue, Fuse, SimulationConfiguration, ValidationErrors};
use crate::falloff::Falloff;
use crate::grid::GridId;
use crate::limits;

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

impl SimEvent {
    /// Appends every problem with this event to `issues`, each value bounded by the same check
    /// ([`crate::limits`]) as in a scenario file: cells within ±[`limits::MAX_COORD`],
    /// positions within 1000 km, amounts not negative, radii, speeds, masses and impulses
    /// within their limits, a projectile type that `config` (the configuration in force when
    /// the event is given) defines. Field paths are this type's field names after `path`
    /// (`line 12: event.radius_m`; nothing before them when `path` is empty). The grid is not
    /// checked: an event for a grid that does not exist does nothing.
    pub fn check(
        &self,
        config: &SimulationConfiguration,
        path: &str,
        issues: &mut Vec<FieldIssue>,
    ) {
        let f = |name: &str| limits::join(path, name);
        match self {
            SimEvent::Block(b) => {
                limits::cell(issues, &f("cell"), b.cell.to_array());
                match b.action {
                    BlockAction::Damage(x) | BlockAction::Grind(x) => {
                        limits::amount(issues, &f("action"), x);
                    }
                    BlockAction::Repair(x) => {
                        limits::unit(issues, &f("action"), x);
                    }
                    BlockAction::DestroyByDamage | BlockAction::Remove => {}
                }
            }
            SimEvent::Explosion(e) => {
                limits::metres(issues, &f("centre_m"), e.centre_m.to_array());
                limits::explosion_radius(issues, &f("radius_m"), e.radius_m);
                limits::amount(issues, &f("damage"), e.damage);
                limits::unit(issues, &f("deformation_intensity"), e.deformation_intensity);
                limits::falloff(issues, &f("falloff"), &e.falloff);
            }
            SimEvent::Impact(i) => {
                limits::metres(issues, &f("point_m"), i.point_m.to_array());
                limits::unit_vector(issues, &f("normal"), i.normal.to_array());
                limits::impulse(issues, &f("impulse"), i.impulse);
            }
            SimEvent::FireProjectile(p) => {
                limits::metres(issues, &f("origin_m"), p.origin_m.to_array());
                limits::direction(issues, &f("direction"), p.direction.to_array());
                if !config.projectiles.definitions.iter().any(|d| d.name == p.kind) {
                    issues.push(FieldIssue {
                        path: f("kind"),
                        message: format!("no projectile type {:?}", p.kind),
                    });
                }
                if let Some(v) = p.speed_mps {
                    limits::speed(issues, &f("speed_mps"), v);
                }
            }
            SimEvent::ThrowImpactor(t) => {
                limits::metres(issues, &f("origin_m"), t.origin_m.to_array());
                limits::throw_velocity(issues, &f("velocity_mps"), t.velocity_mps.to_array());
                limits::mass(issues, &f("mass_kg"), t.mass_kg);
                limits::throw_radius(issues, &f("radius_m"), t.radius_m);
                limits::unit(issues, &f("restitution"), t.restitution);
            }
        }
    }

    /// [`Self::check`] as a result: every problem at once, with field paths after `path`.
    pub fn validate(
        &self,
        config: &SimulationConfiguration,
        path: &str,
    ) -> Result<(), ValidationErrors> {
        let mut issues = Vec::new();
        self.check(config, path, &mut issues);
        if issues.is_empty() { Ok(()) } else { Err(ValidationErrors(issues)) }
    }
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
    /// Its warhead, resolved when it was fired (`None`: a plain round).
    pub warhead: Option<ProjectileWarhead>,
}

/// What a round's warhead does, copied from its definition and explosion type when the round
/// is fired: a configuration change while it flies does not change it.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectileWarhead {
    /// Explosion radius `R` in metres.
    pub radius_m: f32,
    /// Explosion damage at the centre.
    pub damage: f32,
    /// Explosion deformation intensity `S` at the centre, 0..1 of `MaxBoneOffset`.
    pub deformation_intensity: f32,
    /// Decay of the explosion's damage and deformation with `d / R`.
    pub falloff: Falloff,
    /// When it detonates besides on the first hit.
    pub fuse: Fuse,
}

impl ProjectileWarhead {
    /// The warhead of `def` under `config`: its explosion type looked up by name; `None` for a
    /// plain round, or when the type is missing (a configuration that validates always has it).
    pub fn resolve(
        def: &crate::config::ProjectileDefinition,
        config: &SimulationConfiguration,
    ) -> Option<Self> {
        let w = def.warhead.as_ref()?;
        let t = config.explosion.types.iter().find(|t| t.name == w.explosion)?;
        Some(Self {
            radius_m: t.radius_m,
            damage: t.damage,
            deformation_intensity: t.deformation_intensity,
            falloff: t.falloff.clone(),
            fuse: w.fuse,
        })
    }

    /// The explosion it sets off at `centre_m` on `grid`.
    pub fn explosion(&self, grid: GridId, centre_m: Vec3) -> Explosion {
        Explosion {
            grid,
            centre_m,
            radius_m: self.radius_m,
            damage: self.damage,
            deformation_intensity: self.deformation_intensity,
            falloff: self.falloff.clone(),
        }
    }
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

impl Impactor {
    /// The body `throw` launches, spawn number `id`, at its origin (restitution clamped to
    /// 0..=1).
    pub fn thrown(throw: &ThrowImpactor, id: u64) -> Self {
        Self {
            id,
            grid: throw.grid,
            position_m: throw.origin_m,
            velocity_mps: throw.velocity_mps,
            mass_kg: throw.mass_kg,
            radius_m: throw.radius_m,
            restitution: throw.restitution.clamp(0.0, 1.0),
            age_ticks: 0,
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{IVec3, Vec3};

    fn problems(e: SimEvent) -> Vec<String> {
        let mut v = Vec::new();
        e.check(&SimulationConfiguration::standard(), "event", &mut v);
        v.into_iter().map(|i| i.path).collect()
    }

    fn explosion(radius_m: f32, damage: f32) -> SimEvent {
        SimEvent::Explosion(Explosion {
            grid: GridId(0),
            centre_m: Vec3::ZERO,
            radius_m,
            damage,
            deformation_intensity: 0.5,
            falloff: Falloff::Linear,
        })
    }

    #[test]
    fn a_negative_grind_and_a_cell_at_i32_min_are_refused() {
        let grind = |cell, x| {
            SimEvent::Block(BlockEvent { grid: GridId(0), cell, action: BlockAction::Grind(x) })
        };
        assert!(problems(grind(IVec3::ZERO, 50.0)).is_empty());
        assert_eq!(problems(grind(IVec3::ZERO, -1e30)), ["event.action"]);
        assert_eq!(problems(grind(IVec3::new(i32::MIN, 0, 0), 1.0)), ["event.cell"]);
    }

    #[test]
    fn explosions_with_an_infinite_or_huge_radius_are_refused() {
        assert!(problems(explosion(10.0, 5000.0)).is_empty());
        assert_eq!(problems(explosion(f32::INFINITY, 0.0)), ["event.radius_m"]);
        assert_eq!(problems(explosion(1e30, f32::NAN)), ["event.radius_m", "event.damage"]);
    }

    #[test]
    fn projectiles_too_fast_or_of_no_type_are_refused() {
        let fire = |kind: &str, speed| {
            SimEvent::FireProjectile(FireProjectile {
                grid: GridId(0),
                origin_m: Vec3::ZERO,
                direction: Vec3::X,
                kind: kind.into(),
                speed_mps: speed,
            })
        };
        assert!(problems(fire("small_caliber", None)).is_empty());
        assert!(problems(fire("small_caliber", Some(100_000.0))).is_empty());
        assert_eq!(problems(fire("small_caliber", Some(1e30))), ["event.speed_mps"]);
        assert_eq!(problems(fire("small_caliber", Some(f32::NAN))), ["event.speed_mps"]);
        assert_eq!(problems(fire("railgun", None)), ["event.kind"]);
    }

    #[test]
    fn a_throw_of_radius_1000_m_is_refused() {
        let throw = |radius_m, v: f32| {
            SimEvent::ThrowImpactor(ThrowImpactor {
                grid: GridId(0),
                origin_m: Vec3::ZERO,
                velocity_mps: Vec3::new(v, 0.0, 0.0),
                mass_kg: 200.0,
                radius_m,
                restitution: 0.2,
            })
        };
        assert!(problems(throw(0.5, 20.0)).is_empty());
        assert_eq!(problems(throw(1000.0, 20.0)), ["event.radius_m"]);
        assert_eq!(problems(throw(0.5, f32::INFINITY)), ["event.velocity_mps"]);
    }

    #[test]
    fn impacts_need_a_unit_normal_and_a_bounded_impulse() {
        let impact = |normal, impulse| {
            SimEvent::Impact(Impact { grid: GridId(0), point_m: Vec3::ZERO, normal, impulse })
        };
        assert!(problems(impact(Vec3::Z, 3000.0)).is_empty());
        assert_eq!(problems(impact(Vec3::ZERO, 3000.0)), ["event.normal"]);
        assert_eq!(problems(impact(Vec3::Z, f32::NAN)), ["event.impulse"]);
    }

    #[test]
    fn an_empty_path_leaves_the_field_names_alone() {
        let mut v = Vec::new();
        explosion(0.0, 1.0).check(&SimulationConfiguration::standard(), "", &mut v);
        assert_eq!(v[0].path, "radius_m");
    }
}
