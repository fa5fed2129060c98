//! Issue 13, point 3 ("tests that do not trust the code"), for triggers 2–4, repair and the
//! no-inversion guard. What broke: the trigger tests checked ratios and signs (a dent twice
//! as deep for twice the coefficient, integrity growing with distance) or took their numbers
//! from the configuration they ran under, so a wrong falloff, a factor dropped from
//! `k · (1 − r) · f · M` or a band edge off by one would have passed them.
//!
//! Here every expected number is worked out by hand from `shared/spec/deformation.md` (and,
//! for the guard, the rule in docs/rules.md) and written into the tables, with the arithmetic
//! beside it. Inputs are chosen so the arithmetic is exact in `f32` (distances and factors
//! that are sums of powers of two) and compared exactly; where it cannot be (a 1/3, the
//! inverse-square falloff, a √2), the tolerance in ulp is stated in the row.

use bevy_ecs::entity::Entity;
use dentlab_systems::impact::ImpactStats;
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// The distance in ulps between two finite `f32` of the same sign (or zero).
fn ulps(a: f32, b: f32) -> u32 {
    if a == b {
        return 0;
    }
    assert!(a.is_finite() && b.is_finite() && (a > 0.0) == (b > 0.0), "{a} vs {b}");
    a.abs().to_bits().abs_diff(b.abs().to_bits())
}

/// The standard configuration with the random pass off, `MaxBoneOffset` = `max_m`, and for
/// each `(name, size, integrity)` a copy of light armour at `size` under that name with that
/// integrity, added at the end of `blocks` (a copy, so a test sets only the fields it means
/// to and the rest keep light armour's values).
fn config_with(max_m: f32, kinds: &[(&str, BlockSize, f32)]) -> SimulationConfiguration {
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    cfg.bone_deformation.max_bone_offset_m = max_m;
    for &(name, size, integrity) in kinds {
        let i = cfg.block_kind("light_armor", size).unwrap().0 as usize;
        let mut def = cfg.blocks[i].clone();
        def.name = name.into();
        def.integrity = integrity;
        cfg.blocks.push(def);
    }
    cfg
}

fn new_sim(cfg: SimulationConfiguration) -> (Simulation, Entity) {
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    (sim, g)
}

/// The integrity of the block covering `cell`, or `None` if there is none.
fn integrity(sim: &Simulation, g: Entity, cell: IVec3) -> Option<f32> {
    let (e, _) = sim.grid(g).block_at(cell)?;
    Some(sim.world.get::<Integrity>(e).unwrap().0)
}

fn assert_guard_idle(sim: &Simulation, what: &str) {
    let guard = sim.world.resource::<ConstraintStats>().gaps;
    assert_eq!((guard.pairs_fixed, guard.pairs_zeroed), (0, 0), "{what}: guard idle");
}

// ---------------------------------------------------------------------------------------
// Trigger 2: explosions (spec §5).
// ---------------------------------------------------------------------------------------

/// One falloff's worked example: `f(x)` at the bones' `x = d/R` and at the blocks' centres.
struct Blast {
    falloff: Falloff,
    /// Push `S · f(d/R) · M` (metres) of the bones at d = 1, 2, 3 m.
    push: [f32; 3],
    /// Ulp allowed on each push.
    push_ulps: [u32; 3],
    /// Integrity left, `1000 − 512 · f(x)`, of the blocks whose centres are 1.25 m and
    /// 3.75 m away.
    hp: [f32; 2],
    /// Ulp allowed on each.
    hp_ulps: u32,
}

