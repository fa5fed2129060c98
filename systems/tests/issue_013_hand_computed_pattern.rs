//! Issue 13, point 3 ("tests that do not trust the code"), for trigger 1 and the random pass.
//! What broke: the destruction-pattern tests took their expected bones, positions and
//! intensities from `edge_geometry` and `bone_intensities`, the functions they test, so a
//! wrong corner position, plane range or closer/further swap would have passed them.
//!
//! Here every expected number is worked out by hand from `shared/spec/deformation.md` and
//! written into the tables below, with the arithmetic beside it; the simulation is only run
//! (blocks placed, one destroyed, bones read back).
//!
//! Conventions of the tables: bone indices are lattice points (one every 4 cells); an edge
//! along axis `a` names the other two axes `p < q` (docs/rules.md); `EDGES[i]` is
//! `(a, p, q, sp, sq)` in the order a = x, y, z and (sp, sq) = (+,+), (+,−), (−,+), (−,−), so
//! edge 1 runs along x with the block on +y, −z; edge 6 along y on −x, +z; edge 8 along z on
//! +x, +y; edge 11 along z on −x, −y (spelled out again in each row).

use bevy_ecs::entity::Entity;
use dentlab_systems::prelude::*;
use glam::{IVec3, Vec3};

/// `MaxBoneOffset` of the pattern tables: small, so that no two adjacent bones come near the
/// 0.1 m gap (each moves at most 30/64 · 1.25 · 0.125 < 0.074 m) and the no-inversion pass
/// stays idle, and no bone reaches the clamp.
const M: f32 = 0.125;

/// Calibration block size of the pattern tables: 2 m makes every `s(n) = n · 0.25 / 2` exact
/// in `f32`: 0.125, 0.25, 0.5 and 1.25 for 0.25, 0.5, 1 and 2.5 m blocks.
const CALIBRATION_M: f32 = 2.0;

/// The probe table: entry `e` (in the order (0,0) (0,1) (0,2) (0,3) (1,1) (1,2) (1,3) (2,2)
/// (2,3) (3,3)) is (corner, closer, further) = (3e + 1, 3e + 2, 3e + 3) / 64. All thirty
/// numbers differ, so each bone's offset says which entry and which role moved it; the
/// diagonal entries have closer ≠ further, so they also show which of P and Q takes `closer`.
const PROBE: [((u8, u8), [u8; 3]); 10] = [
    ((0, 0), [1, 2, 3]),
    ((0, 1), [4, 5, 6]),
    ((0, 2), [7, 8, 9]),
    ((0, 3), [10, 11, 12]),
    ((1, 1), [13, 14, 15]),
    ((1, 2), [16, 17, 18]),
    ((1, 3), [19, 20, 21]),
    ((2, 2), [22, 23, 24]),
    ((2, 3), [25, 26, 27]),
    ((3, 3), [28, 29, 30]),
];

/// One worked example of spec §3 with one qualified edge.
struct EdgeCase {
    size: BlockSize,
    /// `s(n)` with [`CALIBRATION_M`], by hand.
    s: f32,
    /// The destroyed block's minimum cell.
    min: [i32; 3],
    /// The one edge its three neighbours surround (index into `EDGES`).
    edge: usize,
    /// `(ou, ov)` of §3.3, by hand.
    position: (u8, u8),
    /// Bones C, P and Q (§3.4) with the edge axis coordinate 0.
    bones: [[i32; 3]; 3],
    /// First and last lattice plane along the edge (§3.5).
    planes: (i32, i32),
    /// Intensities of C, P and Q in 64ths (from [`PROBE`] and the closer/further rule).
    k: [u8; 3],
    /// `sp · ê_p + sq · ê_q` (the push direction times √2, §3.6).
    dir: [f32; 3],
}

