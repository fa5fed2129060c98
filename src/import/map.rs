//! The mapping file (RON): which dentlab block kind, and how many cubes, each blueprint
//! subtype becomes (docs/import.md; the default is `assets/blueprint_map.ron`).

use crate::scenario::{MAX_FILE_BYTES, ScenarioError, ron_options};
use dentlab_components::config::{FieldIssue, SimulationConfiguration};
use dentlab_components::{BlockDefinition, BlockSize};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The default map, as shipped.
pub const DEFAULT_MAP_TEXT: &str = include_str!("../../assets/blueprint_map.ron");
/// The most rules a map may hold.
pub const MAX_RULES: usize = 4096;
/// The most cubes a rule's block spans along one axis.
pub const MAX_RULE_CUBES: u32 = 32;

fn one_cube() -> (u32, u32, u32) {
    (1, 1, 1)
}

/// One rule: the subtypes it matches and what they become.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapRule {
    /// A subtype name, or a pattern where `*` stands for any run of characters
    /// (`*HeavyBlockArmor*`); matched against the whole name, case-sensitively.
    pub subtype: String,
    /// The dentlab block kind each of its cubes becomes (a `blocks` name of the
    /// configuration, or of this map's `kinds`).
    pub kind: String,
    /// Its size in cubes along its own x, y and z (the game's block axes: x right, y up, z
    /// backward), turned by each block's `BlockOrientation`. Default one cube.
    #[serde(default = "one_cube")]
    pub size: (u32, u32, u32),
    /// Whether the subtype is a shape other than a cube (a slope, a corner) imported as a
    /// full cube: the report lists it as approximated.
    #[serde(default)]
    pub approximate: bool,
}

/// A mapping file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlueprintMap {
    /// Block kinds the map's rules may name beyond the configuration's (each at a size);
    /// an imported scenario adds those of them the configuration lacks (by name and size).
    #[serde(default)]
    pub kinds: Vec<BlockDefinition>,
    /// The rules, the first that matches a subtype deciding it.
    pub rules: Vec<MapRule>,
    /// The kind of a subtype no rule matches: it becomes one cube of it.
    pub fallback: String,
}

/// Whether `name` matches `pattern` (`*` any run of characters, everything else itself).
/// Linear in the lengths times the number of `*` (names and patterns are short).
pub fn pattern_matches(pattern: &str, name: &str) -> bool {
    let (p, n) = (pattern.as_bytes(), name.as_bytes());
    let (mut pi, mut ni) = (0, 0);
    // The last `*` seen and where in `name` it started matching.
    let mut star: Option<(usize, usize)> = None;
    while ni < n.len() {
        if pi < p.len() && p[pi] == b'*' {
            star = Some((pi, ni));
            pi += 1;
        } else if pi < p.len() && p[pi] == n[ni] {
            pi += 1;
            ni += 1;
        } else if let Some((sp, sn)) = star {
            pi = sp + 1;
            ni = sn + 1;
            star = Some((sp, sn + 1));
        } else {
            return false;
        }
    }
    p[pi..].iter().all(|&c| c == b'*')
}

impl BlueprintMap {
    /// The default map (`assets/blueprint_map.ron`).
    pub fn default_map() -> Self {
        ron_options().from_str(DEFAULT_MAP_TEXT).expect("the shipped map parses")
    }

