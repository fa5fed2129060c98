//! Block models: OBJ files (through tobj) named per block type and size by a model map, fitted
//! to the block's box. Models change pictures only: nothing here reaches the simulation.
//!
//! A model is read once, fitted into the unit box `[0, 1]³` (z up), and kept as a triangle
//! list with a normal, texture coordinates and a colour per corner; [`super::model_split`]
//! cuts it at the bone lattice per block size and alignment.
//!
//! # What is read
//!
//! - Triangles and polygons (`f`); polygons are cut into fans from their first corner, which
//!   is right for convex polygons (triangulate non-convex ones when exporting). Points and
//!   lines (`f` with fewer than three corners, `l`) are not surfaces and are skipped.
//! - Several objects (`o`, `g`) and materials (`mtllib`, `usemtl`). A material's diffuse
//!   colour `Kd` is linear RGB, as OBJ intends, from 0 to 1 ([`ModelVertex::colour`]); its
//!   `map_Kd` image, resolved against the folder of the `.mtl` file that names it, becomes
//!   [`ModelTexture::Image`] (each image listed once in [`BlockModel::images`]). A material
//!   without `map_Kd` is [`ModelTexture::Plain`]; a triangle without a material is
//!   [`ModelTexture::BlockType`], coloured white.
//! - Normals (`vn`), normalised. Where an object has none they are computed: at each corner
//!   the area-weighted sum of the face normals of the object's triangles that have a corner at
//!   the same position, normalised, or the triangle's own face normal where that sum is zero.
//!   A zero normal in the file is replaced by the face normal.
//! - Texture coordinates (`vt`), flipped to `(u, 1 − v)` (textures are stored top row first).
//!   Where an object has none, each triangle is projected onto the unit box face its normal
//!   points at most nearly (the axis of the normal's largest component, the lowest axis on a
//!   tie), as the unit cube maps its faces: `(p[a + 1], 1 − p[a + 2])`, axes modulo 3.
//! - Each filled-in part is noted in [`BlockModel::notes`], and the fit applied.
//!
//! # The fit
//!
//! 1. Up: with [`Up::Y`] file `(x, y, z)` becomes `(x, −z, y)` (positions and normals).
//! 2. Then either the explicit [`ModelTransform`], `unit = p · scale + translate`, or the
//!    default fit: the axis-aligned bounding box of all the vertices of the model's triangles
//!    is scaled uniformly by `1 / (its largest edge)` and centred in `[0, 1]³`:
//!    `unit = (p − centre) / largest edge + (½, ½, ½)`.
//! 3. After either, every coordinate within [`SNAP_DISTANCE`] (1e-5) of 0 or 1 becomes exactly
//!    0 or 1, so faces on the block's box are exactly on it.
//! 4. A transformed model reaching outside `[−1e-4, 1 + 1e-4]³` ([`BOX_TOLERANCE`]) is an
//!    error, and so is a model whose bounding box has zero size.
//!
//! Triangles keep their winding (both [`Up`] choices are rotations and the scale is positive);
//! triangles of zero area (twice the area below [`DEGENERATE_TWICE_AREA`] in the unit box) are
//! dropped.
//!
//! # Limits
//!
//! An OBJ file of at most [`MAX_MODEL_FILE_BYTES`] (refused by its length, unread), a material
//! library of at most [`MAX_MATERIAL_FILE_BYTES`], at most [`MAX_MODEL_TRIANGLES`] triangles
//! once its polygons are cut (counted while reading, so a larger file stops early). Every bad
//! input is an [`AssetError`] naming the file, and the line where there is one.
//!
//! # The model map
//!
//! A RON file beside the configuration (not in it: models change pictures, never the
//! simulation or its hash), read by [`ModelSet::load`]:
//!
//! ```ron
//! (
//!     models: [
//!         (kind: "light_armor", obj: "models/light_armor.obj"),
//!         (kind: "heavy_armor", obj: "models/heavy_armor.obj", size: 2.5, up: Y),
//!         (kind: "rigid", obj: "models/rigid.obj",
//!          transform: (scale: 0.004, translate: (0.5, 0.5, 0.0))),
//!     ],
//! )
//! ```
//!
//! `obj` is relative to the map's folder; `size` (one of 0.25, 0.5, 1, 2.5; any size where
//! absent), `up` ([`Up`], `Z` where absent) and `transform` ([`ModelTransform`], the default
//! fit where absent) are optional. At most [`MAX_MAP_ENTRIES`] entries in a file of at most
//! [`MAX_MAP_FILE_BYTES`]; one entry per (type, size); entries naming the same file with the
//! same `up` and `transform` share one model.

use dentlab_components::BlockSize;
use glam::{DVec3, Vec2, Vec3};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};

use super::assets::AssetError;

/// Where a model has no normals, faces meeting at an angle up to 60° are smoothed together;
/// sharper edges stay hard (a box's 90° edges shade flat). This is cos 60°.
pub const COS_CREASE: f64 = 0.5;

/// Most triangles a model may have once its polygons are triangulated (a documented limit:
/// every block drawn with the model draws its triangles).
pub const MAX_MODEL_TRIANGLES: usize = 65_536;
/// Largest OBJ file read (checked before reading).
pub const MAX_MODEL_FILE_BYTES: u64 = 64 << 20;
/// Largest material library (`.mtl`) read (checked before reading).
pub const MAX_MATERIAL_FILE_BYTES: u64 = 4 << 20;
/// Largest model map read (checked before reading).
pub const MAX_MAP_FILE_BYTES: u64 = 1 << 20;
/// Most entries a model map may have.
pub const MAX_MAP_ENTRIES: usize = 256;
/// Fitted coordinates this close to 0 or 1 become exactly 0 or 1.
pub const SNAP_DISTANCE: f64 = 1e-5;
/// How far a transformed model may reach outside the unit box before it is refused.
pub const BOX_TOLERANCE: f64 = 1e-4;
/// Triangles whose doubled area in the unit box (`|(b − a) × (c − a)|`) is at most this are
/// dropped as degenerate.
pub const DEGENERATE_TWICE_AREA: f64 = 1e-12;

/// Where a triangle's texture comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelTexture {
    /// The block type's own texture (`textures/NAME.png`): a model without materials.
    BlockType,
    /// No texture: the material's diffuse colour alone.
    Plain,
    /// [`BlockModel::images`]`[i]`, times the material's diffuse colour.
    Image(usize),
}

/// One corner of a model triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelVertex {
    /// In the unit box `[0, 1]³`, z up (after the fit).
    pub position: Vec3,
    /// Unit normal (read, or computed where the file has none).
    pub normal: Vec3,
    /// Texture coordinates, v down the image (read, or a box projection where missing).
    pub uv: Vec2,
    /// Linear RGB diffuse colour of the material (white without one).
    pub colour: Vec3,
}

/// A model triangle, counter-clockwise seen from outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelTriangle {
    /// Its corners.
    pub corners: [ModelVertex; 3],
    /// Its texture.
    pub texture: ModelTexture,
}

