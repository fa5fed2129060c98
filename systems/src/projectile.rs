//! Trigger 3: projectiles (spec §6). Each tick a projectile flies one fixed step; the cells
//! on that segment are traversed exactly, in order; the first block hit takes the damage. If
//! that destroys it the projectile penetrates with what was left over; otherwise it stops.
//! Every hit dents the hit block's bones along the flight direction.
//!
//! A round with a warhead stops at its first hit, destroyed block or not (after its own
//! kinetic dent and damage, as any round), and queues its explosion at the hit point; a fuse
//! sets it off in flight (after a distance, or at the end of its range) if nothing was hit
//! first. The explosion runs in the same tick's explosion phase, after every projectile.

use crate::damage::{DamageOutcome, apply_damage, damage_outcome};
use crate::explosion::MAX_EXPLOSIONS_PER_TICK;
use crate::traverse::for_each_cell_within;
use bevy_ecs::prelude::*;
use dentlab_components::prelude::*;
use glam::{IVec3, Vec3};

/// Distance from the grid origin beyond which projectiles and impactors are out of bounds.
pub const WORLD_LIMIT_M: f32 = 10_000.0;

/// The most projectiles in flight at once, over all grids. A fire that would exceed it is
/// dropped (counted in `EventStats::dropped`), so the projectile phase's work per tick is
/// bounded by this cap times a walk bounded by the grid.
pub const MAX_PROJECTILES_IN_FLIGHT: usize = 65_536;

/// Counters of this tick's projectiles.
#[derive(Resource, Default, Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProjectileStats {
    /// Projectiles that flew this tick.
    pub in_flight: u64,
    /// Blocks hit.
    pub hits: u64,
    /// Blocks destroyed by hits.
    pub blocks_destroyed: u64,
    /// Bones dented.
    pub bones_moved: u64,
    /// Projectiles despawned (stopped, out of range or out of bounds).
    pub despawned: u64,
    /// Of those, projectiles despawned before flying because their position or velocity was
    /// not a finite number, or they started beyond [`WORLD_LIMIT_M`].
    pub invalid: u64,
    /// Warheads detonated, on a hit or at their fuse.
    pub detonations: u64,
    /// Of those, detonations whose explosion was dropped because this tick's explosion queue
    /// already held [`MAX_EXPLOSIONS_PER_TICK`].
    pub dropped: u64,
}

/// One hit, as the projectile phase logs it.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectileHit {
    /// Spawn number of the projectile.
    pub projectile: u64,
    /// The grid.
    pub grid: GridId,
    /// Minimum cell of the block hit.
    pub block_min: IVec3,
    /// Where the projectile entered the block's cell, grid metres.
    pub point_m: Vec3,
    /// Outward normal of the face it entered through (zero if it started inside the cell).
    pub normal: Vec3,
    /// Damage it carried into the block.
    pub damage: f32,
    /// Whether the hit destroyed the block (a plain round then goes on with what was left).
    pub destroyed: bool,
    /// Whether the round's warhead detonated at this hit (it then stops, destroyed or not).
    pub detonated: bool,
}

/// This tick's hits, in projectile order.
#[derive(Resource, Default, Debug, Clone)]
pub struct ProjectileHits(pub Vec<ProjectileHit>);

/// The dent of one hit: bones of `block` within `soft_radius_m` of `point_m` move by
/// `v̂ · k · (1 − r) · f(d / soft_radius) · MaxBoneOffset`, each scaled by its multiplier in
/// `grid` (spec §2), then are clamped.
#[allow(clippy::too_many_arguments)]
pub fn projectile_dent(
    bones: &mut BoneStorage,
    grid: &BlockGrid,
    block: &Block,
    point_m: Vec3,
    direction: Vec3,
    amount_m: f32,
    soft_radius_m: f32,
    falloff: &Falloff,
    max_len: f32,
) -> u32 {
    dent_block(
        bones,
        grid,
        block,
        point_m,
        direction * amount_m,
        soft_radius_m,
        falloff,
        max_len,
        Trigger::Projectile,
    )
}

