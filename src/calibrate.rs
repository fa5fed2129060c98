//! `dentlab calibrate`: the deformation table and how each of the 16 corner positions looks.
//! The fit itself (offline, `f64`) is in [`fit`].

pub mod fit;

use dentlab_components::config::{
    CORNER_TABLE_KEYS, CornerDeformationIntensities, CubeGridDeformationConfiguration,
};
use fit::{fit_table, position_looks, reference_field};
use std::fmt::Write as _;

/// A Markdown report: the shipped table beside the fit, and the 16 positions' looks.
pub fn calibration_report(cfg: &CubeGridDeformationConfiguration) -> String {
    let mut out = String::new();
    let fit = fit_table();
    let fmt = |t: CornerDeformationIntensities| {
        format!(
            "{:.3} / {:.3} / {:.3}",
            t.corner_bone_intensity, t.closer_bone_intensity, t.further_bone_intensity
        )
    };
    let _ = writeln!(out, "| key | table (corner / closer / further) | fit |\n|---|---|---|");
    for (i, key) in CORNER_TABLE_KEYS.iter().enumerate() {
        let t = cfg.entry(*key).map(fmt).unwrap_or_else(|| "missing".into());
        let _ = writeln!(out, "| ({}, {}) | {t} | {} |", key.0, key.1, fmt(fit[i]));
    }
    let _ = writeln!(
        out,
        "\nReference corner displacement: {:.3} × s(n) × MaxBoneOffset\n",
        reference_field(0.0, 0.0)
    );
    let _ = writeln!(
        out,
        "| position (ou, ov) | key | corner displacement | face RMS vs reference |\n|---|---|---|---|"
    );
    for l in position_looks(&cfg.lookup()) {
        let _ = writeln!(
            out,
            "| ({}, {}) | ({}, {}) | {:.3} | {:.3} |",
            l.position.0, l.position.1, l.key.0, l.key.1, l.corner_displacement, l.face_rms
        );
    }
    out
}
