//! Issue 14, point 3: dentlab had no wire encoding, so nobody could say what keeping clients'
//! dents equal would cost. These tests check the two encodings of `dentlab::wire`: a client
//! that applies every bone-state message stays within `MaxBoneOffset / 254` per component of
//! the server's bones at every tick of every shipped scenario (and across a mid-run
//! `Configure` that changes `MaxBoneOffset`); events messages decode to the events given;
//! random bone sets round-trip within the bound; malformed messages are errors, never panics.

use dentlab::scenario::{
    BuiltScenario, build_simulation, find_scenarios, load_scenario, parse_scenario,
};
use dentlab::wire::bones::{dequantise, encode_bones_raw, quantise, sort_bones};
use dentlab::wire::{
    BoneMessage, ClientMirror, GridBones, WireMeasurer, decode_bones, decode_events, encode_bones,
};
use dentlab_components::bones::BoneStorage;
use dentlab_components::config::SimulationConfiguration;
use dentlab_components::events::SimEvent;
use dentlab_components::grid::GridId;
use glam::IVec3;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

mod sandbox_support;

/// The largest error a client may have, per component, under `max` (the quantiser's bound,
/// plus the rounding of one `f64` product).
fn bound(max: f32) -> f64 {
    f64::from(max) / 254.0 * (1.0 + 1e-12)
}

/// Every stored bone of every grid: the client's value is within the bound of the server's;
/// and every bone the client holds is one the server stores.
fn check_client(built: &mut BuiltScenario, client: &ClientMirror, what: &str) {
    let max =
        built.sim.world.resource::<SimulationConfiguration>().bone_deformation.max_bone_offset_m;
    let mut q = built.sim.world.query::<(&GridId, &BoneStorage)>();
    let mut seen = 0usize;
    for (id, bones) in q.iter(&built.sim.world) {
        for (b, v) in bones.iter_stored() {
            let c = client.get(id.0, b);
            if c != [0.0; 3] {
                seen += 1;
            }
            for k in 0..3 {
                let e = (c[k] - f64::from(v[k])).abs();
                assert!(
                    e <= bound(max),
                    "{what}: grid {} bone {b} component {k}: client {} server {} (error {e} > {})",
                    id.0,
                    c[k],
                    v[k],
                    bound(max)
                );
            }
        }
    }
    assert_eq!(seen, client.len(), "{what}: the client holds bones the server does not store");
}

/// Runs `built` for `ticks`, a client applying every bone-state message (decoded from its
/// bytes), checked at every tick; every events message decodes to the tick's timeline
/// events. Returns the measurer.
fn run_with_client(mut built: BuiltScenario, ticks: u64, what: &str) -> (WireMeasurer, Vec<bool>) {
    let mut wire = WireMeasurer::new(&mut built.sim);
    let mut client = ClientMirror::default();
    let timeline = built.timeline.clone();
    let mut fulls = Vec::new();
    let mut next_config = 0;
    for t in 0..ticks {
        built.configure(t, &mut next_config);
        let given: Vec<SimEvent> =
            timeline.iter().filter(|(at, _)| *at == t).map(|(_, e)| e.clone()).collect();
        for e in &given {
            built.sim.push_event(e.clone());
        }
        built.sim.step();
        let tick = t + 1;
        let tw = wire.after_tick(&mut built.sim, tick, &given);
        match &wire.last_events {
            Some(bytes) => {
                let m = decode_events(bytes).unwrap_or_else(|e| panic!("{what} tick {tick}: {e}"));
                assert_eq!(m.tick, t);
                assert_eq!(m.events, given, "{what} tick {tick}: the events decode to those given");
                assert_eq!(bytes.len() as u64, tw.event_bytes);
            }
            None => assert!(given.is_empty(), "{what} tick {tick}: events given but none sent"),
        }
        if let Some(bytes) = &wire.last_bones {
            let m = decode_bones(bytes).unwrap_or_else(|e| panic!("{what} tick {tick}: {e}"));
            assert_eq!(m.tick, tick);
            fulls.push(m.full);
            client.apply(&m).unwrap_or_else(|e| panic!("{what} tick {tick}: {e}"));
        } else {
            fulls.push(false);
        }
        check_client(&mut built, &client, &format!("{what} after tick {tick}"));
    }
    (wire, fulls)
}

