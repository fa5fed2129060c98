//! The limits on every value that enters a simulation, and one check per kind of value.
//!
//! Scenario files, configuration files, replay and journal lines, the sandbox's tools and the
//! command line all check their values with these functions, so a value means the same and is
//! bounded the same whichever way it comes in. Each check appends a [`FieldIssue`] (the field
//! path it is given, and what was expected) to a list and returns whether the value passed;
//! `docs/limits.md` lists every limit in one table.

use crate::block::BlockSize;
use crate::config::FieldIssue;
use crate::falloff::Falloff;

/// Cell coordinates must lie within ±this (2²⁰ cells of 0.25 m: ±262 km).
pub const MAX_COORD: i32 = 1 << 20;
/// Positions and vectors in metres must lie within ±this on each axis (1000 km).
pub const MAX_POSITION_M: f32 = 1_000_000.0;
/// The largest explosion radius, metres.
pub const MAX_EXPLOSION_RADIUS_M: f32 = 1000.0;
/// The largest dent radius of a projectile (`soft_radius_m`) or a light impact
/// (`cosmetic_radius_m`), metres, and the largest `InverseSquare` core radius.
pub const MAX_DENT_RADIUS_M: f32 = 100.0;
/// The fastest projectile, m/s.
pub const MAX_SPEED_MPS: f32 = 100_000.0;
/// The farthest a projectile may fly before it despawns, metres.
pub const MAX_RANGE_M: f32 = MAX_POSITION_M;
/// The fastest thrown body, m/s.
pub const MAX_THROW_SPEED_MPS: f32 = 10_000.0;
/// The largest thrown body's radius, metres (contact tests scan the cells around it).
pub const MAX_THROW_RADIUS_M: f32 = 5.0;
/// The heaviest thrown body, kg.
pub const MAX_MASS_KG: f32 = 1e9;
/// The largest amount of damage, grinding or integrity.
pub const MAX_AMOUNT: f32 = 1e9;
/// The largest impulse, N·s (events and the light-impact thresholds).
pub const MAX_IMPULSE_NS: f32 = 1e9;
/// The largest damage per N·s of impulse.
pub const MAX_DAMAGE_PER_IMPULSE: f32 = 1e6;
/// The largest `MaxBoneOffset`, metres.
pub const MAX_BONE_OFFSET_M: f32 = 10.0;
/// The calibration block size, metres: from this up to [`MAX_CALIBRATION_BLOCK_M`].
pub const MIN_CALIBRATION_BLOCK_M: f32 = 0.01;
/// The largest calibration block size, metres.
pub const MAX_CALIBRATION_BLOCK_M: f32 = 100.0;
/// The largest block deformation ratio (how much more than the standard an impact dents).
pub const MAX_DEFORMATION_RATIO: f32 = 100.0;
/// The most points of a `Curve` falloff.
pub const MAX_CURVE_POINTS: usize = 256;
/// The most entries of each configuration list (explosion types, projectile types, block
/// types).
pub const MAX_TYPES: usize = 256;
/// The most blocks a scenario may place.
pub const MAX_BLOCKS: u64 = 2_000_000;
/// The most bytes of cell occupancy a scenario's blocks may need, over all its grids, as
/// [`block_occupancy_bytes`] sizes them (scenario validation), and the most a grid's
/// occupancy may hold, as [`crate::grid::BlockGrid`] counts its chunks (the grid refuses a
/// block that would take it further): 512 MiB, about 381,000 blocks of 2.5 m (smaller blocks
/// meet [`MAX_BLOCKS`] first: 2 M blocks of 1 m need 240 MB).
pub const MAX_OCCUPANCY_BYTES: u64 = 1 << 29;
/// The most grids a scenario may have.
pub const MAX_GRIDS: usize = 1024;
/// The most chunk-index slots all grids' cell occupancy may span together (16³ cells a
/// chunk, over the box of each grid's blocks; 4 bytes a slot: 256 MiB), so that a few blocks
/// spread far apart, in each of many grids, cannot reserve gigabytes of index.
pub const MAX_INDEX_SLOTS: u64 = 1 << 26;
/// The most timeline events a scenario may have.
pub const MAX_EVENTS: usize = 1_000_000;
/// The most `Configure` events a scenario may have (each one is validated whole).
pub const MAX_CONFIGURE_EVENTS: usize = 10_000;
/// The most expectations a scenario may have.
pub const MAX_EXPECTATIONS: usize = 100_000;
/// The most ticks a run may last (a scenario's `ticks`, `--ticks`).
pub const MAX_TICKS: u64 = 10_000_000;
/// The most seeds one `dentlab sweep` runs.
pub const MAX_SWEEP_SEEDS: u64 = 1_000_000;