/// The worked examples. Each comment: the corner coordinates `(cp, cq)`, then
/// `ou = (−sp·cp) mod 4`, `ov = (−sq·cq) mod 4`, the corner cell `C = (cp + sp·ou, cq + sq·ov)`
/// and its bone, `P = C − sp·ê_p`, `Q = C − sq·ê_q` (bones), the key and who is closer, and
/// the planes `floor(m_a/4) ..= ceil((m_a + n)/4)` with the residue of `m_a + n (mod 4)`.
#[rustfmt::skip]
const CASES: [EdgeCase; 28] = [
    // --- 2.5 m blocks (n = 10, s = 1.25): all 16 corner positions. ---
    // Edge 8 (along z; p = x, q = y; sp = sq = +1). cp = 0, cq = 0: ou = 0, ov = 0. C cell
    // (0, 0) = bone (0, 0); P (−1, 0), Q (0, −1). Key (0,0), equal: P closer 2, Q further 3.
    // Planes 0 ..= ceil(10/4) = 3 (10 ≡ 2).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [0, 0, 0], edge: 8, position: (0, 0),
        bones: [[0, 0, 0], [-1, 0, 0], [0, -1, 0]], planes: (0, 3), k: [1, 2, 3], dir: [1.0, 1.0, 0.0] },
    // Edge 8. cp = 4, cq = 3: ou = 0, ov = 1. C cell (4, 4) = bone (1, 1); P (0, 1), Q (1, 0).
    // Key (0,1), ou < ov: Q closer 5, P further 6. Planes floor(1/4) = 0 ..= ceil(11/4) = 3 (11 ≡ 3).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [4, 3, 1], edge: 8, position: (0, 1),
        bones: [[1, 1, 0], [0, 1, 0], [1, 0, 0]], planes: (0, 3), k: [4, 6, 5], dir: [1.0, 1.0, 0.0] },
    // Edge 8. cp = −1, cq = −8: ou = 1, ov = 0. C cell (0, −8) = bone (0, −2); P (−1, −2),
    // Q (0, −3). Key (0,1), ou > ov: P closer 5, Q further 6. Planes 0 ..= ceil(12/4) = 3 (12 ≡ 0).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-1, -8, 2], edge: 8, position: (1, 0),
        bones: [[0, -2, 0], [-1, -2, 0], [0, -3, 0]], planes: (0, 3), k: [4, 5, 6], dir: [1.0, 1.0, 0.0] },
    // Edge 11 (along z; p = x, q = y; sp = sq = −1). cp = −9 + 10 = 1, cq = −13 + 10 = −3:
    // ou = 1, ov = (−3) mod 4 = 1. C cell (0, −4) = bone (0, −1); P = C + ê_x = (1, −1),
    // Q = C + ê_y = (0, 0). Key (1,1), equal: P closer 14, Q further 15.
    // Planes floor(3/4) = 0 ..= ceil(13/4) = 4 (13 ≡ 1: one plane past the last cell, 12).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-9, -13, 3], edge: 11, position: (1, 1),
        bones: [[0, -1, 0], [1, -1, 0], [0, 0, 0]], planes: (0, 4), k: [13, 14, 15], dir: [-1.0, -1.0, 0.0] },
    // Edge 11. cp = 4, cq = 14: ou = 0, ov = 2. C cell (4, 12) = bone (1, 3); P (2, 3), Q (1, 4).
    // Key (0,2), ou < ov: Q closer 8, P further 9. Planes floor(−4/4) = −1 ..= ceil(6/4) = 2 (6 ≡ 2).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-6, 4, -4], edge: 11, position: (0, 2),
        bones: [[1, 3, 0], [2, 3, 0], [1, 4, 0]], planes: (-1, 2), k: [7, 9, 8], dir: [-1.0, -1.0, 0.0] },
    // Edge 11. cp = 2, cq = 0: ou = 2, ov = 0. C cell (0, 0) = bone (0, 0); P (1, 0), Q (0, 1).
    // Key (0,2), ou > ov: P closer 8, Q further 9. Planes floor(−7/4) = −2 ..= ceil(3/4) = 1 (3 ≡ 3).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-8, -10, -7], edge: 11, position: (2, 0),
        bones: [[0, 0, 0], [1, 0, 0], [0, 1, 0]], planes: (-2, 1), k: [7, 8, 9], dir: [-1.0, -1.0, 0.0] },
    // Edge 1 (along x; p = y, q = z; sp = +1, sq = −1). cp = −4, cq = −7 + 10 = 3: ou = 0,
    // ov = 3. C cell (y −4, z 0) = bone (y −1, z 0); P = C − ê_y = (−2, 0), Q = C + ê_z = (−1, 1).
    // Key (0,3), ou < ov: Q closer 11, P further 12. Planes floor(5/4) = 1 ..= ceil(15/4) = 4 (15 ≡ 3).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [5, -4, -7], edge: 1, position: (0, 3),
        bones: [[0, -1, 0], [0, -2, 0], [0, -1, 1]], planes: (1, 4), k: [10, 12, 11], dir: [0.0, 1.0, -1.0] },
    // Edge 1. cp = 1, cq = 12: ou = 3, ov = 0. C cell (y 4, z 12) = bone (1, 3); P (0, 3),
    // Q (1, 4). Key (0,3), ou > ov: P closer 11, Q further 12.
    // Planes floor(−12/4) = −3 ..= ceil(−2/4) = 0 (−2 ≡ 2).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-12, 1, 2], edge: 1, position: (3, 0),
        bones: [[0, 1, 3], [0, 0, 3], [0, 1, 4]], planes: (-3, 0), k: [10, 11, 12], dir: [0.0, 1.0, -1.0] },
    // Edge 6 (along y; p = x, q = z; sp = −1, sq = +1). cp = −9 + 10 = 1, cq = 6: ou = 1,
    // ov = (−6) mod 4 = 2. C cell (x 0, z 8) = bone (0, 2); P = C + ê_x = (1, 2),
    // Q = C − ê_z = (0, 1). Key (1,2), ou < ov: Q closer 17, P further 18.
    // Planes floor(7/4) = 1 ..= ceil(17/4) = 5 (17 ≡ 1).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-9, 7, 6], edge: 6, position: (1, 2),
        bones: [[0, 0, 2], [1, 0, 2], [0, 0, 1]], planes: (1, 5), k: [16, 18, 17], dir: [-1.0, 0.0, 1.0] },
    // Edge 6. cp = 6, cq = −5: ou = 2, ov = 1. C cell (x 4, z −4) = bone (1, −1); P (2, −1),
    // Q (1, −2). Key (1,2), ou > ov: P closer 17, Q further 18.
    // Planes floor(−20/4) = −5 ..= ceil(−10/4) = −2 (−10 ≡ 2).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-4, -20, -5], edge: 6, position: (2, 1),
        bones: [[1, 0, -1], [2, 0, -1], [1, 0, -2]], planes: (-5, -2), k: [16, 17, 18], dir: [-1.0, 0.0, 1.0] },
    // Edge 8. cp = 3, cq = 1: ou = 1, ov = 3. C cell (4, 4) = bone (1, 1); P (0, 1), Q (1, 0).
    // Key (1,3), ou < ov: Q closer 20, P further 21. Planes floor(−10/4) = −3 ..= 0 (0 ≡ 0).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [3, 1, -10], edge: 8, position: (1, 3),
        bones: [[1, 1, 0], [0, 1, 0], [1, 0, 0]], planes: (-3, 0), k: [19, 21, 20], dir: [1.0, 1.0, 0.0] },
    // Edge 8. cp = −7, cq = −5: ou = 3, ov = 1. C cell (−4, −4) = bone (−1, −1); P (−2, −1),
    // Q (−1, −2). Key (1,3), ou > ov: P closer 20, Q further 21.
    // Planes floor(5/4) = 1 ..= ceil(15/4) = 4 (15 ≡ 3).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-7, -5, 5], edge: 8, position: (3, 1),
        bones: [[-1, -1, 0], [-2, -1, 0], [-1, -2, 0]], planes: (1, 4), k: [19, 20, 21], dir: [1.0, 1.0, 0.0] },
    // Edge 11. cp = −2, cq = 10: ou = 2, ov = 2. C cell (−4, 8) = bone (−1, 2); P (0, 2),
    // Q (−1, 3). Key (2,2), equal: P closer 23, Q further 24.
    // Planes floor(8/4) = 2 ..= ceil(18/4) = 5 (18 ≡ 2).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-12, 0, 8], edge: 11, position: (2, 2),
        bones: [[-1, 2, 0], [0, 2, 0], [-1, 3, 0]], planes: (2, 5), k: [22, 23, 24], dir: [-1.0, -1.0, 0.0] },
    // Edge 1. cp = 2, cq = 11: ou = 2, ov = 3. C cell (y 4, z 8) = bone (1, 2); P (0, 2),
    // Q (1, 3). Key (2,3), ou < ov: Q closer 26, P further 27. Planes 0 ..= ceil(10/4) = 3 (10 ≡ 2).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [0, 2, 1], edge: 1, position: (2, 3),
        bones: [[0, 1, 2], [0, 0, 2], [0, 1, 3]], planes: (0, 3), k: [25, 27, 26], dir: [0.0, 1.0, -1.0] },
    // Edge 6. cp = 3, cq = −2: ou = 3, ov = 2. C cell (x 0, z 0) = bone (0, 0); P (1, 0),
    // Q (0, −1). Key (2,3), ou > ov: P closer 26, Q further 27.
    // Planes floor(−1/4) = −1 ..= ceil(9/4) = 3 (9 ≡ 1).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-7, -1, -2], edge: 6, position: (3, 2),
        bones: [[0, 0, 0], [1, 0, 0], [0, 0, -1]], planes: (-1, 3), k: [25, 26, 27], dir: [-1.0, 0.0, 1.0] },
    // Edge 11. cp = −17, cq = −21: ou = 3, ov = 3. C cell (−20, −24) = bone (−5, −6);
    // P (−4, −6), Q (−5, −5). Key (3,3), equal: P closer 29, Q further 30.
    // Planes floor(−41/4) = −11 ..= ceil(−31/4) = −7 (−31 ≡ 1).
    EdgeCase { size: BlockSize::TwoAndHalf, s: 1.25, min: [-27, -31, -41], edge: 11, position: (3, 3),
        bones: [[-5, -6, 0], [-4, -6, 0], [-5, -5, 0]], planes: (-11, -7), k: [28, 29, 30], dir: [-1.0, -1.0, 0.0] },
    // --- 0.25 m blocks (n = 1, s = 0.125): every residue of m_a + 1. ---
    // Edge 8. cp = 0, cq = 0: (0, 0); C (0, 0), P (−1, 0), Q (0, −1). Planes 0 ..= ceil(1/4) = 1 (1 ≡ 1).
    EdgeCase { size: BlockSize::Quarter, s: 0.125, min: [0, 0, 0], edge: 8, position: (0, 0),
        bones: [[0, 0, 0], [-1, 0, 0], [0, -1, 0]], planes: (0, 1), k: [1, 2, 3], dir: [1.0, 1.0, 0.0] },
    // Edge 8. cp = 1, cq = 2: ou = 3, ov = 2. C cell (4, 4) = bone (1, 1); P (0, 1), Q (1, 0).
    // Key (2,3), ou > ov: P closer 26, Q further 27. Planes 0 ..= ceil(2/4) = 1 (2 ≡ 2).
    EdgeCase { size: BlockSize::Quarter, s: 0.125, min: [1, 2, 1], edge: 8, position: (3, 2),
        bones: [[1, 1, 0], [0, 1, 0], [1, 0, 0]], planes: (0, 1), k: [25, 26, 27], dir: [1.0, 1.0, 0.0] },
    // Edge 3 (along x; p = y, q = z; sp = sq = −1). cp = −3 + 1 = −2, cq = 5 + 1 = 6: ou = 2,
    // ov = 2. C cell (y −4, z 4) = bone (−1, 1); P = C + ê_y = (0, 1), Q = C + ê_z = (−1, 2).
    // Key (2,2): P closer 23, Q further 24. Planes floor(−2/4) = −1 ..= ceil(−1/4) = 0 (−1 ≡ 3).
    EdgeCase { size: BlockSize::Quarter, s: 0.125, min: [-2, -3, 5], edge: 3, position: (2, 2),
        bones: [[0, -1, 1], [0, 0, 1], [0, -1, 2]], planes: (-1, 0), k: [22, 23, 24], dir: [0.0, -1.0, -1.0] },
    // Edge 5 (along y; p = x, q = z; sp = +1, sq = −1). cp = −5, cq = −9 + 1 = −8: ou = 1,
    // ov = 0. C cell (x −4, z −8) = bone (−1, −2); P = C − ê_x = (−2, −2), Q = C + ê_z = (−1, −1).
    // Key (0,1), ou > ov: P closer 5, Q further 6. Planes floor(−5/4) = −2 ..= ceil(−4/4) = −1 (−4 ≡ 0).
    EdgeCase { size: BlockSize::Quarter, s: 0.125, min: [-5, -5, -9], edge: 5, position: (1, 0),
        bones: [[-1, 0, -2], [-2, 0, -2], [-1, 0, -1]], planes: (-2, -1), k: [4, 5, 6], dir: [1.0, 0.0, -1.0] },
    // --- 0.5 m blocks (n = 2, s = 0.25). ---
    // Edge 8. cp = 2, cq = 1: ou = 2, ov = 3. C cell (4, 4) = bone (1, 1); P (0, 1), Q (1, 0).
    // Key (2,3), ou < ov: Q closer 26, P further 27. Planes 0 ..= ceil(2/4) = 1 (2 ≡ 2).
    EdgeCase { size: BlockSize::Half, s: 0.25, min: [2, 1, 0], edge: 8, position: (2, 3),
        bones: [[1, 1, 0], [0, 1, 0], [1, 0, 0]], planes: (0, 1), k: [25, 27, 26], dir: [1.0, 1.0, 0.0] },
    // Edge 8. cp = −2, cq = 0: ou = 2, ov = 0. C cell (0, 0) = bone (0, 0); P (−1, 0), Q (0, −1).
    // Key (0,2), ou > ov: P closer 8, Q further 9. Planes floor(3/4) = 0 ..= ceil(5/4) = 2 (5 ≡ 1).
    EdgeCase { size: BlockSize::Half, s: 0.25, min: [-2, 0, 3], edge: 8, position: (2, 0),
        bones: [[0, 0, 0], [-1, 0, 0], [0, -1, 0]], planes: (0, 2), k: [7, 8, 9], dir: [1.0, 1.0, 0.0] },
    // Edge 11. cp = 1 + 2 = 3, cq = −7 + 2 = −5: ou = 3, ov = (−5) mod 4 = 3. C cell (0, −8) =
    // bone (0, −2); P (1, −2), Q (0, −1). Key (3,3): P closer 29, Q further 30.
    // Planes floor(1/4) = 0 ..= ceil(3/4) = 1 (3 ≡ 3).
    EdgeCase { size: BlockSize::Half, s: 0.25, min: [1, -7, 1], edge: 11, position: (3, 3),
        bones: [[0, -2, 0], [1, -2, 0], [0, -1, 0]], planes: (0, 1), k: [28, 29, 30], dir: [-1.0, -1.0, 0.0] },
    // Edge 2 (along x; p = y, q = z; sp = −1, sq = +1). cp = 1 + 2 = 3, cq = −1: ou = 3,
    // ov = 1. C cell (y 0, z 0) = bone (0, 0); P = C + ê_y = (1, 0), Q = C − ê_z = (0, −1).
    // Key (1,3), ou > ov: P closer 20, Q further 21. Planes floor(2/4) = 0 ..= ceil(4/4) = 1 (4 ≡ 0).
    EdgeCase { size: BlockSize::Half, s: 0.25, min: [2, 1, -1], edge: 2, position: (3, 1),
        bones: [[0, 0, 0], [0, 1, 0], [0, 0, -1]], planes: (0, 1), k: [19, 20, 21], dir: [0.0, -1.0, 1.0] },
    // --- 1 m blocks (n = 4, s = 0.5). ---
    // Edge 8. (0, 0); C (0, 0), P (−1, 0), Q (0, −1). Planes 0 ..= ceil(4/4) = 1 (4 ≡ 0).
    EdgeCase { size: BlockSize::One, s: 0.5, min: [0, 0, 0], edge: 8, position: (0, 0),
        bones: [[0, 0, 0], [-1, 0, 0], [0, -1, 0]], planes: (0, 1), k: [1, 2, 3], dir: [1.0, 1.0, 0.0] },
    // Edge 8. cp = 1, cq = 3: ou = 3, ov = 1. C cell (4, 4) = bone (1, 1); P (0, 1), Q (1, 0).
    // Key (1,3), ou > ov: P closer 20, Q further 21. Planes floor(1/4) = 0 ..= ceil(5/4) = 2 (5 ≡ 1).
    EdgeCase { size: BlockSize::One, s: 0.5, min: [1, 3, 1], edge: 8, position: (3, 1),
        bones: [[1, 1, 0], [0, 1, 0], [1, 0, 0]], planes: (0, 2), k: [19, 20, 21], dir: [1.0, 1.0, 0.0] },
    // Edge 10 (along z; p = x, q = y; sp = −1, sq = +1). cp = −6 + 4 = −2, cq = −3: ou = 2,
    // ov = 3. C cell (x −4, y 0) = bone (−1, 0); P = C + ê_x = (0, 0), Q = C − ê_y = (−1, −1).
    // Key (2,3), ou < ov: Q closer 26, P further 27. Planes floor(2/4) = 0 ..= ceil(6/4) = 2 (6 ≡ 2).
    EdgeCase { size: BlockSize::One, s: 0.5, min: [-6, -3, 2], edge: 10, position: (2, 3),
        bones: [[-1, 0, 0], [0, 0, 0], [-1, -1, 0]], planes: (0, 2), k: [25, 27, 26], dir: [-1.0, 1.0, 0.0] },
    // Edge 7 (along y; p = x, q = z; sp = sq = −1). cp = −3 + 4 = 1, cq = −13 + 4 = −9: ou = 1,
    // ov = (−9) mod 4 = 3. C cell (x 0, z −12) = bone (0, −3); P = C + ê_x = (1, −3),
    // Q = C + ê_z = (0, −2). Key (1,3), ou < ov: Q closer 20, P further 21.
    // Planes floor(−1/4) = −1 ..= ceil(3/4) = 1 (3 ≡ 3).
    EdgeCase { size: BlockSize::One, s: 0.5, min: [-3, -1, -13], edge: 7, position: (1, 3),
        bones: [[0, 0, -3], [1, 0, -3], [0, 0, -2]], planes: (-1, 1), k: [19, 21, 20], dir: [-1.0, 0.0, -1.0] },
];

