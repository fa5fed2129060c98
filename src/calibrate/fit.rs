//! Calibration of the deformation table: making all 16 corner positions look alike.
//!
//! Offline tooling, in `f64`: the simulation only reads the table the fit produced
//! (`DEFAULT_CORNER_DEFORMATION_INTENSITIES`, or a configuration's own); nothing here runs in
//! a tick.
//!
//! Along a qualifying edge the pattern moves three bones per lattice plane by the same
//! direction, so across the edge the displacement is a scalar field `D(u, v)` (in units of
//! `s(n) · MaxBoneOffset`), the bilinear interpolation of the three moved bones over the 2D
//! lattice. Here `(u, v)` are cells from the block's corner, with the destroyed block on the
//! `+u, +v` side (every edge maps to this frame by mirroring).
//!
//! The reference look is the seed document's entry `(1,2) → (0.8, 0.3, 0.375)`, averaged with
//! its mirror `(2,1)` so that it has no handedness. For every other key the fit chooses
//! intensities in `0..=1` that minimise a weighted squared difference to the reference:
//!
//! * the corner point itself, weight [`CORNER_WEIGHT`]: a near-hard constraint, because the
//!   corner is what the eye reads first;
//! * the two faces the destruction exposes (`u = 0` and `v = 0`, 0 to 2 m from the corner,
//!   every 1/4 cell), weight 1 each: how the dent bends the neighbours' faces;
//! * the neighbours' cross-section within 2 m (every 1/2 cell), weight [`REGION_WEIGHT`]: a
//!   tie-break for bones the faces do not see (at `(0,0)` the outward bones sit off both faces).
//!
//! The fit is a box-constrained least squares in two or three unknowns, solved exactly by
//! trying every active set. `docs/calibration.md` shows the result for all 16 positions.

use dentlab_components::config::{
    CORNER_TABLE_KEYS, CornerDeformationIntensities, CornerLookup, corner_table_key,
};
use dentlab_systems::destruction::bone_intensities;

/// Weight of the corner point in the fit.
pub const CORNER_WEIGHT: f64 = 2000.0;
/// Weight of each cross-section sample in the fit.
pub const REGION_WEIGHT: f64 = 0.1;
/// The seed document's one table entry, for key (1,2).
pub const SEED_ENTRY: CornerDeformationIntensities =
    CornerDeformationIntensities::new(0.8, 0.3, 0.375);

/// `D(u, v)` for corner position `(ou, ov)` and table entry `t`: bilinear interpolation of the
/// corner bone `C = (ou, ov)`, `P = (ou − 4, ov)` and `Q = (ou, ov − 4)` (spec §3.4).
pub fn corner_field(ou: u8, ov: u8, t: CornerDeformationIntensities, u: f64, v: f64) -> f64 {
    let [ic, ip, iq] = bone_intensities(t, (ou, ov));
    let (ou, ov) = (ou as f64, ov as f64);
    let bone = |bu: f64, bv: f64| -> f64 {
        if bu == ou && bv == ov {
            ic as f64
        } else if bu == ou - 4.0 && bv == ov {
            ip as f64
        } else if bu == ou && bv == ov - 4.0 {
            iq as f64
        } else {
            0.0
        }
    };
    let bu = ((u - ou) / 4.0).floor() * 4.0 + ou;
    let bv = ((v - ov) / 4.0).floor() * 4.0 + ov;
    let (fu, fv) = ((u - bu) / 4.0, (v - bv) / 4.0);
    bone(bu, bv) * (1.0 - fu) * (1.0 - fv)
        + bone(bu + 4.0, bv) * fu * (1.0 - fv)
        + bone(bu, bv + 4.0) * (1.0 - fu) * fv
        + bone(bu + 4.0, bv + 4.0) * fu * fv
}

/// The reference look: the seed entry at (1,2) averaged with its mirror at (2,1).
pub fn reference_field(u: f64, v: f64) -> f64 {
    0.5 * (corner_field(1, 2, SEED_ENTRY, u, v) + corner_field(2, 1, SEED_ENTRY, u, v))
}

