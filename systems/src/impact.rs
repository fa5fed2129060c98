//! Trigger 4: light impacts (spec §7), and the impactor bodies that make them.
//!
//! Between `MinCosmeticDeformationImpulse` and the damage threshold an impact leaves a
//! cosmetic dent that pushes into the block and never damages it; below the minimum nothing
//! happens; at or above the threshold it is damage instead.

use crate::damage::apply_damage;
use crate::projectile::{WORLD_LIMIT_M, dent_block};
use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;
use glam::{IVec3, Vec3};

/// Seconds of flight after which an impactor despawns, whatever the tick rate.
pub const IMPACTOR_MAX_AGE_S: f32 = 10.0;

/// The most sub-steps a thrown body takes in one tick (each at most half its radius and half
/// a cell long; a faster body takes longer ones).
pub const MAX_IMPACTOR_SUBSTEPS: u32 = 10_000;

/// The most thrown bodies in flight at once, over all grids. A throw that would exceed it
/// is dropped (counted in `EventStats::dropped`).
pub const MAX_IMPACTORS_IN_FLIGHT: usize = 1_024;

/// The most impacts applied in one tick (the queued `Impact` events first, then the
/// contacts of thrown bodies, in order); the rest are dropped (counted in
/// [`ImpactStats::dropped`]).
pub const MAX_IMPACTS_PER_TICK: usize = 16_384;

/// Cells of a contact search's box (clipped to the grid) up to which it simply tests every
/// cell; a larger box is searched chunk by chunk, nearest chunks first.
const CONTACT_SCAN_CELLS: i64 = 4096;

/// Counters of this tick's impacts.
#[derive(Resource, Default, Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImpactStats {
    /// Impacts below the minimum impulse, or that found no block.
    pub ignored: u64,
    /// Cosmetic dents.
    pub cosmetic: u64,
    /// Impacts at or above the damage threshold.
    pub damaging: u64,
    /// Bones dented.
    pub bones_moved: u64,
    /// Contacts made by impactors.
    pub contacts: u64,
    /// Impacts beyond [`MAX_IMPACTS_PER_TICK`], not applied.
    pub dropped: u64,
    /// Thrown bodies despawned because their position, velocity, radius or mass was not a
    /// finite number (or the radius was negative).
    pub invalid: u64,
}

/// What an impact of impulse `j` does under `settings`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImpactResponse {
    /// Below the minimum: nothing.
    Ignored,
    /// A cosmetic dent of strength `t` in 0..=1.
    Cosmetic(f32),
    /// Damage of this amount.
    Damage(f32),
}

/// The impulse → response curve of spec §7.
pub fn impact_response(s: &GridImpactDamageSettingsConfiguration, j: f32) -> ImpactResponse {
    if j.is_nan() || j < s.min_cosmetic_deformation_impulse {
        ImpactResponse::Ignored
    } else if j >= s.damage_impulse_threshold {
        ImpactResponse::Damage(j * s.damage_per_impulse)
    } else {
        let span = s.max_cosmetic_deformation_impulse - s.min_cosmetic_deformation_impulse;
        let t = ((j - s.min_cosmetic_deformation_impulse) / span).clamp(0.0, 1.0);
        ImpactResponse::Cosmetic(t)
    }
}

