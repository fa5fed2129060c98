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
            if !def.uses_deformation || n == Vec3::ZERO {
                return;
            }
            let max = config.bone_deformation.max_bone_offset_m;
            let amount = t * def.deformation_ratio * s.cosmetic_max * max;
            stats.bones_moved += dent_block(
                bones,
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
/// `radius` of `centre`, and the outward normal there.
fn contact(grid: &BlockGrid, centre: Vec3, radius: f32) -> Option<(Vec3, Vec3)> {
    let lo = ((centre - Vec3::splat(radius)) / CELL_SIZE_M).floor().as_ivec3();
    let hi = ((centre + Vec3::splat(radius)) / CELL_SIZE_M).floor().as_ivec3();
    let mut best: Option<(f32, Vec3)> = None;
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
                if d2 <= radius * radius && best.is_none_or(|(b, _)| d2 < b) {
                    best = Some((d2, closest));
                }
            }
        }
    }
    let (d2, point) = best?;
    let n = if d2 > 0.0 { (centre - point) / d2.sqrt() } else { Vec3::ZERO };
    Some((point, n))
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
        let Some((_, grid, _)) = grids.iter().find(|(id, ..)| **id == body.grid) else {
            continue;
        };
        // Sub-steps of at most half the radius (and half a cell), so the sphere cannot skip
        // through a block.
        let travel = body.velocity_mps * step.0;
        let sub = (body.radius_m.min(CELL_SIZE_M) * 0.5).max(1e-3);
        let n = ((travel.length() / sub).ceil() as u32).clamp(1, 10_000);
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
    for i in impacts.0.drain(..) {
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
