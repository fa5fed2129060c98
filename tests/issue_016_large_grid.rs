//! A 100,000-block large-grid ship: scenario validation sizes a scenario's cell occupancy in
//! bytes (`limits::block_occupancy_bytes`, at most `MAX_OCCUPANCY_BYTES` over all grids), so
//! 100,000 blocks of 2.5 m pass and the first block past 512 MiB is refused with its field
//! path; a hull's bytes are its shell's. The ignored test builds such a ship (a solid one and a
//! hull), sets off one explosion on it and prints the time and memory (run with `cargo test
//! --release --test issue_016_large_grid -- --ignored --nocapture`).

use dentlab::scenario::{ScenarioError, build_simulation, parse_scenario};
use dentlab_components::{BlockGrid, BoneStorage, Explosion, Falloff, GridId, SimEvent};
use glam::Vec3;
use std::path::Path;
use std::time::Instant;

fn scenario(blocks: &str) -> String {
    format!("(name: \"large\", grids: [(id: 0, blocks: [{blocks}])], ticks: 1)")
}

fn parse(blocks: &str) -> Result<dentlab::scenario::LoadedScenario, ScenarioError> {
    parse_scenario(Path::new("large.ron"), &scenario(blocks))
}

/// 100 × 40 × 25 = 100,000 blocks of 2.5 m: a solid 250 × 100 × 62.5 m ship.
const SOLID: &str =
    r#"Fill(kind: "light_armor", size: 2.5, from: (0, 0, 0), count: (100, 40, 25))"#;

/// A hull one block thick around 225 × 130 × 60 blocks: 1,755,000 − 223 · 128 · 58 =
/// 1,755,000 − 1,655,552 = 99,448 blocks of 2.5 m.
const HULL: &str =
    r#"Hull(kind: "light_armor", size: 2.5, from: (0, 0, 0), count: (225, 130, 60), thickness: 1)"#;

#[test]
fn a_100000_block_ship_of_2_5_m_blocks_passes_validation() {
    // 100,000 · 1,407 bytes = 140.7 MB, under 512 MiB (536,870,912 bytes).
    assert!(parse(SOLID).is_ok(), "{:?}", parse(SOLID).err());
    // The hull's 99,448 blocks (its box holds 1,755,000, which would need 2.47 GB).
    assert!(parse(HULL).is_ok(), "{:?}", parse(HULL).err());
}

#[test]
fn the_first_block_past_512_mib_of_occupancy_is_refused_with_its_field_path() {
    // 1,407 bytes a 2.5 m block: 381,571 blocks need 536,870,397 bytes, one more
    // 536,871,804, over 536,870,912. A 1000 × 381 floor (381,000 blocks) and a row of 571
    // above it fit; a row of 572 does not.
    let floor = r#"Fill(kind: "light_armor", size: 2.5, from: (0, 0, 0), count: (1000, 381, 1))"#;
    let row = |n: u32| {
        format!(r#"Row(kind: "light_armor", size: 2.5, from: (0, 0, 10), axis: X, count: {n})"#)
    };
    let fits = format!("{floor}, {}", row(571));
    assert!(parse(&fits).is_ok(), "{:?}", parse(&fits).err());
    let Err(ScenarioError::Invalid { issues, .. }) = parse(&format!("{floor}, {}", row(572)))
    else {
        panic!("expected invalid");
    };
    assert_eq!(issues.len(), 1, "{issues:?}");
    assert_eq!(issues[0].path, "grids[0].blocks[1]");
    assert_eq!(
        issues[0].message,
        "the blocks need more than 536870912 bytes (512 MiB) of cell occupancy (1407 bytes a \
         block of 2.5 m)"
    );
}

/// Peak resident memory of this process so far, MiB (`VmHWM`; 0 where there is none).
fn peak_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kib = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok());
    kib.unwrap_or(0.0) / 1024.0
}

#[test]
#[ignore = "builds 100,000 blocks of 2.5 m twice: run in release with --ignored"]
fn a_100000_block_ship_builds_and_takes_an_explosion_tick() {
    for (label, spec, centre) in [
        ("solid 100 x 40 x 25", SOLID, Vec3::new(-2.0, 50.0, 31.0)),
        ("hull 225 x 130 x 60", HULL, Vec3::new(-2.0, 162.0, 75.0)),
    ] {
        let start = Instant::now();
        let loaded = parse(spec).unwrap();
        let mut built = build_simulation(&loaded, None).unwrap();
        let build_s = start.elapsed().as_secs_f64();
        let sim = &mut built.sim;
        let (blocks, grid_bytes, cell_bytes, counted) = {
            let mut q = sim.world.query::<&BlockGrid>();
            let g = q.single(&sim.world).unwrap();
            (g.len(), g.memory_bytes(), g.cell_memory_bytes(), g.occupancy_bytes())
        };
        let bone_bytes = {
            let mut q = sim.world.query::<&BoneStorage>();
            q.single(&sim.world).unwrap().memory_bytes()
        };
        sim.push_event(SimEvent::Explosion(Explosion {
            grid: GridId(0),
            centre_m: centre,
            radius_m: 10.0,
            damage: 5000.0,
            deformation_intensity: 0.5,
            falloff: Falloff::Linear,
        }));
        let start = Instant::now();
        sim.step();
        let tick_s = start.elapsed().as_secs_f64();
        let left = {
            let mut q = sim.world.query::<&BlockGrid>();
            q.single(&sim.world).unwrap().len()
        };
        println!(
            "{label}: {blocks} blocks built in {build_s:.2} s; explosion tick {:.1} ms \
             ({} blocks destroyed); occupancy {:.1} MiB ({:.0} B/block; cells {:.1} MiB, \
             {:.0} B/block; counted {:.1} MiB), bones {:.1} MiB; peak RSS so far {:.0} MiB",
            tick_s * 1e3,
            blocks - left,
            grid_bytes as f64 / 1048576.0,
            grid_bytes as f64 / blocks as f64,
            cell_bytes as f64 / 1048576.0,
            cell_bytes as f64 / blocks as f64,
            counted as f64 / 1048576.0,
            bone_bytes as f64 / 1048576.0,
            peak_mib(),
        );
        assert!(blocks >= 99_000, "{blocks}");
        assert!(blocks > left, "the explosion destroyed blocks");
        assert!(counted <= dentlab_components::limits::MAX_OCCUPANCY_BYTES);
    }
}