/// Which way is up in the file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
pub enum Up {
    /// z up, as dentlab (the default).
    #[default]
    Z,
    /// y up (most modelling tools' OBJ export): file (x, y, z) is dentlab (x, −z, y).
    Y,
}

/// An explicit placement: `unit = file · scale + translate` (after [`Up`]), instead of the fit.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelTransform {
    /// Units of the file per unit box edge (e.g. 0.004 for a 2.5 m block modelled in cm).
    pub scale: f32,
    /// Added after scaling, in unit-box units.
    #[serde(default)]
    pub translate: [f32; 3],
}

impl ModelTransform {
    /// Why the transform cannot place a model (a scale that is not a positive number, a
    /// translation that is not finite), or `None`.
    fn problem(&self) -> Option<String> {
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Some(format!(
                "transform scale {} is not a positive number (expected file units per \
                 block edge, e.g. 0.004)",
                self.scale
            ));
        }
        if self.translate.iter().any(|t| !t.is_finite()) {
            return Some(format!(
                "transform translate {:?} is not three finite numbers",
                self.translate
            ));
        }
        None
    }
}

/// A model read from an OBJ file.
#[derive(Clone, Debug)]
pub struct BlockModel {
    /// The OBJ file.
    pub path: PathBuf,
    /// Its triangles, fitted to the unit box.
    pub triangles: Vec<ModelTriangle>,
    /// Texture image files its materials name (`map_Kd`), resolved against the folder of the
    /// material library that names them, each once.
    pub images: Vec<PathBuf>,
    /// What was filled in: "normals computed", "texture coordinates projected", the fit.
    pub notes: Vec<String>,
}

/// A model map: which model draws which block type, optionally per size.
#[derive(Clone, Debug)]
pub struct ModelSet {
    /// The map file.
    pub path: PathBuf,
    /// The models, in the map's order (one per distinct entry).
    pub models: Vec<BlockModel>,
    /// `(type name, size or any, model index)`, in the map's order.
    pub entries: Vec<(String, Option<BlockSize>, usize)>,
}

impl ModelSet {
    /// The model of a block type at a size: an entry for that size, else one for any size.
    pub fn model_of(&self, name: &str, size: BlockSize) -> Option<usize> {
        let exact = self.entries.iter().find(|(n, s, _)| n == name && *s == Some(size));
        let any = || self.entries.iter().find(|(n, s, _)| n == name && s.is_none());
        exact.or_else(any).map(|(_, _, m)| *m)
    }

    /// Reads a model map (see the module docs) and every model it names. A syntax error, an
    /// unknown field, a size that is not one of the four, a repeated (type, size), a bad
    /// transform: an error naming the map, the line and column, the entry and the field. A
    /// model that cannot be used: that model's own error, saying which entry named it.
    pub fn load(map: &Path) -> Result<ModelSet, AssetError> {
        let bytes = read_bounded(map, MAX_MAP_FILE_BYTES, "a model map", "a model map (RON)")?;
        let invalid = |why: String| AssetError::Invalid { path: map.to_path_buf(), why };
        let text = std::str::from_utf8(&bytes).map_err(|e| {
            invalid(format!(
                "byte {} is not UTF-8 text (expected a model map in RON)",
                e.valid_up_to()
            ))
        })?;
        let opts = crate::scenario::ron_options();
        let file: MapFile<'_> = opts.from_str(text).map_err(|e| {
            let p = e.span.start;
            invalid(format!(
                "line {}, column {}: {} (expected `(models: [(kind: \"NAME\", obj: \
                 \"FILE.obj\"), ...])`)",
                p.line, p.col, e.code
            ))
        })?;
        if file.models.len() > MAX_MAP_ENTRIES {
            return Err(invalid(format!(
                "{} entries, more than the {MAX_MAP_ENTRIES} a model map may have",
                file.models.len()
            )));
        }
        let dir = map.parent().unwrap_or(Path::new(""));
        let mut set = ModelSet { path: map.to_path_buf(), models: Vec::new(), entries: Vec::new() };
        // (file, up, transform) of each model, to share a model between entries.
        let mut keys: Vec<(PathBuf, Up, Option<ModelTransform>)> = Vec::new();
        // Where each entry starts (entry `j` is `set.entries[j]`), for repeats.
        let mut starts: Vec<(usize, usize)> = Vec::new();
        for (i, raw) in file.models.iter().enumerate() {
            let raw = raw.trim();
            let (line, col) = position_in(text, raw.get_ron());
            let entry: ModelEntry = opts.from_str(raw.get_ron()).map_err(|e| {
                let p = e.span.start;
                let (l, c) = if p.line <= 1 {
                    (line, col + p.col.saturating_sub(1))
                } else {
                    (line + p.line - 1, p.col)
                };
                invalid(format!("line {l}, column {c}: models[{i}]: {}", e.code))
            })?;
            let at = |field: &str, why: String| {
                invalid(format!("line {line}, column {col}: models[{i}]{field}: {why}"))
            };
            if entry.kind.trim().is_empty() {
                return Err(at(".kind", "empty (expected a block type name)".into()));
            }
            if entry.obj.as_os_str().is_empty() {
                return Err(at(".obj", "empty (expected an OBJ file)".into()));
            }
            if let Some(why) = entry.transform.as_ref().and_then(ModelTransform::problem) {
                return Err(at(".transform", why));
            }
            if let Some(j) =
                set.entries.iter().position(|(k, s, _)| *k == entry.kind && *s == entry.size)
            {
                let (l, c) = starts[j];
                let size = match entry.size {
                    Some(s) => s.to_string(),
                    None => "any size".to_string(),
                };
                return Err(at(
                    "",
                    format!(
                        "repeats models[{j}] (line {l}, column {c}): type {:?} at {size} \
                         (expected one entry per type and size)",
                        entry.kind
                    ),
                ));
            }
            starts.push((line, col));
            let obj = dir.join(&entry.obj);
            let key = (obj, entry.up, entry.transform);
            let model = match keys.iter().position(|k| *k == key) {
                Some(m) => m,
                None => {
                    let m = load_model(&key.0, entry.up, entry.transform)
                        .map_err(|e| named_by(e, i, map))?;
                    set.models.push(m);
                    keys.push(key);
                    set.models.len() - 1
                }
            };
            set.entries.push((entry.kind, entry.size, model));
        }
        Ok(set)
    }
}

/// The map file as first read: its entries kept as text, each parsed on its own so that its
/// errors can name it.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile<'a> {
    #[serde(borrow)]
    models: Vec<&'a ron::value::RawValue>,
}

/// One entry of the model map.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelEntry {
    kind: String,
    obj: PathBuf,
    #[serde(default)]
    size: Option<BlockSize>,
    #[serde(default)]
    up: Up,
    #[serde(default)]
    transform: Option<ModelTransform>,
}

/// Line and column (from 1) where `part`, a slice of `text`, starts; (1, 1) if it is not one.
fn position_in(text: &str, part: &str) -> (usize, usize) {
    let start = text.as_ptr() as usize;
    let at = part.as_ptr() as usize;
    if at < start || at > start + text.len() {
        return (1, 1);
    }
    let before = &text[..at - start];
    let line = 1 + before.matches('\n').count();
    let col = 1 + before.rsplit('\n').next().map_or(0, |l| l.chars().count());
    (line, col)
}