/// The most stored bone chunks (8³ bones, 18 KiB with their attribution) a snapshot may
/// restore, over all its grids: 2¹⁶ chunks, 33.5 M bones, about 1.2 GiB in memory.
pub const MAX_SNAPSHOT_BONE_CHUNKS: u64 = 1 << 16;
/// The most bytes a snapshot's payload may hold once decompressed (1 GiB).
pub const MAX_SNAPSHOT_PAYLOAD_BYTES: u64 = 1 << 30;

/// Bytes of cell occupancy one block of `size` needs, packed among others: its cells at one
/// byte each for 1 m and 2.5 m blocks (a 16³ chunk meets at most 125 of them, so its cells
/// index a short list of blocks) and four bytes each for 0.25 m and 0.5 m blocks (a chunk of
/// them may hold more than 255 blocks, and then stores a 4-byte slot a cell); three bits a
/// cell of occupancy rows; four bytes for its entry in each of the (up to 8) chunks' lists.
///
/// 2.5 m: 1000 · 1 + 1000 · 3 / 8 + 8 · 4 = 1407 bytes; 0.25 m: 4 + 1 (3 bits, rounded up)
/// + 32 = 37 bytes.
pub const fn block_occupancy_bytes(size: BlockSize) -> u64 {
    let n = size.cells() as u64;
    let cells = n * n * n;
    let per_cell = match size {
        BlockSize::Quarter | BlockSize::Half => 4,
        BlockSize::One | BlockSize::TwoAndHalf => 1,
    };
    cells * per_cell + (cells * 3).div_ceil(8) + 8 * 4
}

fn push(issues: &mut Vec<FieldIssue>, path: &str, message: String) -> bool {
    issues.push(FieldIssue { path: path.to_string(), message });
    false
}

/// `path.field`, or `field` alone when `path` is empty.
pub fn join(path: &str, field: &str) -> String {
    if path.is_empty() { field.to_string() } else { format!("{path}.{field}") }
}

/// A finite number in `lo..=hi` (what every bounded check below is made of).
pub fn in_range(issues: &mut Vec<FieldIssue>, path: &str, x: f32, lo: f32, hi: f32) -> bool {
    if x.is_finite() && (lo..=hi).contains(&x) {
        return true;
    }
    push(issues, path, format!("{x:?} must be a finite number in [{lo}, {hi}]"))
}

/// A finite number in `(0, hi]`.
pub fn positive_up_to(issues: &mut Vec<FieldIssue>, path: &str, x: f32, hi: f32) -> bool {
    if x.is_finite() && x > 0.0 && x <= hi {
        return true;
    }
    push(issues, path, format!("{x:?} must be a finite number in (0, {hi}]"))
}

/// A cell: each coordinate within ±[`MAX_COORD`] (no `abs()`: `i32::MIN` is refused too).
pub fn cell(issues: &mut Vec<FieldIssue>, path: &str, c: [i32; 3]) -> bool {
    if c.iter().all(|v| (-MAX_COORD..=MAX_COORD).contains(v)) {
        return true;
    }
    push(
        issues,
        path,
        format!("({}, {}, {}) must be within ±{MAX_COORD} cells on each axis", c[0], c[1], c[2]),
    )
}

