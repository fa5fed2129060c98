//! Bad block models and model maps (issue 17, point 5): a missing, empty, over-long or non-OBJ
//! file, a model with no triangles (none in the file, or all of zero area), NaN and infinite
//! vertices, a face naming a vertex that does not exist, normals on some corners only, a
//! bounding box of zero size, a placed model reaching outside the block's box, a
//! million-triangle model (past the documented limit, refused while counting), a missing
//! material library, an unknown material (or one used above its library), a colour of two
//! components, a missing texture; and
//! maps with a syntax error, an unknown field, a size that is not one of the four, a repeated
//! (type, size), a bad transform, too many entries, an over-long file, a bad model inside.
//! Each is an error (never a panic) whose message names the file, says what was expected, and
//! gives the line (and column, in a map) where there is one.

use dentlab::render::AssetError;
use dentlab::render::model::{
    BlockModel, MAX_MAP_ENTRIES, MAX_MAP_FILE_BYTES, MAX_MODEL_FILE_BYTES, MAX_MODEL_TRIANGLES,
    ModelSet, ModelTransform, Up, load_model,
};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/models").join(name)
}

fn temp_dir(what: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dentlab-i17-{what}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The message of the error loading `path`; it must name `names` (a file).
fn model_error(path: &Path, up: Up, transform: Option<ModelTransform>, names: &Path) -> String {
    match load_model(path, up, transform) {
        Err(e) => {
            let m = e.to_string();
            let named = match &e {
                AssetError::Load { path, .. } | AssetError::Invalid { path, .. } => path,
            };
            assert_eq!(named, names, "{m}");
            assert!(m.starts_with(&names.display().to_string()), "{m}");
            m
        }
        Ok(BlockModel { triangles, .. }) => {
            panic!("{}: loaded {} triangles", path.display(), triangles.len())
        }
    }
}

fn bad(name: &str) -> String {
    let p = fixture("bad").join(name);
    model_error(&p, Up::Z, None, &p)
}

fn says(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "{message:?} does not say {p:?}");
    }
}

#[test]
fn a_missing_file_is_named_as_not_found() {
    let m = bad("does_not_exist.obj");
    says(&m, &["does_not_exist.obj", "file not found", "expected an OBJ model"]);
}

#[test]
fn an_empty_file_is_refused() {
    says(&bad("empty.obj"), &["empty.obj", "empty file", "expected an OBJ model"]);
}

#[test]
fn binary_bytes_are_not_an_obj_file() {
    // PNG bytes: not text at byte 0 (0x89).
    says(
        &bad("png.obj"),
        &["png.obj", "not an OBJ file", "byte 0 is not text", "`v` and `f` lines"],
    );
}

#[test]
fn text_without_vertices_is_not_an_obj_file() {
    says(&bad("text.obj"), &["text.obj", "not an OBJ file", "no `v` (vertex) lines"]);
}