/// A model's error, saying which map entry named it.
fn named_by(e: AssetError, i: usize, map: &Path) -> AssetError {
    let by = |why: String| format!("{why} (the model of models[{i}] in {})", map.display());
    match e {
        AssetError::Load { path, why } => AssetError::Load { path, why: by(why) },
        AssetError::Invalid { path, why } => AssetError::Invalid { path, why: by(why) },
    }
}

/// Reads a whole file of at most `limit` bytes, refused by its length before reading; a
/// missing, unreadable, over-long or empty file is an error saying what was `expected`.
fn read_bounded(
    path: &Path,
    limit: u64,
    what: &str,
    expected: &str,
) -> Result<Vec<u8>, AssetError> {
    let load = |why: String| AssetError::Load { path: path.to_path_buf(), why };
    let io = |e: std::io::Error| {
        load(match e.kind() {
            std::io::ErrorKind::NotFound => format!("file not found (expected {expected})"),
            _ => format!("cannot be read: {e} (expected {expected})"),
        })
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(load(format!("not a file (expected {expected})")));
    }
    let too_long = |len: u64| {
        load(format!(
            "{len} bytes, more than the {limit} bytes ({} MiB) {what} may have",
            limit >> 20
        ))
    };
    if meta.len() > limit {
        return Err(too_long(meta.len()));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path).map_err(io)?.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(too_long(bytes.len() as u64));
    }
    if bytes.is_empty() {
        return Err(AssetError::Invalid {
            path: path.to_path_buf(),
            why: format!("empty file (expected {expected})"),
        });
    }
    Ok(bytes)
}

/// Text fed to tobj, counting the lines it has consumed, so that a parse error can name its
/// line.
struct LineCounter<'a> {
    rest: &'a [u8],
    newlines: usize,
    mid_line: bool,
}

impl<'a> LineCounter<'a> {
    fn new(text: &'a str) -> Self {
        Self { rest: text.as_bytes(), newlines: 0, mid_line: false }
    }

    /// The line (from 1) being read.
    fn line(&self) -> usize {
        self.newlines + usize::from(self.mid_line)
    }
}

impl Read for LineCounter<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.rest.len());
        buf[..n].copy_from_slice(&self.rest[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for LineCounter<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(self.rest)
    }

    fn consume(&mut self, amt: usize) {
        let (done, rest) = self.rest.split_at(amt.min(self.rest.len()));
        self.newlines += done.iter().filter(|&&b| b == b'\n').count();
        if let Some(&last) = done.last() {
            self.mid_line = last != b'\n';
        }
        self.rest = rest;
    }
}

/// A line's text for an error message, shortened.
fn excerpt(line: &str) -> String {
    const MAX: usize = 60;
    if line.chars().count() <= MAX {
        line.to_string()
    } else {
        format!("{}…", line.chars().take(MAX).collect::<String>())
    }
}

/// The first pass over an OBJ file's text: every line tobj would trip on (or panic on) is
/// refused here with its line number, and the triangles are counted.
struct ObjScan {
    /// `v` lines.
    vertices: usize,
    /// Triangles once polygons are cut into fans.
    triangles: usize,
    /// `mtllib` file names with their lines, in order.
    mtllibs: Vec<(String, usize)>,
    /// `usemtl` names with their lines and the number of `mtllib` lines above them.
    usemtls: Vec<(String, usize, usize)>,
    /// The text as tobj reads it: lines trimmed, `l` lines blanked, one space after
    /// `mtllib` and `usemtl` (tobj splits them at the first space).
    feed: String,
}

/// Parses `word` as a finite number, or says what line `n` should hold.
fn finite(word: &str, n: usize, what: &str, expected: &str) -> Result<f32, String> {
    match word.parse::<f32>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => {
            Err(format!("line {n}: {what} `{word}` is not a finite number (expected {expected})"))
        }
        Err(_) => Err(format!("line {n}: {what} `{word}` is not a number (expected {expected})")),
    }
}

/// Checks one face corner (`v`, `v/vt`, `v//vn`, `v/vt/vn`) against the elements defined
/// above it (`counts`: vertices, texture coordinates, normals).
fn check_corner(word: &str, n: usize, counts: [usize; 3]) -> Result<(), String> {
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    let parts: Vec<&str> = word.split('/').collect();
    if parts.len() > 3 || parts[0].is_empty() {
        return Err(format!(
            "line {n}: face corner `{}` is not v, v/vt, v//vn or v/vt/vn",
            excerpt(word)
        ));
    }
    for (k, part) in parts.iter().enumerate() {
        if part.is_empty() {
            continue;
        }
        let Ok(x) = part.parse::<isize>() else {
            return Err(format!(
                "line {n}: face corner `{}`: `{}` is not an index (expected a {} number \
                 from 1, or negative from the last)",
                excerpt(word),
                excerpt(part),
                KINDS[k]
            ));
        };
        let defined = counts[k];
        // Positive from the first, negative back from the last defined so far.
        if x == 0 || x.unsigned_abs() > defined {
            return Err(format!(
                "line {n}: face corner `{}` refers to {} {x}, but {defined} {} defined above \
                 it (indices count from 1, or back from -1)",
                excerpt(word),
                KINDS[k],
                if defined == 1 { "is" } else { "are" }
            ));
        }
    }
    Ok(())
}

