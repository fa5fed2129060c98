//! Reading a Space Engineers ship blueprint (`bp.sbc`, XML) into [`Blueprint`]: what dentlab
//! needs of it and nothing else (docs/import.md lists what is read).
//!
//! The XML is streamed (quick-xml): no tree is built, so a file's memory is its text and one
//! small record per block. A document type declaration is refused outright, so no entity is
//! ever declared, expanded or fetched; the five predefined entities and character references
//! are the only ones known.

use crate::scenario::ScenarioError;
use quick_xml::events::{BytesRef, BytesStart, Event};
use std::path::Path;

/// The largest blueprint file read (256 MiB): a longer one is refused by its length, before
/// anything is read.
pub const MAX_BLUEPRINT_BYTES: u64 = 256 << 20;
/// The longest subtype, class or blueprint name (in bytes) kept; a longer one is refused.
pub const MAX_NAME_BYTES: usize = 256;
/// The deepest element nesting read.
pub const MAX_DEPTH: usize = 64;

/// A grid's cube size (`GridSizeEnum`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum GridSize {
    /// 2.5 m cubes.
    Large,
    /// 0.5 m cubes.
    Small,
}

/// One of the six directions a block's `BlockOrientation` names (the game's axes: Forward is
/// −z, Up +y, Right +x).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum GameDirection {
    /// −z.
    Forward,
    /// +z.
    Backward,
    /// −x.
    Left,
    /// +x.
    Right,
    /// +y.
    Up,
    /// −y.
    Down,
}

impl GameDirection {
    /// The unit vector, in the game's axes.
    pub const fn vector(self) -> [i32; 3] {
        match self {
            Self::Forward => [0, 0, -1],
            Self::Backward => [0, 0, 1],
            Self::Left => [-1, 0, 0],
            Self::Right => [1, 0, 0],
            Self::Up => [0, 1, 0],
            Self::Down => [0, -1, 0],
        }
    }

    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "Forward" => Self::Forward,
            "Backward" => Self::Backward,
            "Left" => Self::Left,
            "Right" => Self::Right,
            "Up" => Self::Up,
            "Down" => Self::Down,
            _ => return None,
        })
    }
}

/// One `MyObjectBuilder_CubeBlock`.
#[derive(Clone, Debug, PartialEq)]
pub struct BlueprintBlock {
    /// `SubtypeName` (empty when absent: the game's default block of the class).
    pub subtype: String,
    /// The `xsi:type` attribute (the block's class), empty when absent.
    pub class: String,
    /// `Min`: its minimum cube, in the grid's cubes and the game's axes.
    pub min: [i32; 3],
    /// `BlockOrientation Forward`.
    pub forward: GameDirection,
    /// `BlockOrientation Up`.
    pub up: GameDirection,
    /// `ColorMaskHSV`, when given and numeric.
    pub color_hsv: Option<[f32; 3]>,
    /// Byte offset of its element in the file (for messages).
    pub offset: usize,
}

/// One `CubeGrid`.
#[derive(Clone, Debug, PartialEq)]
pub struct BlueprintGrid {
    /// `GridSizeEnum` (Large when absent, as in the game).
    pub size: GridSize,
    /// `PositionAndOrientation Position`, game metres (the centre of its cube (0, 0, 0)).
    pub position: [f64; 3],
    /// `PositionAndOrientation Forward` (where the grid's −z points).
    pub forward: [f64; 3],
    /// `PositionAndOrientation Up` (where the grid's +y points).
    pub up: [f64; 3],
    /// Its blocks, in file order.
    pub blocks: Vec<BlueprintBlock>,
    /// Byte offset of its element in the file.
    pub offset: usize,
}

/// What dentlab reads of a blueprint file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Blueprint {
    /// The `Id Subtype` attribute of its `ShipBlueprint` (empty when absent).
    pub name: String,
    /// Its `DisplayName` (empty when absent).
    pub display_name: String,
    /// Its grids, in file order.
    pub grids: Vec<BlueprintGrid>,
    /// `ShipBlueprint` elements after the first, which are not read.
    pub more_blueprints: usize,
    /// Blocks read, over all its grids.
    pub block_count: usize,
}