/// Applies one impact to its grid.
pub fn apply_impact(
    i: &Impact,
    grid: &mut BlockGrid,
    bones: &mut BoneStorage,
    integrity: &mut Query<&mut Integrity>,
    queue: &mut DestructionQueue,
    config: &SimulationConfiguration,
    stats: &mut ImpactStats,
) {
    let n = i.normal.normalize_or_zero();
    // The block just inside the surface at the point.
    let inside = i.point_m - n * (CELL_SIZE_M * 0.5);
    let Some((entity, block)) = grid.block_at((inside / CELL_SIZE_M).floor().as_ivec3()) else {
        stats.ignored += 1;
        return;
    };
    let s = &config.grid_impact_damage_settings;
    match impact_response(s, i.impulse) {
        ImpactResponse::Ignored => stats.ignored += 1,
        ImpactResponse::Damage(d) => {
            stats.damaging += 1;
            if let Ok(mut hp) = integrity.get_mut(entity) {
                apply_damage(grid, entity, &block, &mut hp, d, queue);
            }
        }
        ImpactResponse::Cosmetic(t) => {
            stats.cosmetic += 1;
            let def = config.block(block.kind);
            if n == Vec3::ZERO {
                return;
            }
            // A rigid block's bones have multiplier 0 (spec §2): the dent moves none.
            let max = config.bone_deformation.max_bone_offset_m;
            let amount = t * def.deformation_ratio * s.cosmetic_max * max;
            stats.bones_moved += dent_block(
                bones,
                grid,
                &block,
                i.point_m,
                -n * amount,
                s.cosmetic_radius_m,
                &s.falloff,
                max,
                Trigger::Impact,
            ) as u64;
        }
    }
}

/// Where a sphere touches the grid: the closest point of the nearest occupied cell within
/// `radius` of `centre`, and the outward normal there. Among cells equally near, the first in
/// (z, y, x) order. Only the part of the sphere's box inside the grid's blocks is searched;
/// a large one chunk by chunk, nearest first, so a sphere far larger than the grid costs
/// about the grid's chunks, not its own volume.
pub fn contact(grid: &BlockGrid, centre: Vec3, radius: f32) -> Option<(Vec3, Vec3)> {
    let (glo, ghi) = grid.cell_bounds()?;
    let lo = ((centre - Vec3::splat(radius)) / CELL_SIZE_M).floor().as_ivec3().max(glo);
    let hi = ((centre + Vec3::splat(radius)) / CELL_SIZE_M).floor().as_ivec3().min(ghi);
    if lo.cmpgt(hi).any() {
        return None;
    }
    let r2 = radius * radius;
    let d = (hi - lo + IVec3::ONE).as_i64vec3();
    let mut best: Option<Near> = None;
    if d.x * d.y * d.z <= CONTACT_SCAN_CELLS {
        scan_cells(grid, centre, r2, lo, hi, &mut best);
    } else {
        // Chunks of 16³ cells meeting the box, by the distance from the centre to the part
        // of the box they hold (never more than any of their cells' distance: rounding is
        // monotonic), nearest first, until the next is further than the best cell found.
        let (clo, chi) = (lo >> 4i32, hi >> 4i32);
        let mut chunks = Vec::new();
        for z in clo.z..=chi.z {
            for y in clo.y..=chi.y {
                for x in clo.x..=chi.x {
                    let c = IVec3::new(x, y, z);
                    if !grid.has_cell_chunk(c) {
                        continue;
                    }
                    let (a, b) = ((c << 4i32).max(lo), ((c << 4i32) + IVec3::splat(15)).min(hi));
                    let min = a.as_vec3() * CELL_SIZE_M;
                    let max = (b + IVec3::ONE).as_vec3() * CELL_SIZE_M;
                    let d2 = (centre - centre.clamp(min, max)).length_squared();
                    if d2 <= r2 {
                        chunks.push((d2, a, b));
                    }
                }
            }
        }
        chunks.sort_by(|p, q| {
            p.0.total_cmp(&q.0).then((p.1.z, p.1.y, p.1.x).cmp(&(q.1.z, q.1.y, q.1.x)))
        });
        for (d2, a, b) in chunks {
            if best.is_some_and(|n| d2 > n.d2) {
                break;
            }
            scan_cells(grid, centre, r2, a, b, &mut best);
        }
    }
    let Near { d2, point, .. } = best?;
    let n = if d2 > 0.0 { (centre - point) / d2.sqrt() } else { Vec3::ZERO };
    Some((point, n))
}

/// The nearest occupied cell a contact search has found.
#[derive(Clone, Copy)]
struct Near {
    d2: f32,
    cell: IVec3,
    point: Vec3,
}