/// A position or vector in metres: finite, within ±[`MAX_POSITION_M`] on each axis.
pub fn metres(issues: &mut Vec<FieldIssue>, path: &str, m: [f32; 3]) -> bool {
    if m.iter().all(|v| v.is_finite() && (-MAX_POSITION_M..=MAX_POSITION_M).contains(v)) {
        return true;
    }
    push(
        issues,
        path,
        format!(
            "({:?}, {:?}, {:?}) must be finite and within ±{MAX_POSITION_M} m (1000 km) on each axis",
            m[0], m[1], m[2]
        ),
    )
}

/// A direction: like [`metres`], and not zero (its length at least 1e-6).
pub fn direction(issues: &mut Vec<FieldIssue>, path: &str, d: [f32; 3]) -> bool {
    if !metres(issues, path, d) {
        return false;
    }
    if length(d) >= 1e-6 {
        return true;
    }
    push(issues, path, format!("({:?}, {:?}, {:?}) must not be zero", d[0], d[1], d[2]))
}

/// A unit vector (an impact's surface normal as the simulation takes it): length 1 ± 0.001.
pub fn unit_vector(issues: &mut Vec<FieldIssue>, path: &str, d: [f32; 3]) -> bool {
    if !metres(issues, path, d) {
        return false;
    }
    if (length(d) - 1.0).abs() <= 1e-3 {
        return true;
    }
    push(issues, path, format!("({:?}, {:?}, {:?}) must have length 1", d[0], d[1], d[2]))
}

/// Length in `f64`, so that large components cannot overflow.
fn length(d: [f32; 3]) -> f64 {
    d.iter().map(|&v| f64::from(v) * f64::from(v)).sum::<f64>().sqrt()
}

/// A fraction, intensity or coefficient: finite, in `[0, 1]`.
pub fn unit(issues: &mut Vec<FieldIssue>, path: &str, x: f32) -> bool {
    if x.is_finite() && (0.0..=1.0).contains(&x) {
        return true;
    }
    push(issues, path, format!("{x:?} must be a finite number in [0, 1]"))
}

/// An amount of damage, grinding or integrity: finite, in `[0, MAX_AMOUNT]`.
pub fn amount(issues: &mut Vec<FieldIssue>, path: &str, x: f32) -> bool {
    in_range(issues, path, x, 0.0, MAX_AMOUNT)
}

/// A block type's integrity: finite, in `(0, MAX_AMOUNT]`.
pub fn integrity(issues: &mut Vec<FieldIssue>, path: &str, x: f32) -> bool {
    positive_up_to(issues, path, x, MAX_AMOUNT)
}

/// An impulse in N·s: finite, in `[0, MAX_IMPULSE_NS]`.
pub fn impulse(issues: &mut Vec<FieldIssue>, path: &str, x: f32) -> bool {
    in_range(issues, path, x, 0.0, MAX_IMPULSE_NS)
}

/// A mass in kg: finite, in `(0, MAX_MASS_KG]`.
pub fn mass(issues: &mut Vec<FieldIssue>, path: &str, x: f32) -> bool {
    positive_up_to(issues, path, x, MAX_MASS_KG)
}

/// An explosion radius in metres: in `(0, MAX_EXPLOSION_RADIUS_M]`.
pub fn explosion_radius(issues: &mut Vec<FieldIssue>, path: &str, r: f32) -> bool {
    positive_up_to(issues, path, r, MAX_EXPLOSION_RADIUS_M)
}

/// A dent radius in metres (a projectile's `soft_radius_m`, a light impact's
/// `cosmetic_radius_m`): in `(0, MAX_DENT_RADIUS_M]`.
pub fn dent_radius(issues: &mut Vec<FieldIssue>, path: &str, r: f32) -> bool {
    positive_up_to(issues, path, r, MAX_DENT_RADIUS_M)
}

/// A projectile speed in m/s: in `(0, MAX_SPEED_MPS]`.
pub fn speed(issues: &mut Vec<FieldIssue>, path: &str, v: f32) -> bool {
    positive_up_to(issues, path, v, MAX_SPEED_MPS)
}

