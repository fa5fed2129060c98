//! The shipped models cut at the lattice, checked by brute force for every block size and
//! alignment: every piece lies inside one lattice cell, each face keeps the area of the
//! model's triangles that belong to it, and a vertex on a box edge is a box corner, a lattice
//! point or a marked neighbour's end — nothing else (a neighbour would not share it).

use dentlab::render::model::{ModelSet, ModelTriangle};
use dentlab::render::model_split::{alignment, face_of, split_face};
use glam::{IVec3, Vec3};
use std::path::Path;

fn shipped() -> ModelSet {
    ModelSet::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models.ron"))
        .expect("the shipped model map loads")
}

/// Twice a triangle's area.
fn doubled(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    (b - a).cross(c - a).length() as f64
}

/// The area of the model's triangles of `face`, in unit-box units.
fn face_area(triangles: &[ModelTriangle], face: usize) -> f64 {
    triangles
        .iter()
        .filter(|t| face_of(t) == face)
        .map(|t| doubled(t.corners[0].position, t.corners[1].position, t.corners[2].position) / 2.0)
        .sum()
}

#[test]
fn shipped_models_cut_for_every_size_and_alignment_stay_in_one_lattice_cell_a_piece() {
    let set = shipped();
    assert_eq!(set.models.len(), 2, "light and heavy armour");
    for model in &set.models {
        for n in [1, 2, 4, 10] {
            for r in 0..4 {
                // Minimum cells r, r + 1, r + 2 (mod 4) on x, y, z: every alignment occurs.
                let min = IVec3::new(r, (r + 1) % 4, (r + 2) % 4);
                let align = alignment(min, n);
                for face in 0..6 {
                    // Marks at cell 1 of every edge where there is an inner cell.
                    let marks = if n > 1 { [1; 4] } else { [0; 4] };
                    let s = split_face(model, n, align, face, marks, |_| 0);
                    let mut area = 0.0;
                    for t in s.face_triangles(face) {
                        area += doubled(t[0], t[1], t[2]) / 2.0;
                        for axis in 0..3 {
                            let w: Vec<f32> =
                                t.iter().map(|p| p[axis] + min[axis] as f32).collect();
                            let lo = w.iter().copied().fold(f32::MAX, f32::min);
                            let hi = w.iter().copied().fold(f32::MIN, f32::max);
                            // The lattice cell of the lowest corner: [4k, 4k + 4) world cells.
                            let k = (lo / 4.0).floor();
                            assert!(
                                hi <= (k + 1.0) * 4.0 + 1e-4,
                                "{}: n {n}, {align:?}, face {face}: {t:?} crosses a lattice plane",
                                model.path.display()
                            );
                        }
                    }
                    // The face's area scales with the block: n² cells² a unit² (the model's
                    // triangles of this face, added up above from the file, not the cut).
                    let want = face_area(&model.triangles, face) * (n * n) as f64;
                    assert!(
                        (area - want).abs() <= 1e-3 * want.max(1.0),
                        "{}: n {n}, face {face}: area {area}, model's {want}",
                        model.path.display()
                    );
                    let nf = n as f32;
                    for v in &s.vertices {
                        let p = Vec3::from_array(v.position);
                        let on = |x: f32| x == 0.0 || x == nf;
                        if (0..3).filter(|&i| on(p[i])).count() < 2 {
                            continue;
                        }
                        // On a box edge: the coordinate along it is a corner (0 or n), a
                        // lattice point (world cell ≡ 0 mod 4) or the mark at cell 1.
                        let e = (0..3).find(|&i| !on(p[i]));
                        if let Some(e) = e {
                            let c = p[e];
                            let world = c + min[e] as f32;
                            assert!(
                                c == 1.0 || (c.fract() == 0.0 && (world as i32).rem_euclid(4) == 0),
                                "{}: n {n}, face {face}: a vertex at {p} on a box edge",
                                model.path.display()
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn every_shipped_model_face_is_bounded_by_its_box_square() {
    // The patch rule the renderer relies on (docs/rendering.md): every face's triangles that
    // touch the face plane's edges meet only the box corners, so a face of a 1 m block cut
    // for alignment 0 with no marks has on each box edge its two corners alone.
    for model in &shipped().models {
        for face in 0..6 {
            let s = split_face(model, 4, [0, 0, 0], face, [0; 4], |_| 0);
            for v in &s.vertices {
                let p = Vec3::from_array(v.position);
                let on = |x: f32| x == 0.0 || x == 4.0;
                if (0..3).filter(|&i| on(p[i])).count() >= 2 {
                    assert!(
                        (0..3).all(|i| on(p[i])),
                        "{}: face {face}: vertex {p} inside a box edge",
                        model.path.display()
                    );
                }
            }
            assert!(!s.faces[face].indices.is_empty(), "face {face} has triangles");
        }
    }
}