/// `(line, column)`, both 1-based, of byte `offset` of `text` (the column in characters);
/// leading whitespace at `offset` is skipped, so an element's offset names its `<`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut at = offset.min(text.len());
    let bytes = text.as_bytes();
    while at < bytes.len() && bytes[at].is_ascii_whitespace() {
        at += 1;
    }
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// A `file:line:column: message` error at byte `offset` of `text`.
pub fn error_at(path: &Path, text: &str, offset: usize, message: String) -> ScenarioError {
    let (line, column) = line_column(text, offset);
    ScenarioError::Syntax { path: path.to_path_buf(), line, column, message }
}

/// Where the reader is: the elements that matter, by what they hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ctx {
    /// Any element dentlab does not read.
    Other,
    Definitions,
    ShipBlueprints,
    ShipBlueprint,
    CubeGrids,
    CubeGrid,
    PositionAndOrientation,
    CubeBlocks,
    Block,
    /// An element whose text is read (`SubtypeName`, `DisplayName`, `GridSizeEnum`).
    Text(TextField),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TextField {
    DisplayName,
    GridSize,
    Subtype,
}

/// Reads a blueprint file: refuses a file over [`MAX_BLUEPRINT_BYTES`] by its length before
/// reading it, and anything but UTF-8 text.
pub fn read_blueprint_file(path: &Path) -> Result<(String, Blueprint), ScenarioError> {
    let text = crate::scenario::read_text_file(path, MAX_BLUEPRINT_BYTES)?;
    let bp = parse_blueprint(path, &text)?;
    Ok((text, bp))
}