/// A projectile's range in metres: in `(0, MAX_RANGE_M]`.
pub fn range(issues: &mut Vec<FieldIssue>, path: &str, m: f32) -> bool {
    positive_up_to(issues, path, m, MAX_RANGE_M)
}

/// A thrown body's velocity: finite, at most [`MAX_THROW_SPEED_MPS`] long.
pub fn throw_velocity(issues: &mut Vec<FieldIssue>, path: &str, v: [f32; 3]) -> bool {
    if v.iter().all(|c| c.is_finite()) && length(v) <= f64::from(MAX_THROW_SPEED_MPS) {
        return true;
    }
    push(
        issues,
        path,
        format!(
            "({:?}, {:?}, {:?}) must be finite and at most {MAX_THROW_SPEED_MPS} m/s (10 km/s) long",
            v[0], v[1], v[2]
        ),
    )
}

/// A thrown body's radius in metres: in `(0, MAX_THROW_RADIUS_M]`.
pub fn throw_radius(issues: &mut Vec<FieldIssue>, path: &str, r: f32) -> bool {
    positive_up_to(issues, path, r, MAX_THROW_RADIUS_M)
}

/// A number of ticks: at most [`MAX_TICKS`].
pub fn ticks(issues: &mut Vec<FieldIssue>, path: &str, n: u64) -> bool {
    if n <= MAX_TICKS {
        return true;
    }
    push(issues, path, format!("{n} is over the limit of {MAX_TICKS} ticks"))
}

/// A list of at most `max` entries.
pub fn count(issues: &mut Vec<FieldIssue>, path: &str, n: usize, max: usize) -> bool {
    if n <= max {
        return true;
    }
    push(issues, path, format!("{n} entries is over the limit of {max}"))
}

/// A falloff: its own rules ([`Falloff::problems`]), an `InverseSquare` core within
/// [`MAX_DENT_RADIUS_M`] and a `Curve` of at most [`MAX_CURVE_POINTS`] points.
pub fn falloff(issues: &mut Vec<FieldIssue>, path: &str, f: &Falloff) -> bool {
    let before = issues.len();
    match f {
        Falloff::Curve(points) if points.len() > MAX_CURVE_POINTS => {
            push(
                issues,
                path,
                format!("{} curve points is over the limit of {MAX_CURVE_POINTS}", points.len()),
            );
            return false;
        }
        Falloff::InverseSquare { min_radius_m } if min_radius_m.is_finite() => {
            in_range(issues, &join(path, "min_radius_m"), *min_radius_m, 0.0, MAX_DENT_RADIUS_M);
        }
        _ => {}
    }
    for m in f.problems() {
        push(issues, path, m);
    }
    issues.len() == before
}