fn scan_obj(text: &str) -> Result<ObjScan, String> {
    let mut scan = ObjScan {
        vertices: 0,
        triangles: 0,
        mtllibs: Vec::new(),
        usemtls: Vec::new(),
        feed: String::with_capacity(text.len() + 1),
    };
    let (mut texcoords, mut normals) = (0usize, 0usize);
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let line = raw.trim();
        let mut words = line.split_whitespace();
        let first = words.next();
        let rest: Vec<&str> = words.collect();
        let arg = |word: &str| line[word.len()..].trim();
        match first {
            Some("v") => {
                const E: &str = "`v x y z`, optionally a weight w or a colour r g b";
                if !matches!(rest.len(), 3 | 4 | 6) {
                    return Err(format!("line {n}: `{}` (expected {E})", excerpt(line)));
                }
                for w in &rest[..3] {
                    finite(w, n, "vertex coordinate", E)?;
                }
                if rest.len() == 4 && finite(rest[3], n, "vertex weight", E)? == 0.0 {
                    return Err(format!("line {n}: vertex weight 0 (expected {E})"));
                }
                scan.vertices += 1;
                if rest.len() == 6 {
                    // Vertex colours are not used: tobj never sees them (nor a file that has
                    // them on some vertices only).
                    scan.feed.push_str("v ");
                    scan.feed.push_str(&rest[..3].join(" "));
                    scan.feed.push('\n');
                    continue;
                }
            }
            Some("vt") => {
                const E: &str = "`vt u v`";
                if rest.len() < 2 {
                    return Err(format!("line {n}: `{}` (expected {E})", excerpt(line)));
                }
                for w in &rest[..2] {
                    finite(w, n, "texture coordinate", E)?;
                }
                texcoords += 1;
            }
            Some("vn") => {
                const E: &str = "`vn x y z`";
                if rest.len() < 3 {
                    return Err(format!("line {n}: `{}` (expected {E})", excerpt(line)));
                }
                for w in &rest[..3] {
                    finite(w, n, "normal component", E)?;
                }
                normals += 1;
            }
            Some("f") => {
                if rest.is_empty() {
                    return Err(format!(
                        "line {n}: `f` without corners (expected `f v1 v2 v3 ...`)"
                    ));
                }
                for w in &rest {
                    check_corner(w, n, [scan.vertices, texcoords, normals])?;
                }
                if rest.len() >= 3 {
                    scan.triangles += rest.len() - 2;
                    if scan.triangles > MAX_MODEL_TRIANGLES {
                        return Err(format!(
                            "more than {MAX_MODEL_TRIANGLES} triangles (the most a model may \
                             have, polygons counted as their triangles), passed on line {n}"
                        ));
                    }
                }
            }
            Some("mtllib") | Some("usemtl") => {
                let word = first.unwrap_or_default();
                let name = arg(word);
                if name.is_empty() {
                    return Err(format!("line {n}: `{word}` without a name"));
                }
                if word == "mtllib" {
                    scan.mtllibs.push((name.to_string(), n));
                } else {
                    scan.usemtls.push((name.to_string(), n, scan.mtllibs.len()));
                }
                scan.feed.push_str(word);
                scan.feed.push(' ');
                scan.feed.push_str(name);
                scan.feed.push('\n');
                continue;
            }
            Some("l") => {
                scan.feed.push('\n');
                continue;
            }
            _ => {}
        }
        scan.feed.push_str(line);
        scan.feed.push('\n');
    }
    Ok(scan)
}