/// The explosion examples. Centre at bone (0, 0, 0), R = 4 m, damage 512, S = 0.5, M = 0.5 m
/// (so S · M = 0.25 m). Bones on the axes at d = 1, 2, 3 m have x = d/R = 0.25, 0.5, 0.75;
/// the 2.5 m blocks of the row have centres at ±1.25 m (x = 0.3125) and ±3.75 m
/// (x = 0.9375). A bone at d = 3 m is pushed by `3 · (p / 3)`, which may round: 1 ulp.
fn blasts() -> [Blast; 5] {
    [
        // Linear, f = 1 − x: bones 0.75, 0.5, 0.25 → pushes 0.1875, 0.125, 0.0625;
        // blocks 0.6875, 0.0625 → damage 352, 32 → integrity 648, 968.
        Blast {
            falloff: Falloff::Linear,
            push: [0.1875, 0.125, 0.0625],
            push_ulps: [0, 0, 1],
            hp: [648.0, 968.0],
            hp_ulps: 0,
        },
        // Smoothstep, f = 1 − x²(3 − 2x): x = 0.25: 1 − 0.0625 · 2.5 = 0.84375; 0.5:
        // 1 − 0.25 · 2 = 0.5; 0.75: 1 − 0.5625 · 1.5 = 0.15625 → pushes 0.2109375, 0.125,
        // 0.0390625. Blocks: x = 0.3125: 1 − 0.09765625 · 2.375 = 0.76806640625 → damage
        // 393.25; x = 0.9375: 1 − 0.87890625 · 1.125 = 0.01123046875 → 5.75. Integrity
        // 606.75, 994.25.
        Blast {
            falloff: Falloff::Smoothstep,
            push: [0.210_937_5, 0.125, 0.039_062_5],
            push_ulps: [0, 0, 1],
            hp: [606.75, 994.25],
            hp_ulps: 0,
        },
        // Quadratic, f = 1 − x²: 0.9375, 0.75, 0.4375 → pushes 0.234375, 0.1875, 0.109375.
        // Blocks: 1 − 0.09765625 = 0.90234375 → 462; 1 − 0.87890625 = 0.12109375 → 62.
        // Integrity 538, 938.
        Blast {
            falloff: Falloff::Quadratic,
            push: [0.234_375, 0.1875, 0.109_375],
            push_ulps: [0, 0, 1],
            hp: [538.0, 938.0],
            hp_ulps: 0,
        },
        // Inverse square with a 1 m core: r0 = 1/4; f = 1 for x ≤ r0, else
        // ((r0/x)² − r0²)/(1 − r0²) (components/src/falloff.rs's definition: (r0/x)²
        // rescaled to 1 at the core and 0 at R). x = 0.25 = r0: 1 → push 0.25 (exact).
        // x = 0.5: (0.25 − 0.0625)/0.9375 = 0.2 → 0.05 (0.2 rounds: 1 ulp). x = 0.75:
        // (1/9 − 1/16)/(15/16) = 7/135 → 7/540 = 0.012962963 (several roundings: 4 ulp).
        // Blocks: x = 0.3125: (0.64 − 0.0625)/0.9375 = 0.616 → damage 315.392, integrity
        // 684.608; x = 0.9375: (16/225 − 1/16)/(15/16) = 496/54000 → damage 4.7028148,
        // integrity 995.2971852 (4 ulp).
        Blast {
            falloff: Falloff::InverseSquare { min_radius_m: 1.0 },
            push: [0.25, 0.05, 0.012_962_963],
            push_ulps: [0, 1, 4],
            hp: [684.608, 995.297_2],
            hp_ulps: 4,
        },
        // A drawn curve through (0, 1), (0.5, 0.75), (1, 0): x = 0.25: 1 − 0.25 · 0.5 =
        // 0.875; x = 0.5: 0.75 (a point); x = 0.75: 0.75 − 0.75 · 0.5 = 0.375 → pushes
        // 0.21875, 0.1875, 0.09375. Blocks: x = 0.3125: 1 − 0.25 · 0.625 = 0.84375 → 432;
        // x = 0.9375: 0.75 − 0.75 · 0.875 = 0.09375 → 48. Integrity 568, 952.
        Blast {
            falloff: Falloff::Curve(vec![(0.0, 1.0), (0.5, 0.75), (1.0, 0.0)]),
            push: [0.218_75, 0.1875, 0.093_75],
            push_ulps: [0, 0, 1],
            hp: [568.0, 952.0],
            hp_ulps: 0,
        },
    ]
}