/// Moves the bones of `block` within `radius_m` of `point_m` by `push · f(d / radius) · μ`
/// (`μ` the bone's multiplier in `grid`, spec §2), clamping each to `max_len`; shared by
/// projectiles and impacts. The push asked, before the clamp, is what is attributed.
#[allow(clippy::too_many_arguments)]
pub fn dent_block(
    bones: &mut BoneStorage,
    grid: &BlockGrid,
    block: &Block,
    point_m: Vec3,
    push: Vec3,
    radius_m: f32,
    falloff: &Falloff,
    max_len: f32,
    trigger: Trigger,
) -> u32 {
    if radius_m.is_nan() || radius_m <= 0.0 || push == Vec3::ZERO {
        return 0;
    }
    let (lo, hi) = bone_range_of_block(block);
    let near_lo = ((point_m - Vec3::splat(radius_m)) / BONE_SPACING_M).ceil().as_ivec3();
    let near_hi = ((point_m + Vec3::splat(radius_m)) / BONE_SPACING_M).floor().as_ivec3();
    let (lo, hi) = (lo.max(near_lo), hi.min(near_hi));
    let max2 = max_len * max_len;
    let mut moved = 0;
    bones.update_box(lo, hi, trigger, |b, v| {
        let d = (bone_rest_position_m(b) - point_m).length();
        let f = falloff.eval(d / radius_m, radius_m) * grid.bone_multiplier(b);
        if d >= radius_m || f <= 0.0 {
            return 0.0;
        }
        let asked = push * f;
        let mut nv = *v + asked;
        let l2 = nv.length_squared();
        if l2 > max2 {
            nv *= max_len / l2.sqrt();
        }
        *v = nv;
        moved += 1;
        asked.length()
    });
    moved
}

/// Whether a round goes on after a hit that did `outcome` (spec §6): only a plain round (no
/// warhead) that destroyed the block and has damage left over penetrates; any other stops.
pub fn round_goes_on(outcome: DamageOutcome, has_warhead: bool) -> bool {
    outcome.destroyed && outcome.left_over > 0.0 && !has_warhead
}

/// One block a round would hit on its way, as [`round_path`] finds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathHit {
    /// The block.
    pub block: Block,
    /// Where the round enters the block's cell, grid metres.
    pub point_m: Vec3,
    /// Damage it carries into the block.
    pub damage: f32,
    /// Whether the hit destroys the block.
    pub destroyed: bool,
}

/// Where a round would go: the blocks it would hit, in order, and where it would stop.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RoundPath {
    /// The blocks hit, in order.
    pub hits: Vec<PathHit>,
    /// Where the round stops: at its last hit, else at the end of the segment walked (its
    /// range or its fuse point).
    pub stop_m: Vec3,
    /// Whether it stops at a hit (else it flies on past the segment, or its fuse or range
    /// ends it there).
    pub stopped_at_hit: bool,
}

/// A pure query: the blocks of `grid` a round fired from `from` would hit flying straight to
/// `to` carrying `damage`, by the projectile phase's own rules — the cells walked exactly, in
/// order ([`for_each_cell_within`]), a block of integrity `integrity(entity)` taking the
/// damage ([`damage_outcome`]), a destroyed block gone for the rest of the walk, the round
/// going on while [`round_goes_on`]. Nothing is changed. The dents are left out (they move
/// bones, never what the round hits). The walk is bounded by the grid's blocks, whatever the
/// segment's length; the hits by the blocks it crosses.
pub fn round_path(
    grid: &BlockGrid,
    integrity: impl Fn(Entity) -> Option<f32>,
    from: Vec3,
    to: Vec3,
    damage: f32,
    has_warhead: bool,
) -> RoundPath {
    let mut path = RoundPath { hits: Vec::new(), stop_m: to, stopped_at_hit: false };
    let Some(bounds) = grid.cell_bounds() else {
        return path;
    };
    let mut damage = damage;
    for_each_cell_within(from, to, bounds, |c| {
        let Some((entity, block)) = grid.block_at(c.cell) else {
            return true;
        };
        // Destroyed on this walk: gone, as the phase takes it out of the grid. A block is a
        // box, so the walk meets its cells in one run: only the last hit can come again.
        if path.hits.last().is_some_and(|h| h.destroyed && h.block.min == block.min) {
            return true;
        }
        let Some(hp) = integrity(entity) else {
            return true;
        };
        if hp <= 0.0 {
            return true;
        }
        let point = from + (to - from) * c.t;
        let (outcome, _) = damage_outcome(hp, damage);
        path.hits.push(PathHit { block, point_m: point, damage, destroyed: outcome.destroyed });
        if outcome.destroyed {
            damage = outcome.left_over;
            if round_goes_on(outcome, has_warhead) {
                return true;
            }
        }
        path.stop_m = point;
        path.stopped_at_hit = true;
        false
    });
    path
}

