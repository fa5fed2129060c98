//! Property test: random sequences of every event kind keep the invariants of spec §2 and §8 —
//! never NaN, never a bone longer than `MaxBoneOffset`, never an inverted cell — and the same
//! sequence twice gives the same state hash.

mod common;

use common::*;
use dentlab_systems::constraints::find_inverted_pair;
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Op {
    Destroy(IVec3),
    Damage(IVec3, f32),
    Remove(IVec3),
    Grind(IVec3, f32),
    Repair(IVec3, f32),
    Explode(Vec3, f32, f32, f32, u8),
    Impact(Vec3, u8, f32),
    Fire(Vec3, Vec3, bool, f32),
    Throw(Vec3, Vec3, f32, f32, f32),
    Wait,
}

fn cell() -> impl Strategy<Value = IVec3> {
    (0i32..24, 0i32..24, 0i32..12).prop_map(|(x, y, z)| IVec3::new(x, y, z))
}
fn point() -> impl Strategy<Value = Vec3> {
    (-2.0f32..8.0, -2.0f32..8.0, -2.0f32..5.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        cell().prop_map(Op::Destroy),
        (cell(), 0.0f32..500.0).prop_map(|(c, d)| Op::Damage(c, d)),
        cell().prop_map(Op::Remove),
        (cell(), 0.0f32..300.0).prop_map(|(c, d)| Op::Grind(c, d)),
        (cell(), 0.0f32..1.0).prop_map(|(c, f)| Op::Repair(c, f)),
        (point(), 0.5f32..8.0, 0.0f32..3000.0, 0.0f32..1.0, 0u8..5)
            .prop_map(|(p, r, d, s, f)| Op::Explode(p, r, d, s, f)),
        (point(), 0u8..6, 0.0f32..12000.0).prop_map(|(p, n, j)| Op::Impact(p, n, j)),
        (point(), point(), any::<bool>(), 5.0f32..3000.0)
            .prop_map(|(a, b, l, v)| Op::Fire(a, b, l, v)),
        (point(), point(), 1.0f32..2000.0, 0.05f32..1.0, 0.0f32..1.0)
            .prop_map(|(p, v, m, r, e)| Op::Throw(p, v * 10.0, m, r, e)),
        Just(Op::Wait),
    ]
}

fn falloff(i: u8) -> Falloff {
    match i {
        0 => Falloff::Linear,
        1 => Falloff::Smoothstep,
        2 => Falloff::Quadratic,
        3 => Falloff::InverseSquare { min_radius_m: 0.5 },
        _ => Falloff::Curve(vec![(0.0, 1.0), (0.4, 0.7), (1.0, 0.0)]),
    }
}

fn run(ops: &[Op], seed: u64) -> (Simulation, bevy_ecs::entity::Entity) {
    let (mut sim, g) = sim_with_grid(SimulationConfiguration::standard(), seed);
    fill(&mut sim, g, IVec3::ZERO, IVec3::new(6, 6, 2), BlockSize::One);
    fill(&mut sim, g, IVec3::new(0, 0, 8), IVec3::new(12, 12, 1), BlockSize::Half);
    let g0 = GridId(0);
    for op in ops {
        let block = |cell, action| SimEvent::Block(BlockEvent { grid: g0, cell, action });
        let ev = match op.clone() {
            Op::Destroy(c) => Some(block(c, BlockAction::DestroyByDamage)),
            Op::Damage(c, d) => Some(block(c, BlockAction::Damage(d))),
            Op::Remove(c) => Some(block(c, BlockAction::Remove)),
            Op::Grind(c, d) => Some(block(c, BlockAction::Grind(d))),
            Op::Repair(c, f) => Some(block(c, BlockAction::Repair(f))),
            Op::Explode(p, r, d, s, f) => Some(SimEvent::Explosion(Explosion {
                grid: g0,
                centre_m: p,
                radius_m: r,
                damage: d,
                deformation_intensity: s,
                falloff: falloff(f),
            })),
            Op::Impact(p, n, j) => Some(SimEvent::Impact(Impact {
                grid: g0,
                point_m: p,
                normal: [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z]
                    [n as usize],
                impulse: j,
            })),
            Op::Fire(a, b, large, v) => Some(SimEvent::FireProjectile(FireProjectile {
                grid: g0,
                origin_m: a,
                direction: b - a,
                kind: if large { "large_caliber" } else { "small_caliber" }.into(),
                speed_mps: Some(v),
            })),
            Op::Throw(p, v, m, r, e) => Some(SimEvent::ThrowImpactor(ThrowImpactor {
                grid: g0,
                origin_m: p,
                velocity_mps: v,
                mass_kg: m,
                radius_m: r,
                restitution: e,
            })),
            Op::Wait => None,
        };
        if let Some(ev) = ev {
            sim.push_event(ev);
        }
        sim.step();
    }
    for _ in 0..5 {
        sim.step();
    }
    (sim, g)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn random_sequences_of_every_event_kind_keep_the_invariants_and_replay(
        ops in proptest::collection::vec(op(), 1..30),
        seed in any::<u64>(),
    ) {
        let (mut a, g) = run(&ops, seed);
        let cfg = SimulationConfiguration::standard();
        let m = cfg.bone_deformation.max_bone_offset_m;
        for (b, v) in a.bones(g).iter_nonzero() {
            prop_assert!(v.is_finite(), "bone {} is {}", b, v);
            prop_assert!(v.length() <= m * (1.0 + 1e-5), "bone {} too long: {}", b, v.length());
        }
        prop_assert!(find_inverted_pair(a.bones(g), cfg.bone_deformation.min_bone_gap_m).is_none());
        let (mut b, _) = run(&ops, seed);
        prop_assert_eq!(a.state_hash(), b.state_hash());
    }
}