/// A row of five 2.5 m blocks of integrity 1000 along x, at cells x = −20, −10, 0, 10, 20,
/// y = z = −5 (so the row's axis is the line y = z = 0 m), and an explosion at the origin.
/// Block x = 0 owns bones x 0 ..= 3, y and z −2 ..= 2 (spec §1); x = 10 owns x 2 ..= 5.
fn row_explosion(falloff: Falloff, damage: f32) -> (Simulation, Entity) {
    let (mut sim, g) = new_sim(config_with(0.5, &[("probe", BlockSize::TwoAndHalf, 1000.0)]));
    for x in [-20, -10, 0, 10, 20] {
        sim.place(g, "probe", BlockSize::TwoAndHalf, IVec3::new(x, -5, -5)).unwrap();
    }
    sim.push_event(Explosion {
        grid: GridId(0),
        centre_m: Vec3::ZERO,
        radius_m: 4.0,
        damage,
        deformation_intensity: 0.5,
        falloff,
    });
    sim.step();
    (sim, g)
}

#[test]
fn explosion_damage_and_push_follow_each_falloff_at_hand_computed_distances() {
    for blast in blasts() {
        let what = format!("{:?}", blast.falloff);
        let (sim, g) = row_explosion(blast.falloff.clone(), 512.0);
        assert_guard_idle(&sim, &what);
        // Damage: the blocks at ±1.25 m and ±3.75 m; the one at 6.25 m is beyond R.
        for (cells, want, label) in
            [([0, -10], blast.hp[0], "1.25 m"), ([10, -20], blast.hp[1], "3.75 m")]
        {
            for x in cells {
                let hp = integrity(&sim, g, IVec3::new(x, 0, 0)).expect("survives");
                assert!(
                    ulps(hp, want) <= blast.hp_ulps,
                    "{what}: block {x} at {label}: {hp}, want {want}"
                );
            }
        }
        assert_eq!(integrity(&sim, g, IVec3::new(20, 0, 0)), Some(1000.0), "{what}: beyond R");
        // Push: away from the centre, along each axis.
        let bones = sim.bones(g);
        for (d, (want, tol)) in
            [1, 2, 3].into_iter().zip(blast.push.into_iter().zip(blast.push_ulps))
        {
            // The row's bones reach y and z = ±2 only: d = 3 is checked along x.
            let dirs: &[IVec3] = if d < 3 {
                &[IVec3::X, IVec3::NEG_X, IVec3::Y, IVec3::NEG_Z]
            } else {
                &[IVec3::X, IVec3::NEG_X]
            };
            for &dir in dirs {
                let b = dir * d;
                let v = bones.get(b);
                let along = v.dot(dir.as_vec3());
                assert!(ulps(along, want) <= tol, "{what}: bone {b}: {v}, want {want} along {dir}");
                assert_eq!(
                    v - dir.as_vec3() * along,
                    Vec3::ZERO,
                    "{what}: bone {b} moves radially"
                );
            }
        }
        // The centre has no direction: its bone stays. At d = R = 4 m, f = 0.
        assert_eq!(bones.get(IVec3::ZERO), Vec3::ZERO, "{what}: the bone at the centre");
        for b in [IVec3::new(4, 0, 0), IVec3::new(-4, 0, 0)] {
            assert_eq!(bones.get(b), Vec3::ZERO, "{what}: bone {b} at or beyond R");
        }
        for (b, v) in bones.iter_stored() {
            if b.as_vec3().length() >= 4.0 {
                assert_eq!(v, Vec3::ZERO, "{what}: bone {b} is not within R");
            }
        }
    }
}