/// The first pass over a material library: the lines tobj would trip on (or panic on).
fn scan_mtl(text: &str) -> Result<(), String> {
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let line = raw.trim();
        let mut words = line.split_whitespace();
        let first = words.next();
        let rest: Vec<&str> = words.collect();
        match first {
            Some("newmtl") if rest.is_empty() => {
                return Err(format!("line {n}: `newmtl` without a name"));
            }
            Some(k @ ("Ka" | "Kd" | "Ks" | "Ke")) => {
                let e = if k == "Kd" {
                    "three numbers r g b from 0 to 1 (linear RGB)"
                } else {
                    "three numbers r g b"
                };
                if rest.len() < 3 {
                    return Err(format!("line {n}: `{}` (expected `{k}` and {e})", excerpt(line)));
                }
                for w in &rest[..3] {
                    let x = finite(w, n, k, e)?;
                    if k == "Kd" && !(0.0..=1.0).contains(&x) {
                        return Err(format!(
                            "line {n}: Kd component {w} is outside 0..1 (expected {e})"
                        ));
                    }
                }
            }
            Some("map_Kd") => {
                let file = line["map_Kd".len()..].trim();
                if file.is_empty() {
                    return Err(format!("line {n}: `map_Kd` without a file"));
                }
                if file.starts_with('-') {
                    return Err(format!(
                        "line {n}: `{}`: texture options are not supported (expected \
                         `map_Kd FILE.png`)",
                        excerpt(line)
                    ));
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// A material library as read for an OBJ: its file, and its materials or why it failed.
struct MtlLoad {
    path: PathBuf,
    result: Result<usize, AssetError>,
}

/// Reads and parses a material library; the inner result is always `Ok` (tobj's own type).
fn read_mtl(path: &Path) -> Result<tobj::MTLLoadResult, AssetError> {
    const E: &str = "a material library (MTL)";
    let bytes = read_bounded(path, MAX_MATERIAL_FILE_BYTES, "a material library", E)?;
    let invalid = |why: String| AssetError::Invalid { path: path.to_path_buf(), why };
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        invalid(format!("byte {} is not UTF-8 text (expected {E})", e.valid_up_to()))
    })?;
    scan_mtl(text).map_err(invalid)?;
    let mut reader = LineCounter::new(text);
    let loaded = tobj::load_mtl_buf(&mut reader)
        .map_err(|e| invalid(format!("line {}: {e} (expected {E})", reader.line())))?;
    Ok(Ok(loaded))
}

/// Reads an OBJ model and fits it to the unit box (see the module docs): `up` says which way
/// is up in the file, `transform` places it instead of the default fit. Every bad input is an
/// error naming the file (and the line, where there is one) and what was expected.
pub fn load_model(
    path: &Path,
    up: Up,
    transform: Option<ModelTransform>,
) -> Result<BlockModel, AssetError> {
    const E: &str = "an OBJ model: `v` and `f` lines";
    let invalid = |why: String| AssetError::Invalid { path: path.to_path_buf(), why };
    if let Some(why) = transform.as_ref().and_then(ModelTransform::problem) {
        return Err(invalid(why));
    }
    let bytes = read_bounded(path, MAX_MODEL_FILE_BYTES, "an OBJ model", E)?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        invalid(format!("not an OBJ file: byte {} is not text (expected {E})", e.valid_up_to()))
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let scan = scan_obj(text).map_err(invalid)?;
    if scan.vertices == 0 {
        return Err(invalid(format!("not an OBJ file: no `v` (vertex) lines (expected {E})")));
    }
    if scan.triangles == 0 {
        return Err(invalid(
            "no triangles: no `f` line with three or more corners (expected an OBJ model with \
             faces)"
                .into(),
        ));
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    let mtls: RefCell<Vec<MtlLoad>> = RefCell::new(Vec::new());
    // The rest stays off (tobj's `merging` and `reordering` features add fields, should
    // another crate turn them on).
    #[allow(clippy::needless_update)]
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let mut reader = LineCounter::new(&scan.feed);
    let parsed = tobj::load_obj_buf(&mut reader, &opts, |name| {
        let full = dir.join(name);
        match read_mtl(&full) {
            Ok(loaded) => {
                let n = loaded.as_ref().map_or(0, |(mats, _)| mats.len());
                mtls.borrow_mut().push(MtlLoad { path: full, result: Ok(n) });
                loaded
            }
            Err(e) => {
                mtls.borrow_mut().push(MtlLoad { path: full, result: Err(e) });
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    });
    let line = reader.line();
    let (objects, materials) =
        parsed.map_err(|e| invalid(format!("line {line}: {e} (expected {E})")))?;
    let mtls = mtls.into_inner();
    // A library that could not be read: its own error, saying which line named it.
    let mut first_material = Vec::with_capacity(mtls.len());
    let mut count = 0usize;
    for (k, lib) in mtls.into_iter().enumerate() {
        let named = scan.mtllibs.get(k).map_or(0, |(_, l)| *l);
        let by = |why: String| {
            format!("{why} (named by `mtllib` on line {named} of {})", path.display())
        };
        match lib.result {
            Ok(n) => {
                first_material.push((count, lib.path));
                count += n;
            }
            Err(AssetError::Load { path, why }) => {
                let why = if why.starts_with("file not found") {
                    "material library not found".to_string()
                } else {
                    why
                };
                return Err(AssetError::Load { path, why: by(why) });
            }
            Err(AssetError::Invalid { path, why }) => {
                return Err(AssetError::Invalid { path, why: by(why) });
            }
        }
    }
    let materials = materials.unwrap_or_default();
    // tobj looks a `usemtl` name up among the libraries read above it.
    for (name, line, above) in &scan.usemtls {
        let known = first_material.get(*above).map_or(materials.len(), |(first, _)| *first);
        if !materials.iter().take(known).any(|m| m.name == *name) {
            let libs: Vec<String> =
                first_material.iter().take(*above).map(|(_, p)| p.display().to_string()).collect();
            let libs = if libs.is_empty() {
                "no material library (no `mtllib` line above it)".to_string()
            } else {
                libs.join(", ")
            };
            return Err(invalid(format!(
                "line {line}: `usemtl {name}` names no material of {libs} (expected a \
                 `newmtl {name}` there)"
            )));
        }
    }
    let library_of = |m: usize| {
        first_material.iter().rev().find(|(first, _)| *first <= m).map(|(_, p)| p.as_path())
    };

    // The triangles as read, after `up`.
    let mut raw: Vec<RawTriangle> = Vec::new();
    let mut names: Vec<&str> = Vec::new();
    let malformed = || invalid("malformed mesh (an index outside its own data)".into());
    for o in &objects {
        let mesh = &o.mesh;
        let object = match names.iter().position(|n| *n == o.name) {
            Some(k) => k,
            None => {
                names.push(&o.name);
                names.len() - 1
            }
        };
        let corners = mesh.positions.len() / 3;
        let has = |len: usize, per: usize, what: &str| match len {
            0 => Ok(false),
            l if l == corners * per => Ok(true),
            _ => Err(invalid(format!(
                "object {:?}: some face corners have {what} and some do not (expected all or \
                 none within an object)",
                o.name
            ))),
        };
        let has_normals = has(mesh.normals.len(), 3, "normals (`v//vn`)")?;
        let has_uv = has(mesh.texcoords.len(), 2, "texture coordinates (`v/vt`)")?;
        for tri in mesh.indices.chunks_exact(3) {
            let mut t = RawTriangle {
                p: [DVec3::ZERO; 3],
                n: has_normals.then_some([Vec3::ZERO; 3]),
                uv: has_uv.then_some([Vec2::ZERO; 3]),
                object,
                material: mesh.material_id,
            };
            for (k, &idx) in tri.iter().enumerate() {
                let i = idx as usize;
                let p = mesh.positions.get(i * 3..i * 3 + 3).ok_or_else(malformed)?;
                let p = DVec3::new(p[0].into(), p[1].into(), p[2].into());
                if !p.is_finite() {
                    return Err(invalid(format!(
                        "object {:?}: a vertex is not finite after its weight w (expected \
                         finite coordinates)",
                        o.name
                    )));
                }
                t.p[k] = up.apply_d(p);
                if let Some(n) = t.n.as_mut() {
                    let v = mesh.normals.get(i * 3..i * 3 + 3).ok_or_else(malformed)?;
                    n[k] = up.apply(Vec3::from_slice(v));
                }
                if let Some(uv) = t.uv.as_mut() {
                    let v = mesh.texcoords.get(i * 2..i * 2 + 2).ok_or_else(malformed)?;
                    // OBJ's v runs up the image; textures are stored top row first.
                    uv[k] = Vec2::new(v[0], 1.0 - v[1]);
                }
            }
            raw.push(t);
        }
    }
    if raw.is_empty() {
        return Err(invalid("no triangles (expected an OBJ model with faces)".into()));
    }

    // The fit.
    let mut notes = Vec::new();
    if up == Up::Y {
        notes.push("y up: file (x, y, z) → (x, −z, y)".to_string());
    }
    let (min, max) = raw
        .iter()
        .flat_map(|t| t.p)
        .fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), p| {
            (lo.min(p), hi.max(p))
        });
    let size = max - min;
    let edge = size.max_element();
    if edge <= 0.0 {
        return Err(invalid(format!(
            "its bounding box has zero size (every vertex at {}; expected a model with extent)",
            min.as_vec3()
        )));
    }
    let place: Box<dyn Fn(DVec3) -> DVec3> = match transform {
        Some(t) => {
            let scale = f64::from(t.scale);
            let translate = Vec3::from(t.translate).as_dvec3();
            notes.push(format!(
                "placed: unit = file × {} + ({}, {}, {})",
                t.scale, t.translate[0], t.translate[1], t.translate[2]
            ));
            Box::new(move |p| p * scale + translate)
        }
        None => {
            let centre = (min + max) / 2.0;
            notes.push(format!(
                "fitted: {} units → 1 block edge (box {} × {} × {}, centred)",
                edge as f32, size.x as f32, size.y as f32, size.z as f32
            ));
            Box::new(move |p| (p - centre) / edge + DVec3::splat(0.5))
        }
    };
    let snap = |x: f64| {
        if x.abs() <= SNAP_DISTANCE {
            0.0
        } else if (x - 1.0).abs() <= SNAP_DISTANCE {
            1.0
        } else {
            x as f32
        }
    };
    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    let mut fitted: Vec<([Vec3; 3], &RawTriangle)> = Vec::with_capacity(raw.len());
    for t in &raw {
        let q = t.p.map(|p| {
            let u = place(p);
            Vec3::new(snap(u.x), snap(u.y), snap(u.z))
        });
        for p in q {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        fitted.push((q, t));
    }
    let tol = BOX_TOLERANCE as f32;
    if lo.min_element() < -tol
        || hi.max_element() > 1.0 + tol
        || !(lo.is_finite() && hi.is_finite())
    {
        return Err(invalid(format!(
            "reaches outside the block's box: x {} to {}, y {} to {}, z {} to {} after the \
             transform (expected within 0 to 1)",
            lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
        )));
    }

    // Zero-area triangles dropped; face normals (area-weighted) of the rest.
    let read = fitted.len();
    let kept: Vec<([Vec3; 3], DVec3, &RawTriangle)> = fitted
        .into_iter()
        .filter_map(|(q, t)| {
            let d = q.map(|p| p.as_dvec3());
            let cross = (d[1] - d[0]).cross(d[2] - d[0]);
            (cross.length() > DEGENERATE_TWICE_AREA).then_some((q, cross, t))
        })
        .collect();
    if kept.is_empty() {
        return Err(invalid(format!(
            "no triangles: all {read} have zero area (expected an OBJ model with faces)"
        )));
    }
    if kept.len() < read {
        notes.push(format!("{} zero-area triangles dropped", read - kept.len()));
    }

    // Smooth normals where the file has none: per object, per position.
    let key = |object: usize, p: Vec3| (object, p.to_array().map(f32::to_bits));
    // The area-weighted face normals (cross products) meeting at each position.
    let mut sums: BTreeMap<(usize, [u32; 3]), Vec<DVec3>> = BTreeMap::new();
    for (q, cross, t) in &kept {
        if t.n.is_none() {
            for p in q {
                sums.entry(key(t.object, *p)).or_default().push(*cross);
            }
        }
    }

    // Materials: texture and colour of each material used.
    let mut images: Vec<PathBuf> = Vec::new();
    let mut looks: BTreeMap<usize, (ModelTexture, Vec3)> = BTreeMap::new();
    for (_, _, t) in &kept {
        let Some(m) = t.material else { continue };
        if looks.contains_key(&m) {
            continue;
        }
        let Some(mat) = materials.get(m) else { return Err(malformed()) };
        let colour = mat.diffuse.map_or(Vec3::ONE, Vec3::from);
        let texture = match &mat.diffuse_texture {
            None => ModelTexture::Plain,
            Some(file) => {
                let lib = library_of(m).unwrap_or(path);
                let image = lib.parent().unwrap_or(Path::new("")).join(file);
                check_texture(&image, &mat.name, lib, path)?;
                let i = match images.iter().position(|p| *p == image) {
                    Some(i) => i,
                    None => {
                        images.push(image);
                        images.len() - 1
                    }
                };
                ModelTexture::Image(i)
            }
        };
        looks.insert(m, (texture, colour));
    }

    let (mut computed, mut projected, mut replaced) = (0usize, 0usize, 0usize);
    let mut triangles = Vec::with_capacity(kept.len());
    for (q, cross, t) in &kept {
        let face = cross.normalize().as_vec3();
        let normals = match t.n {
            Some(n) => n.map(|n| {
                let l = n.length();
                if l.is_finite() && l > 1e-12 {
                    n / l
                } else {
                    replaced += 1;
                    face
                }
            }),
            None => {
                computed += 1;
                // Smooth across edges up to 60° (COS_CREASE), hard beyond (a box's edges).
                let own = cross.normalize();
                let cos = COS_CREASE;
                q.map(|p| {
                    let near = sums.get(&key(t.object, p)).into_iter().flatten();
                    let near: Vec<&DVec3> =
                        near.filter(|c| c.normalize_or_zero().dot(own) >= cos).collect();
                    let sum: DVec3 = near.iter().copied().sum();
                    let weight: f64 = near.iter().map(|c| c.length()).sum();
                    if sum.length() > 1e-6 * weight && weight > 0.0 {
                        sum.normalize().as_vec3()
                    } else {
                        face
                    }
                })
            }
        };
        let uvs = match t.uv {
            Some(uv) => uv,
            None => {
                projected += 1;
                let a = dominant_axis(face);
                q.map(|p| Vec2::new(p[(a + 1) % 3], 1.0 - p[(a + 2) % 3]))
            }
        };
        let (texture, colour) = match t.material {
            None => (ModelTexture::BlockType, Vec3::ONE),
            Some(m) => looks.get(&m).copied().ok_or_else(malformed)?,
        };
        let corner =
            |k: usize| ModelVertex { position: q[k], normal: normals[k], uv: uvs[k], colour };
        triangles.push(ModelTriangle { corners: [corner(0), corner(1), corner(2)], texture });
    }
    let of = triangles.len();
    if computed > 0 {
        notes.push(format!("normals computed: {computed} of {of} triangles had none"));
    }
    if replaced > 0 {
        notes.push(format!("{replaced} zero normals replaced by the face normal"));
    }
    if projected > 0 {
        notes
            .push(format!("texture coordinates projected: {projected} of {of} triangles had none"));
    }
    Ok(BlockModel { path: path.to_path_buf(), triangles, images, notes })
}

/// A triangle as read, after [`Up`], before the fit.
struct RawTriangle {
    p: [DVec3; 3],
    n: Option<[Vec3; 3]>,
    uv: Option<[Vec2; 3]>,
    object: usize,
    material: Option<usize>,
}

impl Up {
    fn apply(self, v: Vec3) -> Vec3 {
        match self {
            Up::Z => v,
            Up::Y => Vec3::new(v.x, -v.z, v.y),
        }
    }

    fn apply_d(self, v: DVec3) -> DVec3 {
        match self {
            Up::Z => v,
            Up::Y => DVec3::new(v.x, -v.z, v.y),
        }
    }
}

/// The axis of a vector's largest component by size, the lowest on a tie.
fn dominant_axis(n: Vec3) -> usize {
    let a = n.abs();
    if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    }
}

/// A texture a material names must be a readable image.
fn check_texture(image: &Path, material: &str, lib: &Path, obj: &Path) -> Result<(), AssetError> {
    let by = format!(
        "the map_Kd of material {material:?} in {}, used by {}",
        lib.display(),
        obj.display()
    );
    let load = |why: String| AssetError::Load { path: image.to_path_buf(), why };
    match std::fs::metadata(image) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(load(format!("texture not found ({by})")));
        }
        Err(e) => return Err(load(format!("texture cannot be read: {e} ({by})"))),
        Ok(m) if !m.is_file() => return Err(load(format!("texture is not a file ({by})"))),
        Ok(_) => {}
    }
    image::ImageReader::open(image)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| load(format!("texture cannot be read: {e} ({by})")))?
        .into_dimensions()
        .map_err(|e| load(format!("texture is not a readable PNG image: {e} ({by})")))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/models").join(name)
    }

    fn load(name: &str) -> BlockModel {
        load_model(&fixture(name), Up::Z, None).unwrap_or_else(|e| panic!("{e}"))
    }

    fn positions(t: &ModelTriangle) -> [Vec3; 3] {
        t.corners.map(|c| c.position)
    }

    fn normals(t: &ModelTriangle) -> [Vec3; 3] {
        t.corners.map(|c| c.normal)
    }

    fn uvs(t: &ModelTriangle) -> [Vec2; 3] {
        t.corners.map(|c| c.uv)
    }

    fn v(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z)
    }

    fn uv(u: f32, v: f32) -> Vec2 {
        Vec2::new(u, v)
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).abs().max_element() < 1e-6
    }

    #[test]
    fn the_fit_puts_a_centimetre_cube_centred_on_the_origin_with_y_up_exactly_on_the_unit_box() {
        let m = load_model(&fixture("cube_cm_y_up.obj"), Up::Y, None).unwrap();
        // Six quads, two triangles each.
        assert_eq!(m.triangles.len(), 12);
        // Every corner on a corner of [0,1]³, exactly (the snap), and all eight reached.
        let mut corners: Vec<[u32; 3]> = m
            .triangles
            .iter()
            .flat_map(positions)
            .map(|p| {
                assert!(p.to_array().iter().all(|&x| x == 0.0 || x == 1.0), "{p}");
                p.to_array().map(|x| x as u32)
            })
            .collect();
        corners.sort();
        corners.dedup();
        assert_eq!(corners.len(), 8);
        // Triangles 4 and 5 are the file's +y face (vertices 3 7 8 4), the top once y is up:
        // file (x, y, z) → (x, −z, y), then /250 + ½. Vertex 3 (−125, 125, −125) →
        // (−125, 125, 125) → (0, 1, 1); 7 (−125, 125, 125) → (−125, −125, 125) → (0, 0, 1);
        // 8 (125, 125, 125) → (125, −125, 125) → (1, 0, 1); 4 (125, 125, −125) → (1, 1, 1).
        assert_eq!(positions(&m.triangles[4]), [v(0., 1., 1.), v(0., 0., 1.), v(1., 0., 1.)]);
        assert_eq!(positions(&m.triangles[5]), [v(0., 1., 1.), v(1., 0., 1.), v(1., 1., 1.)]);
        // Its normal (0, 1, 0) → (0, −0, 1): up.
        assert_eq!(normals(&m.triangles[4]), [v(0., 0., 1.); 3]);
        // vt 1 2 3 = (0,0) (1,0) (1,1), flipped to (u, 1 − v).
        assert_eq!(uvs(&m.triangles[4]), [uv(0., 1.), uv(1., 1.), uv(1., 0.)]);
        // File vertex 1 (−125, −125, −125) → (−125, 125, −125) → (0, 1, 0): the first corner
        // of the −x face (triangle 2) and of the −y face (triangle 6).
        assert_eq!(m.triangles[2].corners[0].position, v(0., 1., 0.));
        assert_eq!(m.triangles[6].corners[0].position, v(0., 1., 0.));
        assert!(m.notes.iter().any(|n| n.starts_with("fitted: 250 units → 1 block edge")));
        assert!(m.notes.iter().any(|n| n.starts_with("y up")));
        assert!(!m.notes.iter().any(|n| n.contains("computed") || n.contains("projected")));
    }

    #[test]
    fn triangles_keep_their_winding_through_the_up_rotation() {
        let m = load_model(&fixture("cube_cm_y_up.obj"), Up::Y, None).unwrap();
        for t in &m.triangles {
            let [a, b, c] = positions(t);
            // Counter-clockwise from outside: the corners' cross product along the normal.
            assert!((b - a).cross(c - a).dot(t.corners[0].normal) > 0.0, "{t:?}");
        }
    }

    #[test]
    fn an_explicit_transform_places_the_model_instead_of_the_fit() {
        let t = ModelTransform { scale: 0.004, translate: [0.5, 0.5, 0.5] };
        let m = load_model(&fixture("cube_cm_y_up.obj"), Up::Y, Some(t)).unwrap();
        // Vertex 8 (125, 125, 125) → (125, −125, 125) × 0.004 = (0.5, −0.5, 0.5), + ½ →
        // (1, 0, 1).
        assert_eq!(m.triangles[4].corners[2].position, v(1., 0., 1.));
        assert!(m.notes.iter().any(|n| n == "placed: unit = file × 0.004 + (0.5, 0.5, 0.5)"));
        assert!(!m.notes.iter().any(|n| n.starts_with("fitted")));
    }

    #[test]
    fn a_quad_becomes_two_triangles_and_a_pentagon_three() {
        let m = load("polygons.obj");
        assert_eq!(m.triangles.len(), 2 + 3);
        // The box is (0,0,0)–(1,1,1): edge 1, already centred, so positions are the file's.
        // Quad 1 2 3 4 → fan (1 2 3), (1 3 4).
        assert_eq!(positions(&m.triangles[0]), [v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.)]);
        assert_eq!(positions(&m.triangles[1]), [v(0., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)]);
        // Pentagon 5 6 7 8 9 → (5 6 7), (5 7 8), (5 8 9).
        assert_eq!(positions(&m.triangles[3]), [v(0., 0., 1.), v(1., 0.5, 1.), v(0.5, 1., 1.)]);
        assert_eq!(positions(&m.triangles[4]), [v(0., 0., 1.), v(0.5, 1., 1.), v(0., 0.5, 1.)]);
    }

    #[test]
    fn a_model_without_texture_coordinates_is_projected_onto_the_box_face_its_normals_face() {
        let m = load("polygons.obj");
        // Normal +z: axis 2, so (u, v) = (x, 1 − y). Quad corners (0,0) (1,0) (1,1).
        assert_eq!(uvs(&m.triangles[0]), [uv(0., 1.), uv(1., 1.), uv(1., 0.)]);
        // Pentagon corners (0,0) (1,0.5) (0.5,1) → (0,1) (1,0.5) (0.5,0).
        assert_eq!(uvs(&m.triangles[3]), [uv(0., 1.), uv(1., 0.5), uv(0.5, 0.)]);
        assert!(
            m.notes.contains(&"texture coordinates projected: 5 of 5 triangles had none".into())
        );

        let roof = load("no_normals.obj");
        // The left slope's normal (−1, 0, 1)/√2 ties x and z: the lowest axis, x, so
        // (u, v) = (y, 1 − z). Its corners A (0,0,0.25) D (0.5,0,0.75) B (0,1,0.25) (the fit
        // lifts z by ¼) → (0, 0.75) (0, 0.25) (1, 0.75).
        assert_eq!(uvs(&roof.triangles[0]), [uv(0., 0.75), uv(0., 0.25), uv(1., 0.75)]);
        // The plate faces −z: (x, 1 − y). A (0,0) B (0,1) F (1,1) → (0,1) (0,0) (1,0).
        assert_eq!(uvs(&roof.triangles[4]), [uv(0., 1.), uv(0., 0.), uv(1., 0.)]);
    }

    #[test]
    fn missing_normals_keep_edges_sharper_than_the_crease_hard_and_stay_within_an_object() {
        let m = load("no_normals.obj");
        assert_eq!(m.triangles.len(), 4 + 2);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let (left, right, down) = (v(-s, 0., s), v(s, 0., s), v(0., 0., -1.));
        // Roof: A D B, D C B (left slope), D E F, D F C (right slope). The slopes meet at
        // 90°, past the 60° crease: each keeps its own normal, the ridge too. The plate shares
        // the eaves' positions but is another object: it stays down.
        let expected = [
            [left, left, left],
            [left, left, left],
            [right, right, right],
            [right, right, right],
            [down, down, down],
            [down, down, down],
        ];
        for (t, e) in m.triangles.iter().zip(expected) {
            for (n, e) in normals(t).into_iter().zip(e) {
                assert!(close(n, e), "{n} ≠ {e} in {t:?}");
            }
        }
        assert!(m.notes.contains(&"normals computed: 6 of 6 triangles had none".into()));
    }

    #[test]
    fn missing_normals_are_smoothed_across_a_shallow_ridge() {
        // A ridge along y, each slope rising 1 in 4 (14.04° from flat, 28.07° between the two,
        // inside the 60° crease), each slope a quad cut into two triangles of equal area from
        // its first corner. The eaves keep their slope's normal (∓1, 0, 4)/√17. The ridge
        // corner at y = 0 (file vertex 3) is in one left triangle and both right ones:
        // (−1, 0, 4) + 2 · (1, 0, 4) = (1, 0, 12), over √145; the one at y = 1 (vertex 4) in
        // both left and one right: (−1, 0, 12)/√145.
        let dir = std::env::temp_dir().join(format!("dentlab-ridge-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let obj = dir.join("ridge.obj");
        std::fs::write(
            &obj,
            "v 0 0 0\nv 0 1 0\nv 4 0 1\nv 4 1 1\nv 8 0 0\nv 8 1 0\n\
             f 1 3 4 2\nf 3 5 6 4\n",
        )
        .unwrap();
        let m = load_model(&obj, Up::Z, None).unwrap();
        let k = 17f32.sqrt();
        let (left, right) = (v(-1. / k, 0., 4. / k), v(1. / k, 0., 4. / k));
        let r = 145f32.sqrt();
        let (ridge_front, ridge_back) = (v(1. / r, 0., 12. / r), v(-1. / r, 0., 12. / r));
        for t in &m.triangles {
            for c in t.corners {
                // Fitted: x 0..8 becomes 0..1 (the ridge at x = 0.5), y 0..1 becomes
                // 0.4375..0.5625 (centred).
                let want = if (c.position.x - 0.5).abs() < 1e-6 {
                    if c.position.y < 0.5 { ridge_front } else { ridge_back }
                } else if c.position.x < 0.5 {
                    left
                } else {
                    right
                };
                assert!(close(c.normal, want), "{} at {}", c.normal, c.position);
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn normals_in_the_file_are_normalised() {
        let dir =
            std::env::temp_dir().join(format!("dentlab-model-normals-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("long_normals.obj");
        std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 3\nvn 0 0 0\nf 1//1 2//1 3//2\n")
            .unwrap();
        let m = load_model(&path, Up::Z, None).unwrap();
        // (0, 0, 3) → (0, 0, 1); the zero normal → the face normal, (0, 0, 1) too.
        assert_eq!(normals(&m.triangles[0]), [v(0., 0., 1.); 3]);
        assert!(m.notes.contains(&"1 zero normals replaced by the face normal".into()));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn materials_give_a_colour_or_a_texture_and_no_material_the_block_types_texture() {
        let m = load("materials.obj");
        assert_eq!(m.triangles.len(), 4);
        let looks: Vec<(ModelTexture, Vec3)> =
            m.triangles.iter().map(|t| (t.texture, t.corners[0].colour)).collect();
        assert_eq!(
            looks,
            [
                // bare: no usemtl.
                (ModelTexture::BlockType, v(1., 1., 1.)),
                // painted: Kd 0.8 0.1 0.1, no map_Kd (Kd kept as linear RGB, unconverted).
                (ModelTexture::Plain, v(0.8, 0.1, 0.1)),
                // textured: map_Kd panel.png, Kd 1 1 1.
                (ModelTexture::Image(0), v(1., 1., 1.)),
                // textured_again: the same image, listed once; Kd 0.5.
                (ModelTexture::Image(0), v(0.5, 0.5, 0.5)),
            ]
        );
        // Beside the library (materials/lib.mtl), not beside the OBJ.
        assert_eq!(m.images, [fixture("materials/panel.png")]);
        // Every corner of a triangle has its material's colour.
        assert!(
            m.triangles.iter().all(|t| t.corners.iter().all(|c| c.colour == t.corners[0].colour))
        );
    }

    #[test]
    fn every_object_of_a_file_is_read_and_fitted_together() {
        let m = load("two_objects.obj");
        // The triangle of `o first`, then the quad of `g second`.
        assert_eq!(m.triangles.len(), 1 + 2);
        // The box of both: (0,0,0)–(2,1,0), edge 2, centre (1, ½, 0): unit = (p − c)/2 + ½.
        // (0,0,0) → (0, ¼, ½); (1,0,0) → (½, ¼, ½); (0,1,0) → (0, ¾, ½).
        assert_eq!(
            positions(&m.triangles[0]),
            [v(0., 0.25, 0.5), v(0.5, 0.25, 0.5), v(0., 0.75, 0.5)]
        );
        // (2,1,0) → (1, ¾, ½).
        assert_eq!(m.triangles[1].corners[2].position, v(1., 0.75, 0.5));
        assert!(m.notes.iter().any(|n| n.starts_with("fitted: 2 units → 1 block edge")));
    }

    #[test]
    fn vertex_colours_are_ignored_even_on_some_vertices_only() {
        let dir =
            std::env::temp_dir().join(format!("dentlab-model-colours-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("colours.obj");
        std::fs::write(&path, "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1\nf 1 2 3\n").unwrap();
        let m = load_model(&path, Up::Z, None).unwrap();
        assert_eq!(m.triangles[0].corners.map(|c| c.colour), [Vec3::ONE; 3]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn zero_area_triangles_are_dropped() {
        let dir = std::env::temp_dir().join(format!("dentlab-model-zero-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("sliver.obj");
        // One real triangle, one whose corners are on a line, one with a repeated corner.
        std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 3\n")
            .unwrap();
        let m = load_model(&path, Up::Z, None).unwrap();
        assert_eq!(m.triangles.len(), 1);
        assert!(m.notes.contains(&"2 zero-area triangles dropped".into()));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_model_map_shares_a_model_between_entries_with_the_same_file_up_and_transform() {
        let set = ModelSet::load(&fixture("maps/good.ron")).unwrap_or_else(|e| panic!("{e}"));
        // The cube fitted (entries 0 and 1), the polygons (2), the cube placed (3).
        assert_eq!(set.models.len(), 3);
        assert_eq!(set.models[0].path, fixture("maps/../cube_cm_y_up.obj"));
        assert_eq!(set.models[1].path, fixture("maps/../polygons.obj"));
        assert!(set.models[2].notes.iter().any(|n| n.starts_with("placed")));
        let entries: Vec<(&str, Option<BlockSize>, usize)> =
            set.entries.iter().map(|(k, s, m)| (k.as_str(), *s, *m)).collect();
        assert_eq!(
            entries,
            [
                ("light_armor", None, 0),
                ("heavy_armor", Some(BlockSize::TwoAndHalf), 0),
                ("heavy_armor", None, 1),
                ("rigid", None, 2),
            ]
        );
        // A size's own entry first, else the type's any-size entry.
        assert_eq!(set.model_of("heavy_armor", BlockSize::TwoAndHalf), Some(0));
        assert_eq!(set.model_of("heavy_armor", BlockSize::One), Some(1));
        assert_eq!(set.model_of("light_armor", BlockSize::Quarter), Some(0));
        assert_eq!(set.model_of("glass", BlockSize::One), None);
    }

    #[test]
    fn an_entry_is_placed_by_the_line_and_column_where_it_starts_in_the_whole_file() {
        // Entry 1 starts on line 4, after eight spaces: column 9.
        let text = "(\n    models: [\n        (kind: \"a\", obj: \"x.obj\"),\n        (kind: \"b\", obj: \"x.obj\", size: 0.75),\n    ],\n)\n";
        let (line, col) = position_in(text, &text[text.find("(kind: \"b\"").unwrap()..]);
        assert_eq!((line, col), (4, 9));
    }

    #[test]
    fn the_line_counter_names_the_line_being_read() {
        let mut r = LineCounter::new("a\nbb\nc");
        let mut s = String::new();
        r.read_line(&mut s).unwrap();
        assert_eq!(r.line(), 1);
        r.read_line(&mut s).unwrap();
        assert_eq!(r.line(), 2);
        r.read_line(&mut s).unwrap();
        // The last line has no newline.
        assert_eq!(r.line(), 3);
    }
}