#[test]
fn a_client_applying_every_message_stays_within_max_over_254_on_every_shipped_scenario() {
    let files = find_scenarios(&[PathBuf::from("scenarios")]);
    assert!(files.len() >= 10);
    for f in &files {
        let loaded = load_scenario(f).unwrap_or_else(|e| panic!("{e}"));
        let built = build_simulation(&loaded, None).unwrap();
        let (wire, _) = run_with_client(built, loaded.scenario.ticks, &f.display().to_string());
        let s = wire.totals.sum;
        assert!(s.sent_bones <= s.changed_bones, "{}: only changed bones are sent", f.display());
        if s.changed_bones > 0 {
            assert!(s.bone_bytes > 0 && s.se1_bytes > 0, "{}", f.display());
        }
    }
}

fn configure_scenario(changes: &str) -> BuiltScenario {
    let text = format!(
        r#"(
    name: "retune",
    grids: [(blocks: [Fill(kind: "light_armor", size: 1.0, from: (0, 0, 0), count: (6, 6, 3))])],
    events: [
        (tick: 0, event: Explosion(at: (3.0, 3.0, 4.0), kind: "grenade")),
        (tick: 1, event: DestroyByDamage(cell: (9, 9, 9))),
{changes}
        (tick: 6, event: Explosion(at: (1.0, 1.0, 4.0), kind: "grenade")),
    ],
    ticks: 9,
)"#
    );
    let loaded = parse_scenario(Path::new("retune.ron"), &text).unwrap();
    build_simulation(&loaded, None).unwrap()
}

#[test]
fn a_configure_that_changes_max_bone_offset_resends_every_bone_and_the_client_stays_within_the_new_bound()
 {
    let built = configure_scenario(
        "        (tick: 3, event: Configure(config: (bone_deformation: (max_bone_offset_m: 0.05)))),\n\
         \x20       (tick: 5, event: Configure(config: (bone_deformation: (max_bone_offset_m: 2.0)))),",
    );
    let (wire, fulls) = run_with_client(built, 9, "retune");
    // Ticks 4 and 6 (1-based: the ticks the changes applied to) carry full messages, no other.
    let full_ticks: Vec<usize> =
        fulls.iter().enumerate().filter(|(_, f)| **f).map(|(i, _)| i + 1).collect();
    assert_eq!(full_ticks, vec![4, 6]);
    assert_eq!(wire.totals.full_messages, 2);
}

#[test]
fn a_configure_is_sent_in_the_events_message_of_its_tick() {
    let mut built = configure_scenario(
        "        (tick: 3, event: Configure(config: (bone_deformation: (max_bone_offset_m: 0.05)))),",
    );
    let mut wire = WireMeasurer::new(&mut built.sim);
    let mut next = 0;
    for t in 0..5 {
        built.configure(t, &mut next);
        let given: Vec<SimEvent> =
            built.timeline.iter().filter(|(at, _)| *at == t).map(|(_, e)| e.clone()).collect();
        for e in &given {
            built.sim.push_event(e.clone());
        }
        built.sim.step();
        wire.after_tick(&mut built.sim, t + 1, &given);
        let m = wire.last_events.as_ref().map(|b| decode_events(b).unwrap());
        let config = m.and_then(|m| m.config);
        if t == 3 {
            let c = config.expect("the change is sent");
            assert_eq!(c.bone_deformation.max_bone_offset_m, 0.05);
            assert_eq!(&c, built.sim.world.resource::<SimulationConfiguration>());
        } else {
            assert!(config.is_none(), "tick {t}: nothing changed");
        }
    }
}

#[test]
fn the_run_summary_shows_both_encodings_beside_se1_boxes() {
    let loaded = load_scenario(Path::new("scenarios/hole_in_wall.ron")).unwrap();
    let r = dentlab::runner::run_scenario(&loaded, &Default::default()).unwrap();
    let text = dentlab::runner::format_report(&loaded, &r);
    for want in [
        "wire, events only:",
        "wire, bone state:",
        "SE1 dense boxes:",
        "B/tick",
        "B/event",
        "B/changed bone",
    ] {
        assert!(text.contains(want), "{want} missing from\n{text}");
    }
    assert!(r.wire.sum.changed_bones > 0);
    assert_eq!(r.wire.ticks, loaded.scenario.ticks);
}