/// Parses blueprint text (`path` names it in errors).
pub fn parse_blueprint(path: &Path, text: &str) -> Result<Blueprint, ScenarioError> {
    // A byte-order mark is not part of the document.
    let body = text.strip_prefix('\u{feff}').unwrap_or(text);
    let shift = text.len() - body.len();
    let fail = |offset: usize, message: String| error_at(path, text, offset + shift, message);
    let mut reader = quick_xml::Reader::from_str(body);
    let mut stack: Vec<(Ctx, usize)> = Vec::new();
    let mut bp = Blueprint::default();
    let mut blueprints = 0usize;
    let mut root_seen = false;
    let mut block: Option<BlueprintBlock> = None;
    let mut grid: Option<BlueprintGrid> = None;
    let mut text_buf = String::new();
    loop {
        let start = reader.buffer_position() as usize;
        let event = match reader.read_event() {
            Ok(e) => e,
            Err(e) => {
                let at = reader.error_position() as usize;
                return Err(fail(at, format!("not well-formed XML: {e}")));
            }
        };
        let parent = stack.last().map(|&(c, _)| c);
        let empty = matches!(event, Event::Empty(_));
        match event {
            Event::DocType(_) => {
                return Err(fail(
                    start,
                    "a document type declaration (<!DOCTYPE ...>) is refused: blueprints have \
                     none, and dentlab declares, expands and fetches no entities"
                        .into(),
                ));
            }
            Event::Start(e) | Event::Empty(e) => {
                let name = e.local_name();
                let name = name.as_ref();
                let ctx = match (parent, name) {
                    (None, b"Definitions") => Ctx::Definitions,
                    (None, _) => {
                        let n = String::from_utf8_lossy(name);
                        return Err(fail(
                            start,
                            format!(
                                "not a ship blueprint: the root element is <{n}>, expected \
                                 <Definitions> (Definitions/ShipBlueprints/ShipBlueprint)"
                            ),
                        ));
                    }
                    (Some(Ctx::Definitions), b"ShipBlueprints") => Ctx::ShipBlueprints,
                    (Some(Ctx::ShipBlueprints), b"ShipBlueprint") => {
                        blueprints += 1;
                        if blueprints == 1 { Ctx::ShipBlueprint } else { Ctx::Other }
                    }
                    (Some(Ctx::ShipBlueprint), b"Id") => {
                        if let Some(v) = attr(&e, b"Subtype").map_err(|m| fail(start, m))? {
                            bp.name = check_name(&v, "Id Subtype").map_err(|m| fail(start, m))?;
                        }
                        Ctx::Other
                    }
                    (Some(Ctx::ShipBlueprint), b"DisplayName") => Ctx::Text(TextField::DisplayName),
                    (Some(Ctx::ShipBlueprint), b"CubeGrids") => Ctx::CubeGrids,
                    (Some(Ctx::CubeGrids), b"CubeGrid") => {
                        if bp.grids.len() >= crate::scenario::MAX_GRIDS {
                            return Err(fail(
                                start,
                                format!(
                                    "more than {} grids (the scenario limit)",
                                    crate::scenario::MAX_GRIDS
                                ),
                            ));
                        }
                        grid = Some(BlueprintGrid {
                            size: GridSize::Large,
                            position: [0.0; 3],
                            forward: [0.0, 0.0, -1.0],
                            up: [0.0, 1.0, 0.0],
                            blocks: Vec::new(),
                            offset: start + shift,
                        });
                        Ctx::CubeGrid
                    }
                    (Some(Ctx::CubeGrid), b"GridSizeEnum") => Ctx::Text(TextField::GridSize),
                    (Some(Ctx::CubeGrid), b"PositionAndOrientation") => Ctx::PositionAndOrientation,
                    (
                        Some(Ctx::PositionAndOrientation),
                        which @ (b"Position" | b"Forward" | b"Up"),
                    ) => {
                        let what = String::from_utf8_lossy(which).into_owned();
                        let v = vector_f64(&e, &what).map_err(|m| fail(start, m))?;
                        if let Some(g) = grid.as_mut() {
                            match which {
                                b"Position" => g.position = v,
                                b"Forward" => g.forward = v,
                                _ => g.up = v,
                            }
                        }
                        Ctx::Other
                    }
                    (Some(Ctx::CubeGrid), b"CubeBlocks") => Ctx::CubeBlocks,
                    (Some(Ctx::CubeBlocks), _) => {
                        let class = match attr(&e, b"xsi:type").map_err(|m| fail(start, m))? {
                            Some(v) => check_name(&v, "xsi:type").map_err(|m| fail(start, m))?,
                            None => String::new(),
                        };
                        block = Some(BlueprintBlock {
                            subtype: String::new(),
                            class,
                            min: [0; 3],
                            forward: GameDirection::Forward,
                            up: GameDirection::Up,
                            color_hsv: None,
                            offset: start + shift,
                        });
                        Ctx::Block
                    }
                    (Some(Ctx::Block), b"SubtypeName") => Ctx::Text(TextField::Subtype),
                    (Some(Ctx::Block), b"Min") => {
                        let m = min_cube(&e).map_err(|m| fail(start, m))?;
                        if let Some(b) = block.as_mut() {
                            b.min = m;
                        }
                        Ctx::Other
                    }
                    (Some(Ctx::Block), b"BlockOrientation") => {
                        let (f, u) = orientation(&e).map_err(|m| fail(start, m))?;
                        if let Some(b) = block.as_mut() {
                            b.forward = f;
                            b.up = u;
                        }
                        Ctx::Other
                    }
                    (Some(Ctx::Block), b"ColorMaskHSV") => {
                        if let Some(b) = block.as_mut() {
                            b.color_hsv = vector_f64(&e, "ColorMaskHSV")
                                .ok()
                                .map(|v| v.map(|c| c as f32))
                                .filter(|v| v.iter().all(|c| c.is_finite()));
                        }
                        Ctx::Other
                    }
                    _ => Ctx::Other,
                };
                if ctx == Ctx::Definitions {
                    if root_seen {
                        return Err(fail(start, "a second root element".into()));
                    }
                    root_seen = true;
                }
                if matches!(ctx, Ctx::Text(_)) {
                    text_buf.clear();
                }
                if empty {
                    close(ctx, &mut grid, &mut block, &mut bp, &text_buf)
                        .map_err(|m| fail(start, m))?;
                } else {
                    if stack.len() >= MAX_DEPTH {
                        return Err(fail(
                            start,
                            format!("elements nested deeper than {MAX_DEPTH}"),
                        ));
                    }
                    stack.push((ctx, start));
                }
            }
            Event::End(_) => {
                let Some((ctx, at)) = stack.pop() else {
                    return Err(fail(start, "a closing tag with no opening tag".into()));
                };
                close(ctx, &mut grid, &mut block, &mut bp, &text_buf).map_err(|m| fail(at, m))?;
            }
            Event::Text(t) => {
                let s = t.decode().map_err(|e| fail(start, format!("text: {e}")))?;
                match parent {
                    None if s.trim().is_empty() => {}
                    None => {
                        return Err(fail(
                            start,
                            "not XML: text outside any element (a blueprint is an XML file \
                             starting <?xml or <Definitions>)"
                                .into(),
                        ));
                    }
                    Some(Ctx::Text(_)) => {
                        push_text(&mut text_buf, &s).map_err(|m| fail(start, m))?
                    }
                    _ => {}
                }
            }
            Event::CData(t) => {
                if let Some(Ctx::Text(_)) = parent {
                    let s = t.decode().map_err(|e| fail(start, format!("text: {e}")))?;
                    push_text(&mut text_buf, &s).map_err(|m| fail(start, m))?;
                }
            }
            Event::GeneralRef(r) => {
                let c = entity(&r).map_err(|m| fail(start, m))?;
                if parent.is_none() {
                    return Err(fail(start, "not XML: a reference outside any element".into()));
                }
                if let Some(Ctx::Text(_)) = parent {
                    push_text(&mut text_buf, c.encode_utf8(&mut [0; 4]))
                        .map_err(|m| fail(start, m))?;
                }
            }
            Event::Decl(_) | Event::PI(_) | Event::Comment(_) => {}
            Event::Eof => {
                if let Some(&(_, at)) = stack.last() {
                    return Err(fail(at, "the file ends inside this element".into()));
                }
                break;
            }
        }
    }
    if !root_seen {
        return Err(fail(
            0,
            "not a ship blueprint: no <Definitions> element (is it XML at all?)".into(),
        ));
    }
    if blueprints == 0 {
        return Err(fail(
            0,
            "not a ship blueprint: no Definitions/ShipBlueprints/ShipBlueprint".into(),
        ));
    }
    if bp.grids.is_empty() {
        return Err(fail(
            0,
            "not a ship blueprint: its ShipBlueprint has no CubeGrids/CubeGrid".into(),
        ));
    }
    bp.more_blueprints = blueprints - 1;
    Ok(bp)
}