#[test]
fn an_explosion_pushes_only_bones_of_blocks_it_leaves_standing() {
    // Linear, damage 2048: the blocks at ±1.25 m take 2048 · 0.6875 = 1408 ≥ 1000 and are
    // destroyed; those at ±3.75 m take 2048 · 0.0625 = 128 → 872. Bones still owned: block
    // x = 10 owns x 2 ..= 5, block x = −20 owns −5 ..= −2. So on the x axis bones −3 and 3
    // move 0.25 · 0.25 = 0.0625 (1 ulp, as above), −2 and 2 move 0.25 · 0.5 = 0.125, and
    // −1, 0, 1 (owned only by the destroyed blocks) stay.
    let (sim, g) = row_explosion(Falloff::Linear, 2048.0);
    assert_eq!(integrity(&sim, g, IVec3::new(0, 0, 0)), None);
    assert_eq!(integrity(&sim, g, IVec3::new(-10, 0, 0)), None);
    assert_eq!(integrity(&sim, g, IVec3::new(10, 0, 0)), Some(872.0));
    assert_eq!(integrity(&sim, g, IVec3::new(-20, 0, 0)), Some(872.0));
    assert_eq!(integrity(&sim, g, IVec3::new(20, 0, 0)), Some(1000.0));
    let bones = sim.bones(g);
    for (x, want, tol) in [
        (-3, -0.0625, 1),
        (-2, -0.125, 0),
        (-1, 0.0, 0),
        (0, 0.0, 0),
        (1, 0.0, 0),
        (2, 0.125, 0),
        (3, 0.0625, 1),
    ] {
        let v = bones.get(IVec3::new(x, 0, 0));
        assert!(
            ulps(v.x, want) <= tol && v.y == 0.0 && v.z == 0.0,
            "bone x = {x}: {v}, want {want}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Trigger 3: projectiles (spec §6).
// ---------------------------------------------------------------------------------------

/// One dent: `k`, the armour's `r`, `M`, and the hand-computed `k · (1 − r) · M`.
struct Dent {
    k: f32,
    r: f32,
    max_m: f32,
    /// `k · (1 − r) · M`: the push at d = 0 (f = 1).
    amount: f32,
}

#[rustfmt::skip]
const DENTS: [Dent; 3] = [
    Dent { k: 0.5, r: 0.25, max_m: 0.5, amount: 0.1875 },   // 0.5 · 0.75 · 0.5
    Dent { k: 0.25, r: 0.5, max_m: 1.0, amount: 0.125 },    // 0.25 · 0.5 · 1
    Dent { k: 1.0, r: 0.75, max_m: 0.25, amount: 0.0625 },  // 1 · 0.25 · 0.25
];

/// A 2.5 m block at cells (0, −5, −5) (x 0 ..= 2.5 m, y and z ±1.25 m; bones x 0 ..= 3, y and
/// z −2 ..= 2) of resistance `r`, hit by one round of coefficient `k`, damage 1, soft radius
/// 2 m, linear falloff, flying +x from (−2, 0, 0) m at 32 m/s with a 0.125 s step: the step
/// is 4 m, the round enters the block's cell x = 0 at t = 0.5, so the hit point is the
/// origin exactly.
fn dent_run(k: f32, r: f32, max_m: f32, rigid: bool) -> (Simulation, Entity) {
    let mut cfg = config_with(max_m, &[("probe", BlockSize::TwoAndHalf, 1000.0)]);
    let probe = cfg.blocks.last_mut().unwrap();
    probe.deformation_resistance = r;
    probe.uses_deformation = !rigid;
    let mut round = cfg.projectiles.definitions[0].clone();
    round.name = "probe_round".into();
    round.damage = 1.0;
    round.speed_mps = 32.0;
    round.deformation_coefficient = k;
    round.soft_radius_m = 2.0;
    round.falloff = Falloff::Linear;
    round.max_range_m = 100.0;
    cfg.projectiles.definitions.push(round);
    let (mut sim, g) = new_sim(cfg);
    sim.world.insert_resource(FixedStep(0.125));
    sim.place(g, "probe", BlockSize::TwoAndHalf, IVec3::new(0, -5, -5)).unwrap();
    sim.push_event(FireProjectile {
        grid: GridId(0),
        origin_m: Vec3::new(-2.0, 0.0, 0.0),
        direction: Vec3::X,
        kind: "probe_round".into(),
        speed_mps: None,
    });
    sim.step();
    let hits = &sim.world.resource::<ProjectileHits>().0;
    assert_eq!(hits.len(), 1, "one hit");
    assert_eq!(hits[0].point_m, Vec3::ZERO, "the worked example's hit point");
    assert_eq!(integrity(&sim, g, IVec3::ZERO), Some(999.0), "damage 1");
    (sim, g)
}

#[test]
fn a_projectile_dent_is_k_times_one_minus_r_times_f_times_m_along_the_flight() {
    // Spec §6.2: bones of the hit block within 2 m of the hit point move by
    // v̂ · k · (1 − r) · f(d/2) · M, v̂ = +x. d = 0: f = 1, the full amount; d = 1: f = 0.5,
    // half; d = √2: f = 1 − √2/2 = 0.292893219 (4 ulp: √2 rounds); d = 2: f = 0. Bones
    // with x < 0 are not the block's and stay, however near.
    for c in &DENTS {
        let what = format!("k {} r {} M {}", c.k, c.r, c.max_m);
        let (sim, g) = dent_run(c.k, c.r, c.max_m, false);
        assert_guard_idle(&sim, &what);
        let half = c.amount * 0.5;
        let diagonal = c.amount * 0.292_893_22;
        let bones = sim.bones(g);
        for (b, want, tol) in [
            ([0, 0, 0], c.amount, 0),
            ([1, 0, 0], half, 0),
            ([0, 1, 0], half, 0),
            ([0, -1, 0], half, 0),
            ([0, 0, 1], half, 0),
            ([0, 0, -1], half, 0),
            ([1, 1, 0], diagonal, 4),
            ([1, 0, -1], diagonal, 4),
            ([2, 0, 0], 0.0, 0),
            ([0, 2, 0], 0.0, 0),
            ([0, 0, -2], 0.0, 0),
            ([-1, 0, 0], 0.0, 0),
        ] {
            let b = IVec3::from_array(b);
            let v = bones.get(b);
            assert!(
                ulps(v.x, want) <= tol && v.y == 0.0 && v.z == 0.0,
                "{what}: bone {b}: {v}, want ({want}, 0, 0)"
            );
        }
    }
}

#[test]
fn full_resistance_and_a_rigid_block_take_no_projectile_dent() {
    // r = 1: k · (1 − 1) · f · M = 0. uses_deformation = false: no dent at all.
    for (r, rigid) in [(1.0, false), (0.25, true)] {
        let (sim, g) = dent_run(0.5, r, 0.5, rigid);
        assert_eq!(sim.bones(g).iter_nonzero().count(), 0, "r {r}, rigid {rigid}");
    }
}

/// Fires a round of `damage` along +x through a row of 1 m plates of integrity 100, 200,
/// 400, 100, 100, 100 (cells x = 0, 4, …, 20) and runs until it is gone. Returns the
/// integrity left per plate (`None`: destroyed) and the damage the round carried into each
/// block it hit, in order.
fn penetrate(damage: f32) -> (Vec<Option<f32>>, Vec<f32>) {
    let plates = [("plate_100", 100.0), ("plate_200", 200.0), ("plate_400", 400.0)];
    let kinds: Vec<(&str, BlockSize, f32)> =
        plates.iter().map(|&(n, hp)| (n, BlockSize::One, hp)).collect();
    let mut cfg = config_with(1.0, &kinds);
    cfg.projectiles.definitions[0].damage = damage;
    let (mut sim, g) = new_sim(cfg);
    for (i, kind) in ["plate_100", "plate_200", "plate_400", "plate_100", "plate_100", "plate_100"]
        .into_iter()
        .enumerate()
    {
        sim.place(g, kind, BlockSize::One, IVec3::new(4 * i as i32, 0, 0)).unwrap();
    }
    let name =
        sim.world.resource::<SimulationConfiguration>().projectiles.definitions[0].name.clone();
    sim.push_event(FireProjectile {
        grid: GridId(0),
        origin_m: Vec3::new(-1.0, 0.375, 0.375),
        direction: Vec3::X,
        kind: name,
        speed_mps: None,
    });
    let mut carried = Vec::new();
    for _ in 0..1000 {
        sim.step();
        carried.extend(sim.world.resource::<ProjectileHits>().0.iter().map(|h| h.damage));
        if sim.world.query::<&Projectile>().iter(&sim.world).count() == 0 {
            break;
        }
    }
    let hp = (0..6).map(|i| integrity(&sim, g, IVec3::new(4 * i, 0, 0))).collect();
    (hp, carried)
}

#[test]
fn penetration_depth_through_plates_of_known_integrity() {
    // Spec §6.1: the hit block takes the damage; if that destroys it the round goes on with
    // what was left over, else it stops. Damage exactly equal to the integrity destroys and
    // stops (nothing is left over). Plates: 100, 200, 400, 100, 100, 100.
    const H: [f32; 6] = [100.0, 200.0, 400.0, 100.0, 100.0, 100.0];
    let cases: [(f32, usize, Option<f32>, &[f32]); 6] = [
        // 50 < 100: the first plate keeps 50, the round stops.
        (50.0, 0, Some(50.0), &[50.0]),
        // 100 = 100: destroyed, 0 left over: stops; the second plate is untouched.
        (100.0, 1, Some(200.0), &[100.0]),
        // 350 − 100 = 250, − 200 = 50: the third plate keeps 400 − 50 = 350.
        (350.0, 2, Some(350.0), &[350.0, 250.0, 50.0]),
        // 700 − 100 − 200 = 400 = the third plate: destroyed, stops; the fourth untouched.
        (700.0, 3, Some(100.0), &[700.0, 600.0, 400.0]),
        // 950 − 100 − 200 − 400 − 100 − 100 = 50: the sixth plate keeps 50.
        (950.0, 5, Some(50.0), &[950.0, 850.0, 650.0, 250.0, 150.0, 50.0]),
        // 1000: all six destroyed, exactly.
        (1000.0, 6, None, &[1000.0, 900.0, 700.0, 300.0, 200.0, 100.0]),
    ];
    for (damage, destroyed, next, carried) in cases {
        let (hp, got_carried) = penetrate(damage);
        let mut want: Vec<Option<f32>> = vec![None; destroyed];
        if let Some(n) = next {
            want.push(Some(n));
        }
        want.extend(H[want.len()..].iter().map(|&h| Some(h)));
        assert_eq!(hp, want, "damage {damage}");
        assert_eq!(got_carried, carried, "damage {damage}: carried into each block");
    }
}

// ---------------------------------------------------------------------------------------
// Trigger 4: light impacts (spec §7).
// ---------------------------------------------------------------------------------------

#[test]
fn impact_bands_give_exact_dents_at_jmin_between_jmax_and_the_damage_threshold() {
    // Jmin = 1000, Jmax = 3000, Jdmg = 5000 N·s, 0.0625 damage per N·s, cosmetic radius
    // 2 m, cosmetic_max 0.5, linear falloff, deformation_ratio 0.5, M = 0.5 m: a full dent
    // is t · 0.5 · 0.5 · 0.5 = t · 0.125 m at d = 0 and half that at d = 1 m, against the
    // normal (+z): into the block. t = clamp((J − 1000)/2000, 0, 1).
    // The block: 2.5 m at cells (−5, −5, −10), integrity 1000, its top face at z = 0; the
    // impact at the origin. Its bones: x and y −2 ..= 2, z −3 ..= 0.
    #[rustfmt::skip]
    let cases: [(f32, &str, f32, Option<f32>); 9] = [
        // (J, band, dent at d = 0 (along −z), integrity after)
        (999.0, "ignored", 0.0, Some(1000.0)),     // J < Jmin: nothing
        (1000.0, "cosmetic", 0.0, Some(1000.0)),   // t = 0: a dent of 0
        (1500.0, "cosmetic", 0.031_25, Some(1000.0)), // t = 0.25
        (2000.0, "cosmetic", 0.0625, Some(1000.0)),   // t = 0.5
        (3000.0, "cosmetic", 0.125, Some(1000.0)),    // t = 1 at Jmax
        (4000.0, "cosmetic", 0.125, Some(1000.0)),    // between Jmax and Jdmg: t clamps at 1
        (4999.5, "cosmetic", 0.125, Some(1000.0)),    // just below the threshold
        (5000.0, "damaging", 0.0, Some(687.5)),       // J = Jdmg: 5000 · 0.0625 = 312.5 damage
        (16000.0, "damaging", 0.0, None),             // 16000 · 0.0625 = 1000: destroyed
    ];
    for (j, band, dent, hp) in cases {
        let mut cfg = config_with(0.5, &[("probe", BlockSize::TwoAndHalf, 1000.0)]);
        cfg.blocks.last_mut().unwrap().deformation_ratio = 0.5;
        let s = &mut cfg.grid_impact_damage_settings;
        s.min_cosmetic_deformation_impulse = 1000.0;
        s.max_cosmetic_deformation_impulse = 3000.0;
        s.damage_impulse_threshold = 5000.0;
        s.damage_per_impulse = 0.0625;
        s.cosmetic_radius_m = 2.0;
        s.cosmetic_max = 0.5;
        s.falloff = Falloff::Linear;
        let (mut sim, g) = new_sim(cfg);
        sim.place(g, "probe", BlockSize::TwoAndHalf, IVec3::new(-5, -5, -10)).unwrap();
        sim.push_event(Impact {
            grid: GridId(0),
            point_m: Vec3::ZERO,
            normal: Vec3::Z,
            impulse: j,
        });
        sim.step();
        let st = *sim.world.resource::<ImpactStats>();
        let got_band = match (st.ignored, st.cosmetic, st.damaging) {
            (1, 0, 0) => "ignored",
            (0, 1, 0) => "cosmetic",
            (0, 0, 1) => "damaging",
            other => panic!("J {j}: {other:?}"),
        };
        assert_eq!(got_band, band, "J {j}");
        assert_eq!(integrity(&sim, g, IVec3::new(0, 0, -1)), hp, "J {j}: never damaged below Jdmg");
        let bones = sim.bones(g);
        for (b, want) in [
            ([0, 0, 0], dent),
            ([0, 0, -1], dent * 0.5),
            ([1, 0, 0], dent * 0.5),
            ([0, -1, 0], dent * 0.5),
            ([0, 0, -2], 0.0),
            ([2, 0, 0], 0.0),
        ] {
            let b = IVec3::from_array(b);
            assert_eq!(bones.get(b), Vec3::new(0.0, 0.0, -want), "J {j}: bone {b}");
        }
        if hp.is_none() {
            assert_eq!(
                bones.iter_nonzero().count(),
                0,
                "J {j}: a lone block's destruction moves nothing (random pass off)"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Repair and the no-inversion guard.
// ---------------------------------------------------------------------------------------

#[test]
fn repair_leaves_exactly_one_minus_f_of_every_offset_of_the_blocks_box() {
    // BlockAction::Repair(f): every bone of the block's widened box (spec §1), shared ones
    // too, becomes (1 − f) · offset; no other bone changes. Block B: 1 m at cells (−4, 2, 0),
    // box x −1 ..= 0, y floor(2/4) = 0 ..= ceil(6/4) = 2, z 0 ..= 1. Its neighbour at
    // (0, 2, 0) shares the bones x = 0 and owns x = 1 alone. Every stored bone starts at
    // ((x + 8), −(y + 8), (z + 8)) / 256 m (at most 0.06 m: the guard stays idle); times
    // 0.75, 0 or 1 that is exact.
    for (f, keep) in [(0.25, 0.75), (1.0, 0.0), (0.0, 1.0), (0.5, 0.5)] {
        let (mut sim, g) = new_sim(config_with(1.0, &[]));
        sim.place(g, "light_armor", BlockSize::One, IVec3::new(-4, 2, 0)).unwrap();
        sim.place(g, "light_armor", BlockSize::One, IVec3::new(0, 2, 0)).unwrap();
        let start =
            |b: IVec3| Vec3::new((b.x + 8) as f32, -(b.y + 8) as f32, (b.z + 8) as f32) / 256.0;
        let stored: Vec<IVec3> = sim.bones(g).iter_stored().map(|(b, _)| b).collect();
        let mut bones = sim.world.get_mut::<BoneStorage>(g).unwrap();
        for &b in &stored {
            bones.set(b, start(b)).unwrap();
        }
        sim.push_event(BlockEvent {
            grid: GridId(0),
            cell: IVec3::new(-3, 3, 1),
            action: BlockAction::Repair(f),
        });
        sim.step();
        assert_guard_idle(&sim, "repair");
        let (lo, hi) = (IVec3::new(-1, 0, 0), IVec3::new(0, 2, 1));
        let mut in_box = 0;
        for (b, v) in sim.bones(g).iter_stored() {
            if b.cmpge(lo).all() && b.cmple(hi).all() {
                assert_eq!(v, start(b) * keep, "f {f}: bone {b} of the box");
                in_box += 1;
            } else {
                assert_eq!(v, start(b), "f {f}: bone {b} outside the box");
            }
        }
        assert_eq!(in_box, 2 * 3 * 2, "f {f}");
    }
}

#[test]
fn the_guard_opens_an_inverted_pair_to_the_gap_moving_only_components_into_it() {
    // docs/rules.md: a pair adjacent along axis a with deformed gap 1 m + o_hi − o_lo below
    // min_bone_gap_m (0.1) is opened to the gap plus a slack of 1e-5 m by moving only the
    // components pointing into the gap (the lower bone's positive, the upper bone's
    // negative) toward zero, in proportion to their size. Other components stay.
    //
    // Pair 1, inverted: lower (0,0,0) at (0.75, 0.25, 0), upper (1,0,0) at (−0.5, 0, −0.125).
    // Gap 1 − 0.5 − 0.75 = −0.25. Available: 0.75 and 0.5 (of 1.25). Excess 0.1 + 1e-5 + 0.25
    // = 0.35001: the lower gives 0.35001 · 0.6 = 0.210006 → 0.539994, the upper
    // 0.35001 · 0.4 = 0.140004 → −0.359996. New gap 1 − 0.359996 − 0.539994 = 0.10001.
    //
    // Pair 2, too close with the lower bone pointing away: lower (0,0,0) at (−0.0625, 0, 0),
    // upper (1,0,0) at (−0.96875, 0, 0). Gap 1 − 0.96875 + 0.0625 = 0.09375. Only the upper
    // points into the gap: excess 0.1 + 1e-5 − 0.09375 = 0.00626 → −0.96249; the lower
    // stays −0.0625.
    //
    // The results carry the roundings of 0.1, 1e-5 and the proportions: 4 ulp.
    #[rustfmt::skip]
    let cases = [
        ([0.75, 0.25, 0.0], [-0.5, 0.0, -0.125], [0.539_994, 0.25, 0.0], [-0.359_996, 0.0, -0.125]),
        ([-0.0625, 0.0, 0.0], [-0.968_75, 0.0, 0.0], [-0.0625, 0.0, 0.0], [-0.962_49, 0.0, 0.0]),
    ];
    for (lo0, hi0, lo1, hi1) in cases {
        let (mut sim, g) = new_sim(config_with(1.0, &[]));
        let (a, b) = (IVec3::ZERO, IVec3::X);
        let mut bones = sim.world.get_mut::<BoneStorage>(g).unwrap();
        bones.set(a, Vec3::from_array(lo0)).unwrap();
        bones.set(b, Vec3::from_array(hi0)).unwrap();
        sim.step();
        let guard = sim.world.resource::<ConstraintStats>().gaps;
        assert_eq!((guard.pairs_fixed, guard.pairs_zeroed), (1, 0), "{lo0:?} {hi0:?}: one fix");
        let (va, vb) = (sim.bones(g).get(a), sim.bones(g).get(b));
        for (got, want) in [(va, lo1), (vb, hi1)] {
            for i in 0..3 {
                assert!(ulps(got[i], want[i]) <= 4, "{lo0:?} {hi0:?}: got {got}, want {want:?}");
            }
        }
        assert!(1.0 + vb.x - va.x >= 0.1, "the gap is restored: {}", 1.0 + vb.x - va.x);
    }
}