/// Tests every occupied cell of `lo..=hi` within `r2` of `centre` against `best`: nearer
/// wins, and among equally near, the first in (z, y, x) order.
fn scan_cells(
    grid: &BlockGrid,
    centre: Vec3,
    r2: f32,
    lo: IVec3,
    hi: IVec3,
    best: &mut Option<Near>,
) {
    for z in lo.z..=hi.z {
        for y in lo.y..=hi.y {
            for x in lo.x..=hi.x {
                let c = IVec3::new(x, y, z);
                if !grid.is_occupied(c) {
                    continue;
                }
                let min = c.as_vec3() * CELL_SIZE_M;
                let closest = centre.clamp(min, min + Vec3::splat(CELL_SIZE_M));
                let d2 = (centre - closest).length_squared();
                let key = (c.z, c.y, c.x);
                if d2 <= r2
                    && best.is_none_or(|n| {
                        d2 < n.d2 || (d2 == n.d2 && key < (n.cell.z, n.cell.y, n.cell.x))
                    })
                {
                    *best = Some(Near { d2, cell: c, point: closest });
                }
            }
        }
    }
}

/// One tick of a thrown body's flight on `grid` (`dt` seconds): sub-steps of at most half its
/// radius (and half a cell), so the sphere cannot skip through a block, until the first
/// contact it is not separating from; there it bounces (restitution) and rests on the
/// surface, and the impact it makes is returned. Moves only `body`.
pub fn impactor_step(grid: &BlockGrid, body: &mut Impactor, dt: f32) -> Option<Impact> {
    let travel = body.velocity_mps * dt;
    let sub = (body.radius_m.min(CELL_SIZE_M) * 0.5).max(1e-3);
    let n = ((travel.length() / sub).ceil() as u32).clamp(1, MAX_IMPACTOR_SUBSTEPS);
    for _ in 0..n {
        body.position_m += travel / n as f32;
        let Some((point, normal)) = contact(grid, body.position_m, body.radius_m) else {
            continue;
        };
        let normal =
            if normal == Vec3::ZERO { -body.velocity_mps.normalize_or_zero() } else { normal };
        let vn = body.velocity_mps.dot(normal);
        if vn >= 0.0 {
            continue; // separating
        }
        let impulse = (1.0 + body.restitution) * body.mass_kg * -vn;
        let bounce = normal * ((1.0 + body.restitution) * vn);
        body.velocity_mps -= bounce;
        body.position_m = point + normal * body.radius_m;
        return Some(Impact { grid: body.grid, point_m: point, normal, impulse });
    }
    None
}

/// A thrown body's flight as [`impactor_flight`] foresees it.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpactorFlight {
    /// Its centre at the start and after every tick flown, grid metres.
    pub positions_m: Vec<Vec3>,
    /// Its first contact (where it lands), if it makes one within the ticks it may fly.
    pub landing: Option<Impact>,
}

/// A pure query: the flight of `body` over `grid` tick by tick, by the impact phase's own
/// step ([`impactor_step`]), until its first contact, the age at which the phase despawns it
/// ([`IMPACTOR_MAX_AGE_S`], at most `max_ticks`), leaving [`WORLD_LIMIT_M`], or leaving the
/// grid's box for good (flying straight away from it: no step can bring it back). Each tick
/// costs at most [`MAX_IMPACTOR_SUBSTEPS`] contact searches, each bounded by the grid.
pub fn impactor_flight(
    grid: &BlockGrid,
    body: &Impactor,
    dt: f32,
    max_ticks: u32,
) -> ImpactorFlight {
    let mut b = body.clone();
    let mut out = ImpactorFlight { positions_m: vec![b.position_m], landing: None };
    let sound = b.position_m.is_finite()
        && b.velocity_mps.is_finite()
        && b.radius_m.is_finite()
        && b.radius_m >= 0.0
        && b.mass_kg.is_finite()
        && b.restitution.is_finite()
        && dt.is_finite()
        && dt > 0.0;
    let Some((lo, hi)) = grid.cell_bounds().filter(|_| sound) else {
        return out;
    };
    let lo_m = lo.as_vec3() * CELL_SIZE_M - Vec3::splat(b.radius_m);
    let hi_m = (hi + IVec3::ONE).as_vec3() * CELL_SIZE_M + Vec3::splat(b.radius_m);
    for age in 1..=max_ticks {
        if let Some(i) = impactor_step(grid, &mut b, dt) {
            out.positions_m.push(b.position_m);
            out.landing = Some(i);
            break;
        }
        out.positions_m.push(b.position_m);
        let (p, v) = (b.position_m, b.velocity_mps);
        let away =
            (0..3).any(|a| (p[a] < lo_m[a] && v[a] <= 0.0) || (p[a] > hi_m[a] && v[a] >= 0.0));
        // As the phase despawns it: after the tick that takes it past its age.
        if away || age as f32 * dt > IMPACTOR_MAX_AGE_S || p.length() > WORLD_LIMIT_M {
            break;
        }
    }
    out
}