    /// Parses map text (`path` names it in errors): a syntax error as `file:line:column`.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ScenarioError> {
        ron_options().from_str(text).map_err(|e| ScenarioError::Syntax {
            path: path.to_path_buf(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
    }

    /// Reads a map file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = crate::scenario::read_text_file(path, MAX_FILE_BYTES)?;
        Self::parse(path, &text)
    }

    /// The index of the first rule matching `subtype`, if any.
    pub fn rule_for(&self, subtype: &str) -> Option<usize> {
        self.rules.iter().position(|r| pattern_matches(&r.subtype, subtype))
    }

    /// `config` with the map's kinds it lacks (by name and size) added at its end.
    pub fn extend_config(&self, config: &SimulationConfiguration) -> SimulationConfiguration {
        let mut out = config.clone();
        for k in &self.kinds {
            if out.block_kind(&k.name, k.size).is_none() {
                out.blocks.push(k.clone());
            }
        }
        out
    }

    /// Every problem of the map under `config` (extended with the map's kinds), each with
    /// its field path: every rule's kind and the fallback must exist at both grid sizes
    /// (2.5 m and 0.5 m), sizes are 1 to [`MAX_RULE_CUBES`] cubes, patterns are not empty.
    pub fn check(&self, config: &SimulationConfiguration) -> Vec<FieldIssue> {
        let mut issues = Vec::new();
        let mut push = |path: String, message: String| issues.push(FieldIssue { path, message });
        if self.rules.len() > MAX_RULES {
            push("rules".into(), format!("more than {MAX_RULES} rules"));
            return issues;
        }
        if self.kinds.len() > dentlab_components::limits::MAX_TYPES {
            let max = dentlab_components::limits::MAX_TYPES;
            push("kinds".into(), format!("more than {max} kinds"));
            return issues;
        }
        let config = self.extend_config(config);
        if let Err(e) = config.validate() {
            for i in e.0 {
                push(format!("kinds (as added to the configuration: {})", i.path), i.message);
            }
        }
        let has = |kind: &str, path: String, push: &mut dyn FnMut(String, String)| {
            for size in [BlockSize::TwoAndHalf, BlockSize::Half] {
                if config.block_kind(kind, size).is_none() {
                    push(
                        path.clone(),
                        format!(
                            "no block kind {kind:?} at {size} (a large grid's cubes are 2.5 m, a \
                             small grid's 0.5 m): name one of the configuration's blocks, or add \
                             it to the map's kinds"
                        ),
                    );
                }
            }
        };
        has(&self.fallback, "fallback".into(), &mut push);
        for (i, r) in self.rules.iter().enumerate() {
            if r.subtype.is_empty() || r.subtype.len() > super::sbc::MAX_NAME_BYTES {
                push(
                    format!("rules[{i}].subtype"),
                    format!("must be 1 to {} bytes", super::sbc::MAX_NAME_BYTES),
                );
            }
            has(&r.kind, format!("rules[{i}].kind"), &mut push);
            let (x, y, z) = r.size;
            if [x, y, z].iter().any(|&c| c == 0 || c > MAX_RULE_CUBES) {
                push(
                    format!("rules[{i}].size"),
                    format!("({x}, {y}, {z}): each must be 1 to {MAX_RULE_CUBES} cubes"),
                );
            }
        }
        issues
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_star_matches_any_run_and_the_rest_matches_itself() {
        assert!(pattern_matches("LargeBlockArmorBlock", "LargeBlockArmorBlock"));
        assert!(!pattern_matches("LargeBlockArmorBlock", "LargeBlockArmorBlock2"));
        assert!(pattern_matches("*Armor*", "LargeBlockArmorSlope"));
        assert!(pattern_matches("*HeavyBlockArmor*", "SmallHeavyBlockArmorCorner"));
        assert!(!pattern_matches("*HeavyBlockArmor*", "LargeBlockArmorCorner"));
        assert!(pattern_matches("Large*Thrust", "LargeBlockLargeHydrogenThrust"));
        assert!(!pattern_matches("Large*Thrust", "LargeBlockLargeHydrogenThrustX"));
        assert!(pattern_matches("*", ""));
        assert!(pattern_matches("a*b*c", "aXbYbZc"));
        assert!(!pattern_matches("a*b*c", "aXbYbZ"));
    }

    #[test]
    fn the_default_map_checks_under_the_standard_configuration() {
        let map = BlueprintMap::default_map();
        assert_eq!(map.check(&SimulationConfiguration::standard()), Vec::new());
    }
}