fn arb_bones() -> impl Strategy<Value = Vec<(IVec3, [f32; 3])>> {
    prop::collection::vec(
        ((-40i32..40, -40i32..40, -40i32..40), prop::array::uniform3(-1.0f32..=1.0)),
        0..300,
    )
    .prop_map(|v| {
        let mut v: Vec<(IVec3, [f32; 3])> =
            v.into_iter().map(|((x, y, z), o)| (IVec3::new(x, y, z), o)).collect();
        v.sort_by_key(|(b, _)| (b.z, b.y, b.x));
        v.dedup_by_key(|(b, _)| *b);
        v
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_bone_sets_decode_within_max_over_254(
        bones in arb_bones(),
        scale in 0.01f32..5.0,
        grid in 0u32..1000,
        tick in 0u64..u64::MAX,
        full in any::<bool>(),
    ) {
        let max = scale;
        let mut q: Vec<(IVec3, [i8; 3])> =
            bones.iter().map(|(b, v)| (*b, v.map(|c| quantise(c * max, max)))).collect();
        sort_bones(&mut q);
        let msg = BoneMessage { tick, full, max_bone_offset_m: Some(max), grids: vec![GridBones { grid, bones: q }] };
        for bytes in [encode_bones(&msg), encode_bones_raw(&msg)] {
            let back = decode_bones(&bytes).unwrap();
            prop_assert_eq!(&back, &msg);
            let mut client = ClientMirror::default();
            client.apply(&back).unwrap();
            for (b, v) in &bones {
                let c = client.get(grid, *b);
                for k in 0..3 {
                    let e = (c[k] - f64::from(v[k] * max)).abs();
                    prop_assert!(e <= bound(max), "{} {} {}", b, k, e);
                }
            }
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic_the_decoders(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = decode_bones(&bytes);
        let _ = decode_events(&bytes);
        let mut b = bytes.clone();
        if !b.is_empty() {
            b[0] = 0xB1;
            let _ = decode_bones(&b);
            b[0] = 0xE1;
            let _ = decode_events(&b);
        }
    }

    #[test]
    fn a_real_message_cut_or_with_one_byte_changed_never_decodes_to_itself_or_panics(
        cut in 0usize..400, at in 0usize..400, byte in any::<u8>(),
    ) {
        let bones: Vec<(IVec3, [i8; 3])> =
            (0..100).map(|i| (IVec3::new(i % 10, i / 10, 1), [(i % 50) as i8, -3, 7])).collect();
        let msg = BoneMessage { tick: 77, full: false, max_bone_offset_m: Some(0.5), grids: vec![GridBones { grid: 2, bones }] };
        for bytes in [encode_bones(&msg), encode_bones_raw(&msg)] {
            // A cut plain body is always an error; a cut range-coded one is an error or
            // decodes to another message (integrity is the transport's: docs/wire.md).
            if cut < bytes.len() {
                prop_assert!(decode_bones(&bytes[..cut]).as_ref() != Ok(&msg));
            }
            let plain = encode_bones_raw(&msg);
            if cut < plain.len() {
                prop_assert!(decode_bones(&plain[..cut]).is_err());
            }
            let mut b = bytes.clone();
            let i = at % b.len();
            b[i] = byte;
            let _ = decode_bones(&b);
        }
    }
}

#[test]
fn dequantised_values_are_multiples_of_max_over_127() {
    assert_eq!(dequantise(127, 1.0), 1.0);
    assert_eq!(dequantise(-127, 0.5), -0.5);
    assert_eq!(dequantise(0, 0.5), 0.0);
    assert_eq!(dequantise(1, 1.0), 1.0 / 127.0);
}

#[test]
fn the_sandbox_cost_panel_shows_both_encodings_beside_se1_boxes() {
    use dentlab::sandbox::session::Session;
    use dentlab::sandbox::ui::{SandboxUi, Tab};
    use egui_kittest::kittest::Queryable;
    let loaded = load_scenario(Path::new("scenarios/hole_in_wall.ron")).unwrap();
    let mut ui = SandboxUi::new(Session::new(loaded, None, None).unwrap(), None);
    for _ in 0..3 {
        ui.session.step();
    }
    let changed: u64 = ui.session.costs.iter().map(|c| c.wire.changed_bones).sum();
    let bytes: u64 = ui.session.costs.iter().map(|c| c.wire.bone_bytes).sum();
    assert!(
        changed > 0 && bytes > 0,
        "the session measures every tick: {changed} bones, {bytes} B"
    );
    ui.tab = Tab::Inspect;
    let mut h = sandbox_support::harness_sized(ui, 1400.0, 2400.0);
    h.run_steps(2);
    for label in ["events only", "bone state", "SE1 dense boxes", "B/tick", "B/event"] {
        assert!(h.query_by_label(label).is_some(), "{label} is shown");
    }
    // The same number may show elsewhere too (a timing figure): any node with it will do.
    assert!(
        h.query_all_by_label(&bytes.to_string()).next().is_some(),
        "the bone-state bytes, {bytes}, are shown"
    );
}