/// What closing an element of `ctx` completes.
fn close(
    ctx: Ctx,
    grid: &mut Option<BlueprintGrid>,
    block: &mut Option<BlueprintBlock>,
    bp: &mut Blueprint,
    text: &str,
) -> Result<(), String> {
    let text = text.trim();
    match ctx {
        Ctx::Text(TextField::DisplayName) => bp.display_name = check_name(text, "DisplayName")?,
        Ctx::Text(TextField::Subtype) => {
            if let Some(b) = block.as_mut() {
                b.subtype = check_name(text, "SubtypeName")?;
            }
        }
        Ctx::Text(TextField::GridSize) => {
            if let Some(g) = grid.as_mut() {
                g.size = match text {
                    "Large" => GridSize::Large,
                    "Small" => GridSize::Small,
                    other => {
                        return Err(format!(
                            "GridSizeEnum {other:?} is not Large (2.5 m cubes) or Small (0.5 m)"
                        ));
                    }
                };
            }
        }
        Ctx::Block => {
            if bp.block_count as u64 >= crate::scenario::MAX_BLOCKS {
                return Err(format!(
                    "more than {} blocks in the blueprint (the scenario limit)",
                    crate::scenario::MAX_BLOCKS
                ));
            }
            if let (Some(b), Some(g)) = (block.take(), grid.as_mut()) {
                g.blocks.push(b);
                bp.block_count += 1;
            }
        }
        Ctx::CubeGrid => {
            if let Some(g) = grid.take() {
                bp.grids.push(g);
            }
        }
        _ => {}
    }
    Ok(())
}

fn push_text(buf: &mut String, s: &str) -> Result<(), String> {
    if buf.len() + s.len() > MAX_NAME_BYTES {
        return Err(format!("a name longer than {MAX_NAME_BYTES} bytes"));
    }
    buf.push_str(s);
    Ok(())
}

fn check_name(s: &str, what: &str) -> Result<String, String> {
    if s.len() > MAX_NAME_BYTES {
        return Err(format!("{what} is longer than {MAX_NAME_BYTES} bytes"));
    }
    Ok(s.to_string())
}