/// The edges of a block as the tables read them: `(a, p, q, sp, sq)` for each index, written
/// out (not `EDGES`, which the code uses).
const EDGE_AXES: [(usize, usize, usize, i32, i32); 12] = [
    (0, 1, 2, 1, 1),
    (0, 1, 2, 1, -1),
    (0, 1, 2, -1, 1),
    (0, 1, 2, -1, -1),
    (1, 0, 2, 1, 1),
    (1, 0, 2, 1, -1),
    (1, 0, 2, -1, 1),
    (1, 0, 2, -1, -1),
    (2, 0, 1, 1, 1),
    (2, 0, 1, 1, -1),
    (2, 0, 1, -1, 1),
    (2, 0, 1, -1, -1),
];

/// The distance in ulps between two finite `f32` of the same sign (or zero).
fn ulps(a: f32, b: f32) -> u32 {
    if a == b {
        return 0;
    }
    assert!(a.is_finite() && b.is_finite() && (a > 0.0) == (b > 0.0), "{a} vs {b}");
    a.abs().to_bits().abs_diff(b.abs().to_bits())
}

/// The probe table as a configuration (random pass off, `M` and calibration as above).
fn probe_config() -> SimulationConfiguration {
    let mut cfg = SimulationConfiguration::standard();
    cfg.bone_deformation.max_bone_offset_m = M;
    cfg.cube_grid_deformation.calibration_block_size_m = CALIBRATION_M;
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    cfg.cube_grid_deformation.corner_deformation_intensities = PROBE
        .iter()
        .map(|&(offset, k)| CornerTableEntry {
            offset,
            intensities: CornerDeformationIntensities::new(
                k[0] as f32 / 64.0,
                k[1] as f32 / 64.0,
                k[2] as f32 / 64.0,
            ),
        })
        .collect();
    cfg
}