/// The impact phase: impactors fly (in spawn order) and queue impacts on contact, then every
/// queued impact is applied in order.
pub fn impact_system(
    step: Res<FixedStep>,
    config: Res<SimulationConfiguration>,
    mut impacts: ResMut<ImpactQueue>,
    mut queue: ResMut<DestructionQueue>,
    mut stats: ResMut<ImpactStats>,
    mut impactors: Query<(Entity, &mut Impactor)>,
    mut grids: Query<(&GridId, &mut BlockGrid, &mut BoneStorage)>,
    mut integrity: Query<&mut Integrity>,
    mut commands: Commands,
) {
    *stats = ImpactStats::default();
    let mut order: Vec<(u64, Entity)> = impactors.iter().map(|(e, i)| (i.id, e)).collect();
    order.sort_unstable();
    for (_, entity) in order {
        let Ok((_, mut body)) = impactors.get_mut(entity) else {
            continue;
        };
        body.age_ticks += 1;
        let sound = body.position_m.is_finite()
            && body.velocity_mps.is_finite()
            && body.radius_m.is_finite()
            && body.radius_m >= 0.0
            && body.mass_kg.is_finite()
            && body.restitution.is_finite();
        if !sound {
            // Nothing sound to move: gone, deterministically, before it touches anything.
            stats.invalid += 1;
            commands.entity(entity).despawn();
            continue;
        }
        let Some((_, grid, _)) = grids.iter().find(|(id, ..)| **id == body.grid) else {
            continue;
        };
        let mut despawn = false;
        if let Some(i) = impactor_step(grid, &mut body, step.0) {
            impacts.0.push(i);
            stats.contacts += 1;
            if body.restitution == 0.0 {
                despawn = true;
            }
        }
        if despawn
            || body.age_ticks as f32 * step.0 > IMPACTOR_MAX_AGE_S
            || body.position_m.length() > WORLD_LIMIT_M
        {
            commands.entity(entity).despawn();
        }
    }
    for (k, i) in impacts.0.drain(..).enumerate() {
        if k >= MAX_IMPACTS_PER_TICK {
            stats.dropped += 1;
            continue;
        }
        if let Some((_, mut grid, mut bones)) = grids.iter_mut().find(|(id, ..)| **id == i.grid) {
            apply_impact(
                &i,
                &mut grid,
                &mut bones,
                &mut integrity,
                &mut queue,
                &config,
                &mut stats,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(at: Vec3, v: Vec3) -> Impactor {
        Impactor {
            id: 1,
            grid: GridId(0),
            position_m: at,
            velocity_mps: v,
            mass_kg: 100.0,
            radius_m: 0.5,
            restitution: 0.0,
            age_ticks: 0,
        }
    }

    /// A 1 m block (4 cells) with its minimum cell at the origin: 0 .. 1 m on each axis.
    fn one_block() -> BlockGrid {
        let mut g = BlockGrid::new();
        let b = Block { min: IVec3::ZERO, size: BlockSize::One, kind: BlockKindId(0) };
        g.insert(Entity::from_raw_u32(1).expect("entity"), b).expect("free");
        g
    }

    #[test]
    fn a_body_thrown_at_a_block_flies_tick_by_tick_and_lands_on_its_face() {
        // Centre at x = -2.5 m, 10 m/s along +x, 0.5 m radius, 0.1 s ticks: 1 m a tick in
        // sub-steps of at most half of min(radius, a cell) = 0.125 m, so 8 of 0.125 m. After
        // tick 1 the centre is at x = -1.5; the sphere first touches the face x = 0 when its
        // centre reaches x = -0.5, at the 8th sub-step of tick 2. The touching cell first in
        // (z, y, x) order is (0, 1, 1), whose closest point is (0, 0.5, 0.5).
        let g = one_block();
        let f = impactor_flight(
            &g,
            &body(Vec3::new(-2.5, 0.5, 0.5), Vec3::new(10.0, 0.0, 0.0)),
            0.1,
            600,
        );
        let landing = f.landing.expect("lands");
        assert_eq!(landing.point_m, Vec3::new(0.0, 0.5, 0.5));
        assert_eq!(landing.normal, Vec3::new(-1.0, 0.0, 0.0));
        // (1 + e) · m · |v·n| = 1 · 100 · 10.
        assert_eq!(landing.impulse, 1000.0);
        assert_eq!(f.positions_m.len(), 3);
        assert_eq!(f.positions_m[0], Vec3::new(-2.5, 0.5, 0.5));
        assert!((f.positions_m[1].x - -1.5).abs() < 1e-5, "{:?}", f.positions_m);
        // Resting on the face: centre one radius out.
        assert_eq!(f.positions_m[2], Vec3::new(-0.5, 0.5, 0.5));
    }

    #[test]
    fn a_body_flying_away_from_the_grid_stops_being_followed_at_once() {
        let g = one_block();
        let f = impactor_flight(
            &g,
            &body(Vec3::new(-3.0, 0.5, 0.5), Vec3::new(-10.0, 0.0, 0.0)),
            0.1,
            600,
        );
        assert!(f.landing.is_none());
        assert_eq!(f.positions_m.len(), 2, "one tick, then it is seen leaving");
        // One going past the block (above it) is followed until it has left the box.
        let f = impactor_flight(
            &g,
            &body(Vec3::new(-3.0, 0.5, 3.0), Vec3::new(10.0, 0.0, 0.0)),
            0.1,
            600,
        );
        assert!(f.landing.is_none());
        assert!(f.positions_m.len() <= 2, "above the box (z > 1.5 m) from the start");
        // The ticks followed never exceed the age limit: 10 s at 0.1 s is 100 ticks.
        // Off the block's corner edge (0.64 m from it, radius 0.5 m) inside its widened box,
        // drifting up: followed until the phase would despawn it, tick 101 (101 · 0.1 > 10).
        let slow = impactor_flight(
            &g,
            &body(Vec3::new(-0.45, -0.45, 0.5), Vec3::new(0.0, 0.0, 0.0001)),
            0.1,
            10_000,
        );
        assert!(slow.landing.is_none());
        assert_eq!(slow.positions_m.len(), 1 + 101);
    }

    #[test]
    fn the_impulse_curve_has_its_three_bands() {
        let s = GridImpactDamageSettingsConfiguration::default();
        assert_eq!(
            impact_response(&s, s.min_cosmetic_deformation_impulse - 1.0),
            ImpactResponse::Ignored
        );
        assert_eq!(
            impact_response(&s, s.min_cosmetic_deformation_impulse),
            ImpactResponse::Cosmetic(0.0)
        );
        assert_eq!(
            impact_response(&s, s.max_cosmetic_deformation_impulse),
            ImpactResponse::Cosmetic(1.0)
        );
        // Between the maximum and the threshold the dent stays full.
        assert_eq!(
            impact_response(
                &s,
                (s.max_cosmetic_deformation_impulse + s.damage_impulse_threshold) * 0.5
            ),
            ImpactResponse::Cosmetic(1.0)
        );
        assert!(matches!(
            impact_response(&s, s.damage_impulse_threshold),
            ImpactResponse::Damage(_)
        ));
        assert_eq!(impact_response(&s, f32::NAN), ImpactResponse::Ignored);
    }
}