#[test]
fn a_file_over_the_size_limit_is_refused_by_its_length_unread() {
    let dir = temp_dir("long");
    let path = dir.join("huge.obj");
    // Sparse: no disk is used, and reading it would find only zero bytes.
    std::fs::File::create(&path).unwrap().set_len(MAX_MODEL_FILE_BYTES + 1).unwrap();
    let m = model_error(&path, Up::Z, None, &path);
    // 64 MiB = 67108864 bytes.
    says(&m, &["67108865 bytes", "more than the 67108864 bytes (64 MiB) an OBJ model may have"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vertices_without_faces_are_no_triangles() {
    says(&bad("no_faces.obj"), &["no_faces.obj", "no triangles", "three or more corners"]);
}

#[test]
fn faces_of_zero_area_only_are_no_triangles() {
    says(&bad("zero_area.obj"), &["zero_area.obj", "no triangles: all 1 have zero area"]);
}

#[test]
fn a_nan_vertex_names_its_line() {
    says(
        &bad("nan.obj"),
        &[
            "nan.obj",
            "line 3: vertex coordinate `nan` is not a finite number",
            "expected `v x y z`",
        ],
    );
}

#[test]
fn an_infinite_vertex_names_its_line() {
    // 1e39 is past f32's largest, about 3.4e38.
    says(
        &bad("infinite.obj"),
        &["infinite.obj", "line 3: vertex coordinate `1e39` is not a finite number"],
    );
}

#[test]
fn a_face_naming_a_missing_vertex_names_its_line() {
    says(
        &bad("bad_index.obj"),
        &[
            "bad_index.obj",
            "line 5: face corner `9` refers to vertex 9, but 3 are defined above it",
        ],
    );
}

#[test]
fn normals_on_some_corners_of_an_object_only_are_refused() {
    says(
        &bad("mixed_normals.obj"),
        &["mixed_normals.obj", "some face corners have normals", "expected all or none"],
    );
}

#[test]
fn a_model_of_zero_size_is_refused() {
    says(
        &bad("zero_size.obj"),
        &["zero_size.obj", "bounding box has zero size", "every vertex at [1, 1, 1]"],
    );
}

#[test]
fn a_placed_model_reaching_outside_the_block_is_refused() {
    let p = fixture("cube_cm_y_up.obj");
    // ±125 × 0.01 = ±1.25, + 0.5: −0.75 to 1.75 on every axis.
    let t = ModelTransform { scale: 0.01, translate: [0.5; 3] };
    let m = model_error(&p, Up::Y, Some(t), &p);
    says(&m, &["reaches outside the block's box", "x -0.75 to 1.75", "expected within 0 to 1"]);
}

#[test]
fn a_transform_scale_that_is_not_positive_is_refused() {
    let p = fixture("cube_cm_y_up.obj");
    let t = ModelTransform { scale: -1.0, translate: [0.0; 3] };
    says(&model_error(&p, Up::Z, Some(t), &p), &["transform scale -1 is not a positive number"]);
}

#[test]
fn a_million_triangle_model_is_refused_while_counting() {
    let dir = temp_dir("million");
    let path = dir.join("million.obj");
    // Four vertices, then 2,000 polygons of 502 corners (the four reused): 500 triangles
    // each, 1,000,000 in all — about 2 MB of text.
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n");
    let polygon = format!("f{}\n", " 1 2 3 4".repeat(125) + " 1 2");
    for _ in 0..2_000 {
        text.push_str(&polygon);
    }
    std::fs::write(&path, text).unwrap();
    let m = model_error(&path, Up::Z, None, &path);
    // 65,536 / 500 = 131.07: the 132nd polygon, on line 4 + 132 = 136, passes the limit.
    assert_eq!(MAX_MODEL_TRIANGLES, 65_536);
    says(&m, &["more than 65536 triangles (the most a model may have", "passed on line 136"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_material_library_is_named() {
    let obj = fixture("bad/missing_mtl.obj");
    let mtl = fixture("bad/nowhere.mtl");
    let m = model_error(&obj, Up::Z, None, &mtl);
    says(&m, &["material library not found", "named by `mtllib` on line 2 of", "missing_mtl.obj"]);
}

#[test]
fn a_material_the_library_does_not_define_is_refused() {
    says(
        &bad("unknown_material.obj"),
        &[
            "unknown_material.obj",
            "line 6: `usemtl blue` names no material of",
            "red.mtl",
            "expected a `newmtl blue`",
        ],
    );
}

#[test]
fn a_material_used_above_its_library_is_refused() {
    says(
        &bad("material_above_library.obj"),
        &[
            "line 5: `usemtl red` names no material of no material library (no `mtllib` line above it)",
        ],
    );
}

#[test]
fn a_colour_of_two_components_is_refused_with_its_line() {
    let obj = fixture("bad/short_kd.obj");
    let mtl = fixture("bad/short_kd.mtl");
    let m = model_error(&obj, Up::Z, None, &mtl);
    says(
        &m,
        &[
            "line 2: `Kd 0.5 0.5`",
            "expected `Kd` and three numbers r g b from 0 to 1",
            "short_kd.obj",
        ],
    );
}

#[test]
fn a_missing_texture_is_named_with_its_material_and_model() {
    let obj = fixture("bad/missing_texture.obj");
    let png = fixture("bad/gone.png");
    let m = model_error(&obj, Up::Z, None, &png);
    says(
        &m,
        &[
            "texture not found",
            "map_Kd of material \"panel\"",
            "missing_texture.mtl",
            "missing_texture.obj",
        ],
    );
}

/// The message of the error loading the map `path`; it must name `names`.
fn map_error(path: &Path, names: &Path) -> String {
    match ModelSet::load(path) {
        Err(e) => {
            let m = e.to_string();
            assert!(m.starts_with(&names.display().to_string()), "{m}");
            m
        }
        Ok(set) => panic!("{}: loaded {} entries", path.display(), set.entries.len()),
    }
}

fn bad_map(name: &str) -> String {
    let p = fixture("maps").join(name);
    map_error(&p, &p)
}

#[test]
fn a_map_syntax_error_names_its_line_and_column() {
    says(&bad_map("syntax.ron"), &["syntax.ron: line 4, column 5:", "expected `(models: [(kind:"]);
}

#[test]
fn an_unknown_map_field_names_its_entry_line_and_column() {
    says(
        &bad_map("unknown_field.ron"),
        &["unknown_field.ron: line 3, column", "models[0]", "colour"],
    );
}

#[test]
fn a_size_that_is_not_one_of_the_four_names_its_entry() {
    says(
        &bad_map("bad_size.ron"),
        &[
            "bad_size.ron: line 4, column",
            "models[1]",
            "block size 0.75 m is not one of 0.25, 0.5, 1, 2.5",
        ],
    );
}

#[test]
fn a_repeated_type_and_size_names_both_entries() {
    says(
        &bad_map("duplicate.ron"),
        &[
            "duplicate.ron: line 5, column 9: models[2]: repeats models[0] (line 3, column 9)",
            "\"light_armor\" at 1 m",
            "one entry per type and size",
        ],
    );
}

#[test]
fn a_bad_transform_in_a_map_names_its_entry() {
    says(
        &bad_map("bad_transform.ron"),
        &[
            "bad_transform.ron: line 3, column 9: models[0].transform: transform scale 0 is not a positive number",
        ],
    );
}

#[test]
fn a_bad_model_in_a_map_is_the_models_own_error_naming_the_entry() {
    let map = fixture("maps/bad_model.ron");
    let obj = fixture("maps/../bad/empty.obj");
    let m = map_error(&map, &obj);
    says(&m, &["empty file", "the model of models[1] in", "bad_model.ron"]);
}

#[test]
fn a_map_of_too_many_entries_is_refused() {
    let dir = temp_dir("entries");
    let path = dir.join("many.ron");
    let obj = fixture("cube_cm_y_up.obj");
    let entry = format!("(kind: \"k\", obj: {:?}),\n", obj.display().to_string());
    std::fs::write(&path, format!("(models: [\n{}])\n", entry.repeat(MAX_MAP_ENTRIES + 1)))
        .unwrap();
    // 256 + 1 = 257.
    says(&map_error(&path, &path), &["257 entries, more than the 256 a model map may have"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_map_over_the_size_limit_is_refused_by_its_length_unread() {
    let dir = temp_dir("long-map");
    let path = dir.join("huge.ron");
    std::fs::File::create(&path).unwrap().set_len(MAX_MAP_FILE_BYTES + 1).unwrap();
    // 1 MiB = 1048576 bytes.
    says(
        &map_error(&path, &path),
        &["1048577 bytes, more than the 1048576 bytes (1 MiB) a model map may have"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_map_is_named_as_not_found() {
    let p = fixture("maps/nowhere.ron");
    says(&map_error(&p, &p), &["file not found", "expected a model map"]);
}