/// Places `size` blocks of light armour at `mins` in a new simulation's grid 0.
fn place_all(
    cfg: SimulationConfiguration,
    size: BlockSize,
    mins: &[IVec3],
) -> (Simulation, Entity) {
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    for &min in mins {
        sim.place(g, "light_armor", size, min).unwrap();
    }
    (sim, g)
}

fn destroy(sim: &mut Simulation, cell: IVec3) {
    sim.push_event(BlockEvent { grid: GridId(0), cell, action: BlockAction::DestroyByDamage });
    sim.step();
}

/// The three blocks that, with the block at `min`, surround edge `edge`: the block shifted by
/// one block width against `sp` along p, against `sq` along q, and both.
fn neighbours(min: IVec3, n: i32, edge: usize) -> [IVec3; 3] {
    let (_, p, q, sp, sq) = EDGE_AXES[edge];
    let (dp, dq) = (IVec3::AXES[p] * (-sp * n), IVec3::AXES[q] * (-sq * n));
    [min + dp, min + dq, min + dp + dq]
}

#[test]
fn the_hand_written_tables_cover_every_corner_position_and_every_plane_residue() {
    // A check of the tables themselves, so a case lost in an edit is noticed: the 2.5 m
    // blocks meet all 16 corner positions, every size meets all four residues of
    // m_a + n (mod 4), and each row's intensities are the probe entry of its key with P
    // closer when ou ≥ ov (spec §3.4).
    for size in BlockSize::ALL {
        let n = size.cells();
        let rows: Vec<&EdgeCase> = CASES.iter().filter(|c| c.size == size).collect();
        let residues: Vec<i32> =
            rows.iter().map(|c| (c.min[EDGE_AXES[c.edge].0] + n).rem_euclid(4)).collect();
        for r in 0..4 {
            assert!(residues.contains(&r), "{size}: no case with m_a + n ≡ {r} (mod 4)");
        }
    }
    for ou in 0..4u8 {
        for ov in 0..4u8 {
            assert!(
                CASES.iter().any(|c| c.size == BlockSize::TwoAndHalf && c.position == (ou, ov)),
                "corner position ({ou}, {ov}) missing"
            );
        }
    }
    for c in &CASES {
        let (ou, ov) = c.position;
        let key = (ou.min(ov), ou.max(ov));
        let [corner, closer, further] = PROBE.iter().find(|e| e.0 == key).unwrap().1;
        let want = if ou >= ov { [corner, closer, further] } else { [corner, further, closer] };
        assert_eq!(c.k, want, "row {:?} edge {}", c.min, c.edge);
    }
}