/// The projectile phase: every projectile in spawn order flies one step.
pub fn projectile_system(
    step: Res<FixedStep>,
    config: Res<SimulationConfiguration>,
    mut queue: ResMut<DestructionQueue>,
    mut stats: ResMut<ProjectileStats>,
    mut hits: ResMut<ProjectileHits>,
    mut explosions: ResMut<ExplosionQueue>,
    mut projectiles: Query<(Entity, &mut Projectile)>,
    mut grids: Query<(&GridId, &mut BlockGrid, &mut BoneStorage)>,
    mut integrity: Query<&mut Integrity>,
    mut commands: Commands,
) {
    *stats = ProjectileStats::default();
    hits.0.clear();
    let mut order: Vec<(u64, Entity)> = projectiles.iter().map(|(e, p)| (p.id, e)).collect();
    order.sort_unstable();
    let max = config.bone_deformation.max_bone_offset_m;
    for (_, entity) in order {
        let Ok((_, mut p)) = projectiles.get_mut(entity) else {
            continue;
        };
        stats.in_flight += 1;
        let from = p.position_m;
        let to = from + p.velocity_mps * step.0;
        if !(from.is_finite() && to.is_finite()) || from.length() > WORLD_LIMIT_M {
            // Nothing sound to walk: gone, deterministically, before it touches anything.
            stats.invalid += 1;
            stats.despawned += 1;
            commands.entity(entity).despawn();
            continue;
        }
        let dir = p.velocity_mps.normalize_or_zero();
        // A fuse that sets the warhead off within this step: the walk ends at the fuse point.
        let step_len = (to - from).length();
        let fuse_t = p.warhead.as_ref().and_then(|w| {
            let at = match w.fuse {
                Fuse::Impact => return None,
                Fuse::Distance(m) if m <= p.max_range_m => m,
                Fuse::Distance(_) => return None, // the round vanishes at its range first
                Fuse::EndOfRange => p.max_range_m,
            };
            (p.travelled_m + step_len >= at).then(|| {
                if step_len > 0.0 { ((at - p.travelled_m) / step_len).clamp(0.0, 1.0) } else { 0.0 }
            })
        });
        let walk_to = fuse_t.map_or(to, |t| from + (to - from) * t);
        let mut stopped = false;
        let mut detonate_at = None;
        if let Some((_, mut grid, mut bones)) = grids.iter_mut().find(|(id, ..)| **id == p.grid)
            && let Some(bounds) = grid.cell_bounds()
        {
            let mut damage = p.damage;
            // Only the part of the segment that can meet a block is walked.
            for_each_cell_within(from, walk_to, bounds, |c| {
                let Some((block_entity, block)) = grid.block_at(c.cell) else {
                    return true;
                };
                let Ok(mut hp) = integrity.get_mut(block_entity) else {
                    return true;
                };
                if hp.0 <= 0.0 {
                    return true;
                }
                stats.hits += 1;
                let point = from + (walk_to - from) * c.t;
                // A rigid block's bones have multiplier 0 (spec §2): the dent moves none.
                let r = config.block(block.kind).deformation_resistance;
                let amount = p.deformation_coefficient * (1.0 - r) * max;
                stats.bones_moved += projectile_dent(
                    &mut bones,
                    &grid,
                    &block,
                    point,
                    dir,
                    amount,
                    p.soft_radius_m,
                    &p.falloff,
                    max,
                ) as u64;
                let outcome =
                    apply_damage(&mut grid, block_entity, &block, &mut hp, damage, &mut queue);
                hits.0.push(ProjectileHit {
                    projectile: p.id,
                    grid: p.grid,
                    block_min: block.min,
                    point_m: point,
                    normal: c.normal,
                    damage,
                    destroyed: outcome.destroyed,
                    detonated: p.warhead.is_some(),
                });
                if outcome.destroyed {
                    stats.blocks_destroyed += 1;
                    damage = outcome.left_over;
                    if round_goes_on(outcome, p.warhead.is_some()) {
                        return true; // penetrates
                    }
                }
                // A warhead round stops at its first hit, destroyed block or not, and
                // detonates there.
                if p.warhead.is_some() {
                    detonate_at = Some(point);
                }
                stopped = true;
                false
            });
            p.damage = damage;
        }
        if !stopped && fuse_t.is_some() {
            detonate_at = Some(walk_to); // nothing hit before the fuse point
        }
        if let (Some(at), Some(w)) = (detonate_at, &p.warhead) {
            stats.detonations += 1;
            if explosions.0.len() >= MAX_EXPLOSIONS_PER_TICK {
                stats.dropped += 1;
            } else {
                explosions.0.push(w.explosion(p.grid, at));
            }
            stopped = true;
        }
        p.position_m = to;
        p.travelled_m += (to - from).length();
        if stopped || p.travelled_m >= p.max_range_m || to.length() > WORLD_LIMIT_M {
            stats.despawned += 1;
            commands.entity(entity).despawn();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of 1-cell blocks at `cells`, entity `i` holding block `i`.
    fn grid_of(cells: &[IVec3]) -> (BlockGrid, Vec<Entity>) {
        let mut g = BlockGrid::new();
        let mut es = Vec::new();
        for (i, c) in cells.iter().enumerate() {
            let e = Entity::from_raw_u32(i as u32 + 1).expect("entity");
            g.insert(e, Block { min: *c, size: BlockSize::Quarter, kind: BlockKindId(0) })
                .expect("free");
            es.push(e);
        }
        (g, es)
    }

    #[test]
    fn a_round_destroys_blocks_while_damage_is_left_and_stops_in_the_first_it_cannot() {
        // Three blocks in a row along +x at cells x = 2, 3, 4 (x = 0.5 .. 1.25 m), each 100
        // integrity; the round carries 250: 250 → 150 → 50 left, the third keeps 50.
        let cells = [IVec3::new(2, 0, 0), IVec3::new(3, 0, 0), IVec3::new(4, 0, 0)];
        let (g, _) = grid_of(&cells);
        let from = Vec3::new(0.0, 0.125, 0.125);
        let to = Vec3::new(10.0, 0.125, 0.125);
        let p = round_path(&g, |_| Some(100.0), from, to, 250.0, false);
        let got: Vec<(IVec3, f32, bool)> =
            p.hits.iter().map(|h| (h.block.min, h.damage, h.destroyed)).collect();
        assert_eq!(
            got,
            vec![(cells[0], 250.0, true), (cells[1], 150.0, true), (cells[2], 50.0, false)]
        );
        // It enters the cells' faces at x = 0.5, 0.75 and 1.0 m, and stops at the last.
        let xs: Vec<f32> = p.hits.iter().map(|h| h.point_m.x).collect();
        assert_eq!(xs, vec![0.5, 0.75, 1.0]);
        assert!(p.stopped_at_hit);
        assert_eq!(p.stop_m, Vec3::new(1.0, 0.125, 0.125));
    }

    #[test]
    fn a_warhead_round_stops_at_its_first_hit_and_an_exact_kill_stops_too() {
        let cells = [IVec3::new(2, 0, 0), IVec3::new(3, 0, 0)];
        let (g, _) = grid_of(&cells);
        let (from, to) = (Vec3::new(0.0, 0.125, 0.125), Vec3::new(10.0, 0.125, 0.125));
        let w = round_path(&g, |_| Some(100.0), from, to, 1000.0, true);
        assert_eq!(w.hits.len(), 1);
        assert!(w.hits[0].destroyed);
        assert_eq!(w.stop_m.x, 0.5);
        // Exactly the integrity: destroyed, nothing left over, no penetration.
        let exact = round_path(&g, |_| Some(100.0), from, to, 100.0, false);
        assert_eq!(exact.hits.len(), 1);
        assert!(exact.hits[0].destroyed && exact.stopped_at_hit);
    }

    #[test]
    fn a_round_that_misses_flies_to_the_end_of_its_segment_past_destroyed_blocks() {
        let cells = [IVec3::new(2, 0, 0)];
        let (g, es) = grid_of(&cells);
        let (from, to) = (Vec3::new(0.0, 0.125, 0.125), Vec3::new(3.0, 0.125, 0.125));
        // A block already at zero integrity is passed through.
        let e = es[0];
        let p = round_path(&g, |x| Some(if x == e { 0.0 } else { 100.0 }), from, to, 10.0, false);
        assert!(p.hits.is_empty() && !p.stopped_at_hit);
        assert_eq!(p.stop_m, to);
        // A segment above the block misses it.
        let above = round_path(
            &g,
            |_| Some(100.0),
            Vec3::new(0.0, 0.125, 1.0),
            Vec3::new(3.0, 0.125, 1.0),
            10.0,
            false,
        );
        assert!(above.hits.is_empty());
    }
}
