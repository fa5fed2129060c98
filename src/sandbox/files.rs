//! Files the sandbox writes for a person: where they go, names that never collide, and the
//! deformation table in the game's own form.

use dentlab_components::config::CubeGridDeformationConfiguration;
use std::path::{Path, PathBuf};

/// The most numbered names tried before [`unique_path`] gives up (and reuses the last).
const MAX_SUFFIX: u32 = 100_000;

/// `dir/stem.ext`, or, when that is taken, the first free `dir/stem-2.ext`, `dir/stem-3.ext`, …:
/// a new file never replaces one written before.
pub fn unique_path(dir: &Path, stem: &str, ext: &str) -> PathBuf {
    let first = dir.join(format!("{stem}.{ext}"));
    if !first.exists() {
        return first;
    }
    let mut last = first;
    for n in 2..=MAX_SUFFIX {
        last = dir.join(format!("{stem}-{n}.{ext}"));
        if !last.exists() {
            break;
        }
    }
    last
}

/// An `f32` as a C# float literal: the shortest decimal that reads back as the same value,
/// then `f` (`0.8f`, `1f`).
fn cs_float(x: f32) -> String {
    format!("{x}f")
}

/// The deformation table as the game's source writes it (the lines the seed document quotes),
/// one entry a line in table order:
///
/// ```text
/// { new Vector2(x:1, y:2), new CornerDeformationIntensities(0.8f, closerBoneIntensity: 0.3f, furtherBoneIntensity: 0.375f) },
/// ```
///
/// `Vector2(x, y)` is the entry's key `(min, max)`, as the seed gives it for corner position
/// (2, 1).
pub fn game_table_text(c: &CubeGridDeformationConfiguration) -> String {
    let mut out = String::new();
    for e in &c.corner_deformation_intensities {
        let i = &e.intensities;
        out.push_str(&format!(
            "{{ new Vector2(x:{}, y:{}), new CornerDeformationIntensities({}, closerBoneIntensity: \
             {}, furtherBoneIntensity: {}) }},\n",
            e.offset.0,
            e.offset.1,
            cs_float(i.corner_bone_intensity),
            cs_float(i.closer_bone_intensity),
            cs_float(i.further_bone_intensity)
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seeds_entry_comes_out_as_the_seed_writes_it() {
        // The shipped table's entry (1, 2) is the seed's: 0.8, 0.3, 0.375.
        let text = game_table_text(&CubeGridDeformationConfiguration::default());
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 10);
        assert_eq!(
            lines[5],
            "{ new Vector2(x:1, y:2), new CornerDeformationIntensities(0.8f, closerBoneIntensity: \
             0.3f, furtherBoneIntensity: 0.375f) },"
        );
        // (3, 3): 0.979, 1.0, 1.0; a whole number is `1f`.
        assert_eq!(
            lines[9],
            "{ new Vector2(x:3, y:3), new CornerDeformationIntensities(0.979f, closerBoneIntensity: \
             1f, furtherBoneIntensity: 1f) },"
        );
    }

    #[test]
    fn a_taken_name_moves_on_to_the_next_free_number() {
        let dir = std::env::temp_dir().join(format!("dentlab-unique-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(unique_path(&dir, "shot", "png"), dir.join("shot.png"));
        std::fs::write(dir.join("shot.png"), b"1").unwrap();
        assert_eq!(unique_path(&dir, "shot", "png"), dir.join("shot-2.png"));
        std::fs::write(dir.join("shot-2.png"), b"2").unwrap();
        assert_eq!(unique_path(&dir, "shot", "png"), dir.join("shot-3.png"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