#[test]
fn the_corner_pattern_moves_c_p_q_on_every_plane_by_the_hand_computed_intensity() {
    // Spec §3: each bone moves by dir · I · s(n) · M with dir = (sp·ê_p + sq·ê_q)/√2. The
    // factor I · s · M = k/64 · s · 0.125 is exact in f32; the 1/√2 is not, so each component
    // is compared within 2 ulp of k/64 · s · M · (1/√2). The component along the edge, and
    // every bone not listed, must be exactly zero.
    for c in &CASES {
        let n = c.size.cells();
        let min = IVec3::from_array(c.min);
        let mut mins = vec![min];
        mins.extend(neighbours(min, n, c.edge));
        let (mut sim, g) = place_all(probe_config(), c.size, &mins);
        destroy(&mut sim, min);
        let what = format!("{} block at {min}, edge {}", c.size, c.edge);

        let log = &sim.world.resource::<DestructionLog>().0;
        assert_eq!(log.len(), 1, "{what}");
        assert_eq!(log[0].qualified_edges, 1 << c.edge, "{what}: only the surrounded edge");
        let planes = c.planes.1 - c.planes.0 + 1;
        assert_eq!(log[0].pattern_bone_writes, 3 * planes as u32, "{what}: 3 bones a plane");
        let guard = sim.world.resource::<ConstraintStats>().gaps;
        assert_eq!((guard.pairs_fixed, guard.pairs_zeroed), (0, 0), "{what}: guard idle");

        let a = EDGE_AXES[c.edge].0;
        let mut want: Vec<(IVec3, Vec3)> = Vec::new();
        for plane in c.planes.0..=c.planes.1 {
            for (bone, k) in c.bones.iter().zip(c.k) {
                let mut b = IVec3::from_array(*bone);
                b[a] = plane;
                let len = k as f32 / 64.0 * c.s * M;
                let unit = len * core::f32::consts::FRAC_1_SQRT_2;
                want.push((b, Vec3::from_array(c.dir) * unit));
            }
        }
        let bones = sim.bones(g);
        for &(b, w) in &want {
            let v = bones.get(b);
            for i in 0..3 {
                if w[i] == 0.0 {
                    assert_eq!(v[i], 0.0, "{what}: bone {b} axis {i}: {v}");
                } else {
                    assert!(ulps(v[i], w[i]) <= 2, "{what}: bone {b}: {v}, want {w}");
                }
            }
        }
        for (b, v) in bones.iter_stored() {
            if !want.iter().any(|w| w.0 == b) {
                assert_eq!(v, Vec3::ZERO, "{what}: bone {b} is not C, P or Q of the edge");
            }
        }
    }
}

