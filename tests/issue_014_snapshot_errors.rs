//! A snapshot file that is cut short, corrupt, of another version or kind, foreign, or whose
//! contents do not make a valid world must be refused with an error naming the file and what
//! is wrong: never a panic, never a partly loaded world (issue 14).

use dentlab::scenario::{build_simulation, load_scenario};
use dentlab::snapshot::{BlockState, Snapshot, SnapshotError, encode, load_state};
use glam::IVec3;
use std::path::{Path, PathBuf};

/// The missile strike at tick 9: a dented hull, every kind of field filled.
fn dented() -> Snapshot {
    let loaded = load_scenario(Path::new("scenarios/missile_strike.ron")).expect("loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    built.run(9, |_, _| {});
    Snapshot::capture(&mut built.sim)
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("dentlab-snapshot-errors-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Writes `bytes` to a file named `name` and loads it: the error, which must name the file.
fn refused(name: &str, bytes: &[u8]) -> SnapshotError {
    let path = dir().join(name);
    std::fs::write(&path, bytes).expect("write");
    let Err(e) = load_state(&path) else { panic!("{name} loaded") };
    assert_eq!(e.path.as_deref(), Some(path.as_path()), "{e}");
    assert!(e.to_string().contains(name), "the message names the file: {e}");
    e
}

/// Loads a snapshot whose contents are wrong (the file itself is well formed): the error
/// from checking it, and `restore` of it refused too.
fn refused_contents(name: &str, s: &Snapshot) -> SnapshotError {
    let restored = s.restore();
    assert!(restored.is_err(), "{name}: restore builds nothing");
    refused(name, &encode(s))
}

#[test]
fn a_file_cut_short_in_its_header_or_payload_is_refused() {
    let bytes = encode(&dented());
    let e = refused("cut_header.snap", &bytes[..30]);
    assert!(e.at == "header" && e.message.contains("cut short"), "{e}");
    let e = refused("cut_payload.snap", &bytes[..bytes.len() - 10]);
    assert!(e.message.contains("cut short"), "{e}");
    let e = refused("cut_line.snap", b"dentlab-snap");
    assert!(e.message.contains("not a snapshot"), "{e}");
    let e = refused("empty.snap", b"");
    assert!(e.message.contains("not a snapshot"), "{e}");
}

#[test]
fn a_flipped_byte_fails_the_checksum() {
    let mut bytes = encode(&dented());
    let n = bytes.len();
    bytes[n - 100] ^= 0x10;
    let e = refused("corrupt.snap", &bytes);
    assert_eq!(e.at, "header.checksum", "{e}");
    assert!(e.message.contains("corrupt"), "{e}");
    // Bytes added after the payload.
    let mut long = encode(&dented());
    long.extend_from_slice(b"extra");
    let e = refused("trailing.snap", &long);
    assert!(e.message.contains("5 bytes after the payload"), "{e}");
}

#[test]
fn a_newer_or_unknown_version_says_which_versions_are_read() {
    let bytes = encode(&dented());
    let body = &bytes["dentlab-snapshot 1\n".len()..];
    let newer = [b"dentlab-snapshot 3\n".as_slice(), body].concat();
    let e = refused("newer.snap", &newer);
    assert!(e.message.contains("newer dentlab") && e.message.contains("versions 1 and 2"), "{e}");
    let zero = [b"dentlab-snapshot 0\n".as_slice(), body].concat();
    let e = refused("zero.snap", &zero);
    assert!(e.message.contains("version 0"), "{e}");
    // A state-hash version this build does not compute.
    let mut hv = bytes.clone();
    hv["dentlab-snapshot 1\n".len()] = 9;
    let e = refused("hash_version.snap", &hv);
    assert!(e.at == "header.hash_version" && e.message.contains("version 9"), "{e}");
}

#[test]
fn another_kind_of_dentlab_file_or_a_foreign_file_is_not_a_snapshot() {
    let e = refused("a.replay", b"dentlab-replay 2\nhash-version 2\n");
    assert!(e.message.contains("not a snapshot"), "{e}");
    let e = refused("picture.png", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR");
    assert!(e.message.contains("not a snapshot"), "{e}");
    let e = refused("text.ron", b"(name: \"x\", grids: [], ticks: 1)\n");
    assert!(e.message.contains("not a snapshot"), "{e}");
    let Err(e) = load_state(&dir()) else { panic!("a directory loaded") };
    assert!(e.message.contains("directory"), "{e}");
    let Err(e) = load_state(&dir().join("missing.snap")) else { panic!("loaded") };
    assert!(e.to_string().contains("missing.snap"), "{e}");
}

#[test]
fn a_payload_declared_larger_than_the_limit_is_refused_before_decompressing() {
    let mut bytes = encode(&dented());
    let at = "dentlab-snapshot 1\n".len() + 5;
    bytes[at..at + 8].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
    // Re-seal the checksum so that the length itself is what is refused.
    reseal(&mut bytes);
    let e = refused("bomb.snap", &bytes);
    assert!(e.at == "header.raw_length" && e.message.contains("over the limit"), "{e}");
}

/// Recomputes the checksum of a hand-edited file.
fn reseal(bytes: &mut [u8]) {
    let h0 = "dentlab-snapshot 1\n".len();
    let mut h = xxhash_rust::xxh3::Xxh3::new();
    h.update(&bytes[h0..h0 + 21]);
    h.update(&bytes[h0 + 29..]);
    let d = h.digest().to_le_bytes();
    bytes[h0 + 21..h0 + 29].copy_from_slice(&d);
}

#[test]
fn overlapping_blocks_are_refused_and_build_nothing() {
    let mut s = dented();
    let g = &mut s.grids[0];
    // A 1 m block one cell off the first one's corner: they share cells.
    let first = g.blocks[0];
    g.blocks.insert(1, BlockState { min: first.min + IVec3::new(1, 0, 0), ..first });
    g.blocks.sort_by_key(|b| (b.min.z, b.min.y, b.min.x));
    // Found when the world is built (placing is the overlap check): nothing is returned.
    let Err(e) = s.restore() else { panic!("overlapping blocks restored") };
    assert!(e.at.starts_with("grids[0].blocks[") && e.message.contains("overlap"), "{e}");
}

#[test]
fn a_block_of_an_unknown_type_is_refused() {
    let mut s = dented();
    s.grids[0].blocks[3].kind = dentlab_components::BlockKindId(200);
    let e = refused_contents("unknown_kind.snap", &s);
    assert!(e.at == "grids[0].blocks[3].kind" && e.message.contains("block type 200"), "{e}");
}

#[test]
fn bone_chunks_outside_the_grid_s_storage_are_refused() {
    let mut s = dented();
    // A chunk's data for a chunk the grid does not store (a file names chunks by their
    // position in the stored list, so this is an in-memory snapshot's mistake).
    s.grids[0].chunks[0].coord = IVec3::new(100_000, 0, 0);
    let Err(e) = s.restore() else { panic!("restored") };
    assert!(e.message.contains("not a stored chunk"), "{e}");
    let mut s = dented();
    s.grids[0].stored_chunks.push(IVec3::new(100_000, 0, 0));
    let e = refused_contents("outside_box.snap", &s);
    assert!(e.message.contains("outside the chunk box"), "{e}");
}

#[test]
fn an_offset_that_is_not_finite_or_past_max_bone_offset_is_refused() {
    let mut s = dented();
    s.grids[0].chunks[0].offsets[7] = f32::NAN;
    let e = refused_contents("nan_bone.snap", &s);
    assert!(e.at == "grids[0].chunks[0].offsets" && e.message.contains("not finite"), "{e}");
    let mut s = dented();
    s.grids[0].chunks[0].offsets[7] = 5.0;
    let e = refused_contents("long_bone.snap", &s);
    assert!(e.message.contains("MaxBoneOffset"), "{e}");
}

#[test]
fn an_invalid_configuration_is_refused_as_a_scenario_s_would_be() {
    let mut s = dented();
    s.config.bone_deformation.max_bone_offset_m = 0.0;
    let e = refused_contents("bad_config.snap", &s);
    assert_eq!(e.at, "config.bone_deformation.max_bone_offset_m", "{e}");
}

#[test]
fn bodies_with_impossible_values_are_refused() {
    let loaded = load_scenario(Path::new("scenarios/missile_strike.ron")).expect("loads");
    let mut built = build_simulation(&loaded, None).expect("builds");
    built.run(4, |_, _| {});
    let mut s = Snapshot::capture(&mut built.sim);
    assert_eq!(s.projectiles.len(), 1, "the missile is in flight at tick 4");
    s.projectiles[0].position_m.x = f32::INFINITY;
    let e = refused_contents("inf_missile.snap", &s);
    assert_eq!(e.at, "projectiles[0].position_m", "{e}");
    let mut s = Snapshot::capture(&mut built.sim);
    s.projectiles[0].id = s.spawn_counter + 1;
    let e = refused_contents("future_missile.snap", &s);
    assert_eq!(e.at, "projectiles[0].id", "{e}");
}

#[test]
fn the_command_line_exits_2_naming_the_file() {
    let bin = env!("CARGO_BIN_EXE_dentlab");
    let mut bytes = encode(&dented());
    let n = bytes.len();
    bytes[n - 1] ^= 1;
    let path = dir().join("cli_corrupt.snap");
    std::fs::write(&path, &bytes).expect("write");
    let out = std::process::Command::new(bin).arg("run").arg(&path).output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cli_corrupt.snap") && err.contains("checksum"), "{err}");
}

#[test]
fn thousands_of_mutated_files_and_payloads_are_refused_or_restored_never_a_panic() {
    use rand_core::Rng;
    let s = dented();
    let file = encode(&s);
    let payload = dentlab::snapshot::encode_payload(&s);
    let mut rng = rand_pcg::Pcg32::new(0x5eed, 14);
    let (mut restored, mut refused) = (0u32, 0u32);
    for i in 0..3000 {
        let mut b = if i % 2 == 0 { file.clone() } else { payload.clone() };
        // A few bytes flipped, set to extremes, or the tail cut off.
        for _ in 0..1 + rng.next_u32() % 4 {
            let at = rng.next_u32() as usize % b.len();
            b[at] = match rng.next_u32() % 3 {
                0 => b[at] ^ (1 << (rng.next_u32() % 8)),
                1 => 0xff,
                _ => 0,
            };
        }
        if rng.next_u32().is_multiple_of(4) {
            b.truncate(rng.next_u32() as usize % b.len());
        }
        let decoded = if i % 2 == 0 {
            dentlab::snapshot::decode(&b)
        } else {
            dentlab::snapshot::decode_payload(&b)
        };
        match decoded.map(|d| d.restore()) {
            Ok(Ok(mut sim)) => {
                sim.step();
                restored += 1;
            }
            _ => refused += 1,
        }
    }
    // The checksum refuses every mutated file; a mutated payload restores when the change
    // is to a value that stays valid (an integrity, a bone's offset).
    assert!(refused >= 1500 && restored > 0, "{restored} restored, {refused} refused");
}
