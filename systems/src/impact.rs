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
        // Sub-steps of at most half the radius (and half a cell), so the sphere cannot skip
        // through a block.
        let travel = body.velocity_mps * step.0;
        let sub = (body.radius_m.min(CELL_SIZE_M) * 0.5).max(1e-3);
        let n = ((travel.length() / sub).ceil() as u32).clamp(1, MAX_IMPACTOR_SUBSTEPS);
        let mut despawn = false;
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
            impacts.0.push(Impact { grid: body.grid, point_m: point, normal, impulse });
            stats.contacts += 1;
            let bounce = normal * ((1.0 + body.restitution) * vn);
            body.velocity_mps -= bounce;
            body.position_m = point + normal * body.radius_m;
            if body.restitution == 0.0 {
                despawn = true;
            }
            break;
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