#[test]
fn the_seed_padding_example_dents_with_the_seed_entry_1_2() {
    // Spec §3.3: a 2.5 m block after three 0.25 m blocks in x and two in y sits at cell
    // (3, 2, 0); with neighbours at −x, −y and −x−y its edge along z at (cp, cq) = (3, 2)
    // qualifies (edge 8: sp = sq = +1). ou = (−3) mod 4 = 1, ov = (−2) mod 4 = 2: key (1,2),
    // the seed's entry (0.8, 0.3, 0.375). C cell (3 + 1, 2 + 2) = (4, 4) = bone (1, 1);
    // ou < ov so Q = (1, 0) is closer (0.3) and P = (0, 1) further (0.375). Default
    // calibration 2.5 m and M = 1 m: s = 1, each bone moves I/√2 along x and y:
    //   C: 0.8/√2 = 0.565685425, P: 0.375/√2 = 0.265165043, Q: 0.3/√2 = 0.212132034,
    // on planes z = 0 ..= ceil(10/4) = 3. Within 2 ulp (0.8, 0.3 and 1/√2 are rounded).
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.0;
    cfg.random_deformation.max_intensity = 0.0;
    assert_eq!(
        cfg.cube_grid_deformation.entry((1, 2)),
        Some(CornerDeformationIntensities::new(0.8, 0.3, 0.375)),
        "the shipped table holds the seed's entry"
    );
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    // The padding: 0.25 m blocks on cells x 0..=3, y 0..=2 (three along x and two along y
    // before the big block's corner cell (3, 2), which it holds itself), on every z of the
    // edge, so the three quadrants around the edge are occupied along its whole length.
    let min = IVec3::new(3, 2, 0);
    sim.place(g, "light_armor", BlockSize::TwoAndHalf, min).unwrap();
    for z in 0..10 {
        for y in 0..=2 {
            for x in 0..=3 {
                if (x, y) != (3, 2) {
                    sim.place(g, "light_armor", BlockSize::Quarter, IVec3::new(x, y, z)).unwrap();
                }
            }
        }
    }
    destroy(&mut sim, min);
    assert_eq!(sim.world.resource::<DestructionLog>().0[0].qualified_edges, 1 << 8);
    let bones = sim.bones(g);
    let mut listed = Vec::new();
    for z in 0..=3 {
        for (b, c) in [
            (IVec3::new(1, 1, z), 0.565_685_4_f32),
            (IVec3::new(0, 1, z), 0.265_165_04),
            (IVec3::new(1, 0, z), 0.212_132_03),
        ] {
            let v = bones.get(b);
            assert!(
                ulps(v.x, c) <= 2 && ulps(v.y, c) <= 2 && v.z == 0.0,
                "bone {b}: {v}, want {c}"
            );
            listed.push(b);
        }
    }
    for (b, v) in bones.iter_stored() {
        if !listed.contains(&b) {
            assert_eq!(v, Vec3::ZERO, "bone {b}");
        }
    }
}