/// The fit's samples: `(u, v, weight)`.
pub fn fit_samples() -> Vec<(f64, f64, f64)> {
    let mut s = vec![(0.0, 0.0, CORNER_WEIGHT)];
    for i in 0..=32 {
        let d = i as f64 / 4.0;
        s.push((0.0, d, 1.0));
        if i > 0 {
            s.push((d, 0.0, 1.0));
        }
    }
    for i in -16..=16 {
        for j in -16..=16 {
            if i < 0 || j < 0 {
                s.push((i as f64 / 2.0, j as f64 / 2.0, REGION_WEIGHT));
            }
        }
    }
    s
}

/// The exposed-face samples (`u = 0` or `v = 0`, 0..2 m), for reporting.
fn face_samples() -> Vec<(f64, f64)> {
    (0..=32)
        .flat_map(|i| {
            let d = i as f64 / 4.0;
            [(0.0, d), (d, 0.0)]
        })
        .collect()
}

/// Solves the small dense system `a x = b` by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let piv = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[piv][c].abs() < 1e-12 {
            return None;
        }
        a.swap(c, piv);
        b.swap(c, piv);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            let pivot_row = a[c].clone();
            for (x, p) in a[r][c..].iter_mut().zip(&pivot_row[c..]) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// Fits key `(ou, ov)` (`ou ≤ ov`) to `target` over the fit samples, intensities in 0..=1.
pub fn fit_entry(ou: u8, ov: u8, target: impl Fn(f64, f64) -> f64) -> CornerDeformationIntensities {
    let samples = fit_samples();
    let diagonal = ou == ov;
    // Basis: each unknown's field with intensity 1 (on the diagonal closer = further).
    let basis: Vec<CornerDeformationIntensities> = if diagonal {
        vec![
            CornerDeformationIntensities::new(1.0, 0.0, 0.0),
            CornerDeformationIntensities::new(0.0, 1.0, 1.0),
        ]
    } else {
        vec![
            CornerDeformationIntensities::new(1.0, 0.0, 0.0),
            CornerDeformationIntensities::new(0.0, 1.0, 0.0),
            CornerDeformationIntensities::new(0.0, 0.0, 1.0),
        ]
    };
    let n = basis.len();
    let rows: Vec<(Vec<f64>, f64, f64)> = samples
        .iter()
        .map(|&(u, v, w)| {
            (basis.iter().map(|&b| corner_field(ou, ov, b, u, v)).collect(), target(u, v), w)
        })
        .collect();
    let objective = |x: &[f64]| -> f64 {
        rows.iter()
            .map(|(a, t, w)| {
                let r: f64 = a.iter().zip(x).map(|(a, x)| a * x).sum::<f64>() - t;
                w * r * r
            })
            .sum()
    };
    let mut best: Option<(f64, Vec<f64>)> = None;
    // Each unknown is free, at 0 or at 1: 3^n active sets.
    for code in 0..3usize.pow(n as u32) {
        let state: Vec<usize> = (0..n).map(|i| (code / 3usize.pow(i as u32)) % 3).collect();
        let mut x: Vec<f64> = state.iter().map(|&s| if s == 2 { 1.0 } else { 0.0 }).collect();
        let free: Vec<usize> = (0..n).filter(|&i| state[i] == 0).collect();
        if !free.is_empty() {
            let mut ata = vec![vec![0.0; free.len()]; free.len()];
            let mut atb = vec![0.0; free.len()];
            for (a, t, w) in &rows {
                let fixed: f64 = (0..n).filter(|i| state[*i] != 0).map(|i| a[i] * x[i]).sum();
                for (r, &i) in free.iter().enumerate() {
                    atb[r] += w * a[i] * (t - fixed);
                    for (c, &j) in free.iter().enumerate() {
                        ata[r][c] += w * a[i] * a[j];
                    }
                }
            }
            let Some(sol) = solve(ata, atb) else { continue };
            for (r, &i) in free.iter().enumerate() {
                x[i] = sol[r];
            }
        }
        if x.iter().any(|&v| !(-1e-9..=1.0 + 1e-9).contains(&v)) {
            continue;
        }
        let obj = objective(&x);
        if best.as_ref().is_none_or(|(b, _)| obj < *b) {
            best = Some((obj, x));
        }
    }
    let x = best.expect("all-zero is always feasible").1;
    let r = |v: f64| ((v.clamp(0.0, 1.0) * 1000.0).round() / 1000.0) as f32;
    if diagonal {
        CornerDeformationIntensities::new(r(x[0]), r(x[1]), r(x[1]))
    } else {
        CornerDeformationIntensities::new(r(x[0]), r(x[1]), r(x[2]))
    }
}