/// The character a reference stands for: a character reference or one of the five
/// predefined entities; any other name is refused (no entity is ever declared).
fn entity(r: &BytesRef<'_>) -> Result<char, String> {
    if r.is_char_ref() {
        return match r.resolve_char_ref() {
            Ok(Some(c)) => Ok(c),
            _ => Err("a character reference that is no character".into()),
        };
    }
    let name = r.decode().map_err(|e| e.to_string())?;
    Ok(match name.as_ref() {
        "amp" => '&',
        "lt" => '<',
        "gt" => '>',
        "quot" => '"',
        "apos" => '\'',
        other => {
            return Err(format!(
                "the entity &{other}; is not one of XML's five (&amp; &lt; &gt; &quot; &apos;): \
                 dentlab expands no declared entities"
            ));
        }
    })
}

/// An attribute's value with its references resolved, if present.
fn attr(e: &BytesStart<'_>, key: &[u8]) -> Result<Option<String>, String> {
    for a in e.attributes() {
        let a = a.map_err(|err| format!("a malformed attribute: {err}"))?;
        if a.key.as_ref() == key {
            let v = a
                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map_err(|err| format!("attribute {}: {err}", String::from_utf8_lossy(key)))?;
            if v.len() > MAX_NAME_BYTES {
                return Err(format!(
                    "attribute {} is longer than {MAX_NAME_BYTES} bytes",
                    String::from_utf8_lossy(key)
                ));
            }
            return Ok(Some(v.into_owned()));
        }
    }
    Ok(None)
}

/// `Min x= y= z=`: every coordinate given, an integer of at most ±10⁵ cubes (a 2.5 m cube
/// that far out is 2.5 × 10⁵ m away; dentlab's cells reach ±2.6 × 10⁵ m).
fn min_cube(e: &BytesStart<'_>) -> Result<[i32; 3], String> {
    const MAX: i64 = 100_000;
    let mut out = [0; 3];
    for (i, k) in ["x", "y", "z"].into_iter().enumerate() {
        let v = attr(e, k.as_bytes())?.ok_or_else(|| {
            format!("Min has no {k} coordinate (expected <Min x=\"..\" y=\"..\" z=\"..\" />)")
        })?;
        let n: i64 = v
            .trim()
            .parse()
            .map_err(|_| format!("Min {k}={v:?} is not an integer (the block's minimum cube)"))?;
        if !(-MAX..=MAX).contains(&n) {
            return Err(format!("Min {k}={n} is beyond ±{MAX} cubes"));
        }
        out[i] = n as i32;
    }
    Ok(out)
}

/// `x= y= z=` as finite numbers (a missing one is 0, as the game writes none of a zero).
fn vector_f64(e: &BytesStart<'_>, what: &str) -> Result<[f64; 3], String> {
    let mut out = [0.0; 3];
    for (i, k) in ["x", "y", "z"].into_iter().enumerate() {
        if let Some(v) = attr(e, k.as_bytes())? {
            let n: f64 =
                v.trim().parse().map_err(|_| format!("{what} {k}={v:?} is not a number"))?;
            if !n.is_finite() || n.abs() > 1e9 {
                return Err(format!("{what} {k}={v:?} is not a finite number within ±10⁹"));
            }
            out[i] = n;
        }
    }
    Ok(out)
}

/// `BlockOrientation Forward= Up=` (each Forward/Up when absent), perpendicular.
fn orientation(e: &BytesStart<'_>) -> Result<(GameDirection, GameDirection), String> {
    let read = |k: &str, default: GameDirection| -> Result<GameDirection, String> {
        match attr(e, k.as_bytes())? {
            None => Ok(default),
            Some(v) => GameDirection::parse(v.trim()).ok_or_else(|| {
                format!(
                    "BlockOrientation {k}={v:?} is not one of Forward, Backward, Left, Right, Up, \
                     Down"
                )
            }),
        }
    };
    let f = read("Forward", GameDirection::Forward)?;
    let u = read("Up", GameDirection::Up)?;
    let (a, b) = (f.vector(), u.vector());
    if a[0] * b[0] + a[1] * b[1] + a[2] * b[2] != 0 {
        return Err(format!("BlockOrientation Forward={f:?} and Up={u:?} are not perpendicular"));
    }
    Ok((f, u))
}
