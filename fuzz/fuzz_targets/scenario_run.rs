//! Fuzzes the runtime: the bytes choose a small scenario (a few blocks, a few ticks, events
//! and mid-run configuration changes whose numbers are drawn from edge cases — huge, tiny,
//! negative, infinite, NaN — or raw bits), written as scenario text and loaded through the
//! real loader. Whatever validates is built and run: every tick must finish in bounded time
//! and memory (libFuzzer's `-timeout` turns a slow input into a finding), without a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::fmt::Write;
use std::path::Path;

/// Reads the fuzzer's bytes as choices; zeros once they run out.
struct Choices<'a>(&'a [u8]);

impl Choices<'_> {
    fn byte(&mut self) -> u8 {
        let (b, rest) = self.0.split_first().map_or((0, &[][..]), |(b, r)| (*b, r));
        self.0 = rest;
        b
    }
    fn below(&mut self, n: u8) -> u8 {
        self.byte() % n
    }
    fn int(&mut self, lo: i32, hi: i32) -> i32 {
        let span = (hi - lo + 1) as u32;
        lo + (u32::from(self.byte()) | (u32::from(self.byte()) << 8)) as i32 % span as i32
    }
    /// A number that is usually an edge case.
    fn num(&mut self) -> String {
        const EDGES: [&str; 24] = [
            "0.0", "-0.0", "1.0", "-1.0", "0.5", "2.0", "10.0", "100.0", "300.0", "1000.0",
            "1000.001", "1e4", "1e5", "1e6", "1e9", "1e30", "-1e30", "3.4e38", "1e-30", "1e-45",
            "inf", "-inf", "NaN", "0.25",
        ];
        let pick = self.byte();
        if pick < 200 {
            EDGES[pick as usize % EDGES.len()].to_string()
        } else {
            let bits = u32::from_le_bytes([self.byte(), self.byte(), self.byte(), self.byte()]);
            let v = f32::from_bits(bits);
            if v.is_nan() {
                "NaN".into()
            } else if v.is_infinite() {
                if v > 0.0 { "inf".into() } else { "-inf".into() }
            } else {
                format!("{v:e}")
            }
        }
    }
    fn metres(&mut self) -> String {
        format!("({}, {}, {})", self.num(), self.num(), self.num())
    }
    fn cell(&mut self) -> String {
        format!("({}, {}, {})", self.int(-8, 24), self.int(-8, 24), self.int(-8, 24))
    }
    fn falloff(&mut self) -> String {
        match self.below(5) {
            0 => "Linear".into(),
            1 => "Smoothstep".into(),
            2 => "Quadratic".into(),
            3 => format!("InverseSquare(min_radius_m: {})", self.num()),
            _ => format!("Curve([(0.0, 1.0), ({}, {}), (1.0, 0.0)])", self.num(), self.num()),
        }
    }
}

const SIZES: [&str; 4] = ["0.25", "0.5", "1.0", "2.5"];
const KINDS: [&str; 2] = ["light_armor", "heavy_armor"];

fn config_change(c: &mut Choices) -> String {
    match c.below(4) {
        0 => format!(
            "bone_deformation: Some((max_bone_offset_m: {}, min_bone_gap_m: {}))",
            c.num(),
            c.num()
        ),
        // The missile's warhead names `missile_warhead`: a section replacing the types keeps it.
        1 => format!(
            "explosion: Some((types: [(name: \"warhead\", radius_m: {}, damage: {}, \
             deformation_intensity: {}, falloff: {}), (name: \"missile_warhead\", radius_m: {}, \
             damage: {}, deformation_intensity: {})]))",
            c.num(),
            c.num(),
            c.num(),
            c.falloff(),
            c.num(),
            c.num(),
            c.num()
        ),
        2 => format!(
            "projectiles: Some((definitions: [(name: \"small_caliber\", damage: {}, speed_mps: {}, \
             deformation_coefficient: {}, soft_radius_m: {}, max_range_m: {}), (name: \"missile\", \
             damage: {}, speed_mps: {}, deformation_coefficient: {}, soft_radius_m: {}, \
             max_range_m: {}, warhead: Some((explosion: \"missile_warhead\", fuse: {})))]))",
            c.num(),
            c.num(),
            c.num(),
            c.num(),
            c.num(),
            c.num(),
            c.num(),
            c.num(),
            c.num(),
            c.num(),
            match c.below(3) {
                0 => "Impact".to_string(),
                1 => format!("Distance({})", c.num()),
                _ => "EndOfRange".to_string(),
            }
        ),
        _ => format!(
            "grid_impact_damage_settings: Some((cosmetic_radius_m: {}, cosmetic_max: {}))",
            c.num(),
            c.num()
        ),
    }
}

fn event(c: &mut Choices) -> String {
    match c.below(10) {
        0 => format!("DestroyByDamage(cell: {})", c.cell()),
        1 => format!("Damage(cell: {}, amount: {})", c.cell(), c.num()),
        2 => format!("Grind(cell: {}, amount: {})", c.cell(), c.num()),
        3 => format!("Repair(cell: {}, fraction: {})", c.cell(), c.num()),
        4 => format!(
            "Explosion(at: {}, kind: \"warhead\", radius_m: Some({}), damage: Some({}), \
             deformation_intensity: Some({}), falloff: Some({}))",
            c.metres(),
            c.num(),
            c.num(),
            c.num(),
            c.falloff()
        ),
        5 => format!(
            "Fire(from: {}, direction: {}, kind: {:?}, speed_mps: Some({}))",
            c.metres(),
            c.metres(),
            if c.below(2) == 0 { "small_caliber" } else { "missile" },
            c.num()
        ),
        6 => format!("Impact(at: {}, normal: {}, impulse: {})", c.metres(), c.metres(), c.num()),
        7 => format!(
            "Throw(from: {}, velocity: {}, mass_kg: {}, radius_m: {}, restitution: {})",
            c.metres(),
            c.metres(),
            c.num(),
            c.num(),
            c.num()
        ),
        8 => format!("Configure(config: ({}))", config_change(c)),
        _ => format!("Remove(cell: {})", c.cell()),
    }
}

fn scenario_text(c: &mut Choices) -> String {
    let mut s = String::from("(name: \"fuzz\", seed: ");
    let _ = write!(s, "{}, grids: [(blocks: [", c.byte());
    for _ in 0..1 + c.below(3) {
        let (kind, size) = (KINDS[c.below(2) as usize], SIZES[c.below(4) as usize]);
        let _ = write!(
            s,
            "Fill(kind: \"{kind}\", size: {size}, from: {}, count: ({}, {}, {})), ",
            c.cell(),
            1 + c.below(4),
            1 + c.below(4),
            1 + c.below(3)
        );
    }
    let ticks = 1 + c.below(6);
    s.push_str("])], events: [");
    let mut tick = 0;
    for _ in 0..c.below(6) {
        tick = (tick + c.below(2)).min(ticks - 1);
        let _ = write!(s, "(tick: {tick}, event: {}), ", event(c));
    }
    let _ = write!(s, "], ticks: {ticks})");
    s
}

fuzz_target!(|data: &[u8]| {
    let text = scenario_text(&mut Choices(data));
    // Overlapping blocks (two fills) are refused when the blocks are placed, with their paths.
    if let Ok(loaded) = dentlab::scenario::parse_scenario(Path::new("fuzz.ron"), &text)
        && let Ok(mut built) = dentlab::scenario::build_simulation(&loaded, None)
    {
        built.run(loaded.scenario.ticks, |_, sim| {
            let _ = sim.state_hash();
        });
    }
});