/// The fitted table, with the seed's entry kept at (1,2); values rounded to 3 decimals.
pub fn fit_table() -> [CornerDeformationIntensities; 10] {
    CORNER_TABLE_KEYS
        .map(|(a, b)| if (a, b) == (1, 2) { SEED_ENTRY } else { fit_entry(a, b, reference_field) })
}

/// How one corner position looks under a table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionLook {
    /// `(ou, ov)`.
    pub position: (u8, u8),
    /// The table key it uses.
    pub key: (u8, u8),
    /// Displacement of the corner point, in units of `s(n) · MaxBoneOffset`.
    pub corner_displacement: f64,
    /// RMS difference to the reference over the two exposed faces.
    pub face_rms: f64,
}

/// The look of all 16 corner positions under `table`, row by row (`ou`, then `ov`).
pub fn position_looks(table: &CornerLookup) -> Vec<PositionLook> {
    let faces = face_samples();
    let mut out = Vec::new();
    for ou in 0..4u8 {
        for ov in 0..4u8 {
            let t = table.0[ou as usize][ov as usize];
            let sq: f64 = faces
                .iter()
                .map(|&(u, v)| {
                    let d = corner_field(ou, ov, t, u, v) - reference_field(u, v);
                    d * d
                })
                .sum();
            out.push(PositionLook {
                position: (ou, ov),
                key: corner_table_key(ou, ov),
                corner_displacement: corner_field(ou, ov, t, 0.0, 0.0),
                face_rms: (sq / faces.len() as f64).sqrt(),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use dentlab_components::config::{
        CubeGridDeformationConfiguration, DEFAULT_CORNER_DEFORMATION_INTENSITIES,
    };

    #[test]
    fn the_shipped_table_is_the_fit() {
        assert_eq!(fit_table(), DEFAULT_CORNER_DEFORMATION_INTENSITIES);
    }

    #[test]
    fn the_fit_reproduces_a_reachable_target_exactly() {
        let want = CornerDeformationIntensities::new(0.5, 0.25, 0.125);
        let got = fit_entry(0, 3, |u, v| corner_field(0, 3, want, u, v));
        assert_eq!(got, want);
    }

    #[test]
    fn default_table_pulls_every_reachable_corner_equally_far() {
        let looks = position_looks(&CubeGridDeformationConfiguration::default().lookup());
        let reference = reference_field(0.0, 0.0);
        for l in &looks {
            if l.position == (3, 3) {
                // C is 3 cells in on both axes and the fourth bone of its lattice cell never
                // moves: even intensity 1 everywhere reaches only 7/16.
                assert!(l.corner_displacement > 0.43);
            } else {
                assert!((l.corner_displacement - reference).abs() < 0.01, "{l:?}");
            }
        }
        // Mirrored positions look exactly alike (mirror images).
        for l in &looks {
            let m = looks.iter().find(|o| o.position == (l.position.1, l.position.0)).unwrap();
            assert!((l.corner_displacement - m.corner_displacement).abs() < 1e-12);
        }
    }
}