/// A block spec's extent: `count` blocks of `cells` cells along each axis from `from`, each
/// count not negative, the product (the blocks it iterates over) counted in checked `u64`
/// and at most [`MAX_BLOCKS`], and every cell it covers within ±[`MAX_COORD`]. Returns the
/// number of blocks, `None` after pushing the problem.
pub fn extent(
    issues: &mut Vec<FieldIssue>,
    path: &str,
    from: [i32; 3],
    counts: &[(usize, i32)],
    cells: i32,
) -> Option<u64> {
    let count_path = join(path, "count");
    if counts.iter().any(|&(_, n)| n < 0) {
        let shown: Vec<String> = counts.iter().map(|(_, n)| n.to_string()).collect();
        push(issues, &count_path, format!("({}) must not be negative", shown.join(", ")));
        return None;
    }
    let product = counts.iter().try_fold(1u64, |acc, &(_, n)| acc.checked_mul(n as u64));
    let Some(product) = product.filter(|&p| p <= MAX_BLOCKS) else {
        let shown = product.map_or("more than 2^64".to_string(), |p| p.to_string());
        push(issues, &count_path, format!("{shown} blocks is over the limit of {MAX_BLOCKS}"));
        return None;
    };
    if product > 0 {
        // The last cell covered along each counted axis: from + count · cells − 1.
        for &(axis, n) in counts {
            let last = i64::from(from[axis]) + i64::from(n) * i64::from(cells) - 1;
            if last > i64::from(MAX_COORD) {
                let axis_name = ["x", "y", "z"][axis];
                push(
                    issues,
                    &count_path,
                    format!(
                        "{n} blocks of {cells} cells from {} end at cell {last} along {axis_name}, \
                         beyond {MAX_COORD}",
                        from[axis]
                    ),
                );
                return None;
            }
        }
    }
    Some(product)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paths(issues: &[FieldIssue]) -> Vec<&str> {
        issues.iter().map(|i| i.path.as_str()).collect()
    }

    #[test]
    fn cells_are_refused_beyond_max_coord_including_i32_min() {
        let mut v = Vec::new();
        assert!(cell(&mut v, "a", [0, -1_048_576, 1_048_576]));
        assert!(!cell(&mut v, "b", [i32::MIN, 0, 0]));
        assert!(!cell(&mut v, "c", [0, 1_048_577, 0]));
        assert!(!cell(&mut v, "d", [0, 0, -1_048_577]));
        assert_eq!(paths(&v), ["b", "c", "d"]);
        assert_eq!(v[0].message, "(-2147483648, 0, 0) must be within ±1048576 cells on each axis");
    }

    #[test]
    fn metres_are_finite_and_within_1000_km() {
        let mut v = Vec::new();
        assert!(metres(&mut v, "a", [1e6, -1e6, 0.0]));
        assert!(!metres(&mut v, "b", [1.000_001e6, 0.0, 0.0]));
        assert!(!metres(&mut v, "c", [f32::NAN, 0.0, 0.0]));
        assert!(!metres(&mut v, "d", [0.0, f32::INFINITY, 0.0]));
        assert!(!metres(&mut v, "e", [0.0, 0.0, f32::NEG_INFINITY]));
        assert_eq!(paths(&v), ["b", "c", "d", "e"]);
    }

    #[test]
    fn directions_must_not_be_zero_and_normals_must_be_unit() {
        let mut v = Vec::new();
        assert!(direction(&mut v, "a", [0.0, 0.0, 2.0]));
        assert!(!direction(&mut v, "b", [0.0, 0.0, 0.0]));
        assert!(!direction(&mut v, "c", [1e-40, 0.0, 0.0]));
        assert!(unit_vector(&mut v, "d", [0.0, 0.6, 0.8]));
        assert!(!unit_vector(&mut v, "e", [0.0, 0.0, 2.0]));
        assert_eq!(paths(&v), ["b", "c", "e"]);
    }

    #[test]
    fn amounts_are_not_negative_and_bounded() {
        let mut v = Vec::new();
        assert!(amount(&mut v, "a", 0.0));
        assert!(amount(&mut v, "b", 1e9));
        assert!(!amount(&mut v, "c", -1e30));
        assert!(!amount(&mut v, "d", -0.5));
        assert!(!amount(&mut v, "e", 2e9));
        assert!(!amount(&mut v, "f", f32::NAN));
        assert_eq!(paths(&v), ["c", "d", "e", "f"]);
        assert_eq!(v[0].message, "-1e30 must be a finite number in [0, 1000000000]");
    }

    #[test]
    fn radii_and_speeds_have_their_documented_ranges() {
        let mut v = Vec::new();
        assert!(explosion_radius(&mut v, "a", 1000.0));
        assert!(!explosion_radius(&mut v, "b", 1000.5));
        assert!(!explosion_radius(&mut v, "c", 0.0));
        assert!(!explosion_radius(&mut v, "d", 1e30));
        assert!(!explosion_radius(&mut v, "e", f32::INFINITY));
        assert!(speed(&mut v, "f", 100_000.0));
        assert!(!speed(&mut v, "g", 1e9));
        assert!(!speed(&mut v, "h", f32::NAN));
        assert!(!speed(&mut v, "i", -1.0));
        assert!(dent_radius(&mut v, "j", 100.0));
        assert!(!dent_radius(&mut v, "k", 101.0));
        assert!(throw_radius(&mut v, "l", 5.0));
        assert!(!throw_radius(&mut v, "m", 1000.0));
        assert!(throw_velocity(&mut v, "n", [6000.0, 8000.0, 0.0]));
        assert!(!throw_velocity(&mut v, "o", [6000.0, 8001.0, 0.0]));
        assert!(!throw_velocity(&mut v, "p", [1e30, 1e30, 1e30]));
        assert!(!throw_velocity(&mut v, "q", [f32::NAN, 0.0, 0.0]));
        assert!(mass(&mut v, "r", 1e9));
        assert!(!mass(&mut v, "s", 0.0));
        assert!(impulse(&mut v, "t", 0.0));
        assert!(!impulse(&mut v, "u", -1.0));
        assert!(unit(&mut v, "v", 1.0));
        assert!(!unit(&mut v, "w", 1.01));
        assert_eq!(
            paths(&v),
            ["b", "c", "d", "e", "g", "h", "i", "k", "m", "o", "p", "q", "s", "u", "w"]
        );
    }

    #[test]
    fn ticks_stop_at_ten_million() {
        let mut v = Vec::new();
        assert!(ticks(&mut v, "a", 10_000_000));
        assert!(!ticks(&mut v, "b", 10_000_001));
        assert!(!ticks(&mut v, "c", 1_000_000_000_000));
        assert_eq!(paths(&v), ["b", "c"]);
        assert_eq!(v[1].message, "1000000000000 is over the limit of 10000000 ticks");
    }

    #[test]
    fn extents_count_in_checked_u64_and_keep_their_last_cell_in_range() {
        let mut v = Vec::new();
        assert_eq!(extent(&mut v, "a", [0, 0, 0], &[(0, 3), (1, 4), (2, 5)], 4), Some(60));
        assert_eq!(extent(&mut v, "a", [0, 0, 0], &[(0, 0), (1, i32::MAX)], 4), Some(0));
        // 2^31-1 cubed overflows 64 bits.
        let big = [(0, i32::MAX), (1, i32::MAX), (2, i32::MAX)];
        assert_eq!(extent(&mut v, "b", [0, 0, 0], &big, 1), None);
        assert_eq!(extent(&mut v, "b2", [0, 0, 0], &[(0, 2000), (1, 2000), (2, 2000)], 1), None);
        assert_eq!(extent(&mut v, "c", [0, 0, 0], &[(0, -1)], 1), None);
        // 1048576 - 3 + 1·4 - 1 = 1048576: the last cell is in; one more is out.
        assert_eq!(extent(&mut v, "d", [1_048_573, 0, 0], &[(0, 1)], 4), Some(1));
        assert_eq!(extent(&mut v, "e", [1_048_574, 0, 0], &[(0, 1)], 4), None);
        assert_eq!(paths(&v), ["b.count", "b2.count", "c.count", "e.count"]);
        assert_eq!(v[0].message, "more than 2^64 blocks is over the limit of 2000000");
        assert_eq!(v[1].message, "8000000000 blocks is over the limit of 2000000");
        assert_eq!(v[2].message, "(-1) must not be negative");
        assert_eq!(
            v[3].message,
            "1 blocks of 4 cells from 1048574 end at cell 1048577 along x, beyond 1048576"
        );
    }

    #[test]
    fn falloffs_are_checked_with_a_point_limit() {
        let mut v = Vec::new();
        assert!(falloff(&mut v, "a", &Falloff::Linear));
        let many = (0..300).map(|i| (i as f32 / 299.0, 1.0 - i as f32 / 299.0)).collect();
        assert!(!falloff(&mut v, "b", &Falloff::Curve(many)));
        assert!(!falloff(&mut v, "c", &Falloff::InverseSquare { min_radius_m: 1e30 }));
        assert!(!falloff(&mut v, "d", &Falloff::InverseSquare { min_radius_m: f32::NAN }));
        assert_eq!(paths(&v), ["b", "c.min_radius_m", "d"]);
    }

    #[test]
    fn join_leaves_an_empty_prefix_out() {
        assert_eq!(join("", "x"), "x");
        assert_eq!(join("events[2]", "x"), "events[2].x");
    }
}