/// One destruction with no qualified edge: only the random pass moves bones.
struct RandomCase {
    size: BlockSize,
    /// `s(n)` with the default 2.5 m calibration, by hand.
    s: f32,
    min: [i32; 3],
    /// The block's own bones (spec §1: `floor(m/4) ..= ceil((m + n)/4)`), by hand.
    own: ([i32; 3], [i32; 3]),
    /// How many that is.
    count: usize,
}

#[rustfmt::skip]
const RANDOM_CASES: [RandomCase; 4] = [
    // x: floor(−3/4) = −1 ..= ceil(−2/4) = 0; y: floor(5/4) = 1 ..= ceil(6/4) = 2;
    // z: 2 ..= ceil(9/4) = 3. 2 · 2 · 2 = 8 bones.
    RandomCase { size: BlockSize::Quarter, s: 0.1, min: [-3, 5, 8], own: ([-1, 1, 2], [0, 2, 3]), count: 8 },
    // x: 0 ..= ceil(5/4) = 2 (the block straddles the plane x = 4 cells); y: floor(−2/4) = −1
    // ..= 0; z: 0 ..= ceil(2/4) = 1. 3 · 2 · 2 = 12 bones.
    RandomCase { size: BlockSize::Half, s: 0.2, min: [3, -2, 0], own: ([0, -1, 0], [2, 0, 1]), count: 12 },
    // x: −1 ..= 0; y: 0 ..= ceil(5/4) = 2; z: 1 ..= 2. 2 · 3 · 2 = 12 bones.
    RandomCase { size: BlockSize::One, s: 0.4, min: [-4, 1, 4], own: ([-1, 0, 1], [0, 2, 2]), count: 12 },
    // x: floor(−10/4) = −3 ..= 0; y: floor(−3/4) = −1 ..= ceil(7/4) = 2; z: floor(7/4) = 1
    // ..= ceil(17/4) = 5. 4 · 4 · 5 = 80 bones.
    RandomCase { size: BlockSize::TwoAndHalf, s: 1.0, min: [-10, -3, 7], own: ([-3, -1, 1], [0, 2, 5]), count: 80 },
];

/// Destroys the block of `c` beside a face neighbour at +x and one at −y (they share bones
/// with it, and form no corner: no edge qualifies), under random range `[lo, hi]` and
/// `MaxBoneOffset` 0.25 m (the guard stays idle). Returns the simulation and grid.
fn random_pass(c: &RandomCase, lo: f32, hi: f32) -> (Simulation, Entity) {
    let mut cfg = SimulationConfiguration::standard();
    cfg.bone_deformation.max_bone_offset_m = 0.25;
    cfg.random_deformation.min_intensity = lo;
    cfg.random_deformation.max_intensity = hi;
    let n = c.size.cells();
    let min = IVec3::from_array(c.min);
    let (mut sim, g) =
        place_all(cfg, c.size, &[min, min + IVec3::new(n, 0, 0), min - IVec3::new(0, n, 0)]);
    destroy(&mut sim, min);
    let log = &sim.world.resource::<DestructionLog>().0;
    assert_eq!(log[0].qualified_edges, 0, "{}: no corner", c.size);
    assert_eq!(log[0].random_bone_writes as usize, c.count, "{}: one draw a bone", c.size);
    let guard = sim.world.resource::<ConstraintStats>().gaps;
    assert_eq!((guard.pairs_fixed, guard.pairs_zeroed), (0, 0), "{}: guard idle", c.size);
    (sim, g)
}

/// Checks that exactly the bones of `c.own` moved, each by a length in `[lo_m, hi_m]`
/// (within 4 ulp: the direction is a unit vector to a few ulp).
fn assert_own_bones_moved(sim: &Simulation, g: Entity, c: &RandomCase, lo_m: f32, hi_m: f32) {
    let (lo, hi) = (IVec3::from_array(c.own.0), IVec3::from_array(c.own.1));
    let tol = 4.0 * f32::EPSILON;
    let mut moved = 0;
    for (b, v) in sim.bones(g).iter_stored() {
        if b.cmpge(lo).all() && b.cmple(hi).all() {
            let len = v.length();
            assert!(
                len >= lo_m * (1.0 - tol) && len <= hi_m * (1.0 + tol),
                "{}: bone {b} moved {len} m, outside [{lo_m}, {hi_m}]",
                c.size
            );
            moved += 1;
        } else {
            assert_eq!(v, Vec3::ZERO, "{}: bone {b} is not the block's own", c.size);
        }
    }
    assert_eq!(moved, c.count, "{}: every own bone is stored", c.size);
}

#[test]
fn the_random_pass_moves_every_own_bone_by_lo_to_hi_times_s_times_m_and_no_other() {
    // Spec §4: r̂ · U(lo, hi) · s(n) · M. With [lo, hi] = [0.25, 0.5] and M = 0.25 m a
    // 2.5 m block's bones move 0.0625 ..= 0.125 m, a 1 m block's (s = 0.4) 0.025 ..= 0.05,
    // 0.5 m (s = 0.2) 0.0125 ..= 0.025, 0.25 m (s = 0.1) 0.00625 ..= 0.0125.
    for (c, range) in RANDOM_CASES.iter().zip([
        (0.006_25, 0.012_5),
        (0.012_5, 0.025),
        (0.025, 0.05),
        (0.062_5, 0.125),
    ]) {
        assert_eq!(range, (0.25 * c.s * 0.25, 0.5 * c.s * 0.25), "the comment's arithmetic");
        let (sim, g) = random_pass(c, 0.25, 0.5);
        assert_own_bones_moved(&sim, g, c, range.0, range.1);
    }
}

