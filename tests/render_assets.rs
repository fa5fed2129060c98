//! A bad or missing render asset is a clear error that names the file.

use dentlab::render::assets::{ArmourMesh, RenderAssets, default_asset_dir, load_textures};
use std::path::PathBuf;

fn tmp(name: &str, contents: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dentlab-assets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

#[test]
fn a_missing_mesh_names_the_file() {
    let p = PathBuf::from("/nonexistent/meshes/armour_cube.obj");
    let e = ArmourMesh::load(&p).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/meshes/armour_cube.obj"), "{e}");
}

#[test]
fn a_mesh_that_is_not_a_unit_cube_names_the_file_and_the_problem() {
    let p = tmp("wedge.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 1\nvt 0 0\nf 1/1 2/1 3/1\n");
    let e = ArmourMesh::load(&p).unwrap_err().to_string();
    assert!(e.contains("wedge.obj") && e.contains("axis-aligned cube"), "{e}");
    let p = tmp("no_uv.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let e = ArmourMesh::load(&p).unwrap_err().to_string();
    assert!(e.contains("no_uv.obj") && e.contains("texture coordinates"), "{e}");
    let p =
        tmp("half_cube.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nf 1/1 3/1 4/1 2/1\n");
    let e = ArmourMesh::load(&p).unwrap_err().to_string();
    assert!(e.contains("half_cube.obj") && e.contains("12 triangles"), "{e}");
}

#[test]
fn a_missing_or_corrupt_texture_names_the_file() {
    let dir = default_asset_dir().join("textures");
    let e = load_textures(&dir, &["glass_armor".to_string()]).unwrap_err().to_string();
    assert!(e.contains("glass_armor.png"), "{e}");
    let p = tmp("broken_armor.png", b"\x89PNG\r\n\x1a\nnot really");
    let e =
        load_textures(p.parent().unwrap(), &["broken_armor".to_string()]).unwrap_err().to_string();
    assert!(e.contains("broken_armor.png"), "{e}");
}

#[test]
fn the_shipped_assets_load() {
    let names = ["light_armor".to_string(), "heavy_armor".to_string()];
    RenderAssets::load(&default_asset_dir(), &names).unwrap();
}