#[test]
fn a_random_range_of_one_value_moves_every_own_bone_by_exactly_that_length() {
    // lo = hi = 0.5: every own bone moves 0.5 · s · 0.25 m: 0.0125, 0.025, 0.05, 0.125 m.
    for (c, len) in RANDOM_CASES.iter().zip([0.012_5, 0.025, 0.05, 0.125]) {
        let (sim, g) = random_pass(c, 0.5, 0.5);
        assert_own_bones_moved(&sim, g, c, len, len);
    }
}

#[test]
fn a_rigid_block_destroyed_among_deformable_ones_moves_no_bone() {
    // Spec §2/§3 and docs/rules.md: a type with uses_deformation = false runs no pattern and
    // no random pass, even with all 12 edges surrounded. The rigid type is a copy of 1 m
    // light armour with the flag off.
    let mut cfg = SimulationConfiguration::standard();
    cfg.random_deformation.min_intensity = 0.5;
    cfg.random_deformation.max_intensity = 0.5;
    let mut rigid =
        cfg.blocks[cfg.block_kind("light_armor", BlockSize::One).unwrap().0 as usize].clone();
    rigid.name = "rigid_probe".into();
    rigid.uses_deformation = false;
    cfg.blocks.push(rigid);
    let mut sim = Simulation::new(cfg, 1);
    let g = sim.spawn_grid(GridId(0));
    for i in 0..27 {
        let min = IVec3::new(i % 3, i / 3 % 3, i / 9) * 4;
        let kind = if i == 13 { "rigid_probe" } else { "light_armor" };
        sim.place(g, kind, BlockSize::One, min).unwrap();
    }
    destroy(&mut sim, IVec3::splat(4));
    assert!(!sim.grid(g).is_occupied(IVec3::splat(4)), "the rigid block is destroyed");
    let log = &sim.world.resource::<DestructionLog>().0;
    assert_eq!((log[0].pattern_bone_writes, log[0].random_bone_writes), (0, 0));
    assert_eq!(sim.bones(g).iter_nonzero().count(), 0, "no bone moves");
}

#[test]
fn contributions_of_two_edges_to_one_bone_add() {
    // Spec §3.6: "Contributions of several edges add." A 0.25 m block at the origin with
    // neighbours at (−1, 0), (0, −1), (−1, −1), (0, 1), (−1, 1) (cells x, y; z = 0): edges 8
    // and 9 (along z, both at x = 0 with the block on +x) qualify, no other. Probe table,
    // s = 0.125, M = 0.125; unit u = (1/64) · s · M / √2 per intensity step.
    //  Edge 8 (sp = sq = +1): cp = 0, cq = 0: (0, 0). C (0, 0) k1, P (−1, 0) k2, Q (0, −1) k3,
    //  direction (+1, +1)/√2.
    //  Edge 9 (sp = +1, sq = −1): cp = 0, cq = 1: ou = 0, ov = (1) mod 4 = 1; C cell
    //  (0, 1 − 1) = bone (0, 0); P = C − ê_x = (−1, 0), Q = C + ê_y = (0, 1). Key (0,1),
    //  ou < ov: Q closer 5, P further 6, C 4. Direction (+1, −1)/√2.
    // Sums (x, y) in u: C (0, 0): 1·(1, 1) + 4·(1, −1) = (5, −3); (−1, 0): 2·(1, 1) +
    // 6·(1, −1) = (8, −4); (0, −1): 3·(1, 1) = (3, 3); (0, 1): 5·(1, −1) = (5, −5). On planes
    // z = 0 ..= ceil(1/4) = 1. Two rounded terms added: within 4 ulp.
    let mins = [[0, 0, 0], [-1, 0, 0], [0, -1, 0], [-1, -1, 0], [0, 1, 0], [-1, 1, 0]];
    let mins: Vec<IVec3> = mins.into_iter().map(IVec3::from_array).collect();
    let (mut sim, g) = place_all(probe_config(), BlockSize::Quarter, &mins);
    destroy(&mut sim, IVec3::ZERO);
    assert_eq!(sim.world.resource::<DestructionLog>().0[0].qualified_edges, 1 << 8 | 1 << 9);
    let u = 0.125 * 0.125 / 64.0 * core::f32::consts::FRAC_1_SQRT_2;
    let sums = [
        ([0, 0], [5.0, -3.0]),
        ([-1, 0], [8.0, -4.0]),
        ([0, -1], [3.0, 3.0]),
        ([0, 1], [5.0, -5.0]),
    ];
    let bones = sim.bones(g);
    let mut listed = Vec::new();
    for z in 0..=1 {
        for ([x, y], [sx, sy]) in sums {
            let b = IVec3::new(x, y, z);
            let (v, w) = (bones.get(b), Vec3::new(sx * u, sy * u, 0.0));
            assert!(
                ulps(v.x, w.x) <= 4 && ulps(v.y, w.y) <= 4 && v.z == 0.0,
                "bone {b}: {v}, want {w}"
            );
            listed.push(b);
        }
    }
    for (b, v) in bones.iter_stored() {
        if !listed.contains(&b) {
            assert_eq!(v, Vec3::ZERO, "bone {b}");
        }
    }
}
