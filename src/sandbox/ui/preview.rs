//! What every tool will touch, drawn under the cursor before the click, and the bodies in
//! flight (projectiles and thrown bodies) drawn while they exist.
//!
//! A preview starts from the very action a click would make ([`act`]) and follows it with
//! the rules' own functions: the block hit and its integrity, [`round_path`] for a round
//! ([`for_each_cell_within`](dentlab_systems::traverse::for_each_cell_within) and
//! [`damage_outcome`]), [`impact_response`] for an impact, [`impactor_flight`] (the impact
//! phase's own step) for a throw, [`explosion_destroys`] for an explosion, the grid's own
//! [`BlockGrid::check_free`] for a placed block. It is computed again only when the hovered
//! hit, the tool, its parameters, the camera's eye, the configuration or the world's state
//! change, and its work is bounded by the grid (the walks by the grid's box, the explosion
//! test by one pass over its blocks); at most [`MAX_OUTLINES`] outlines are kept.

use super::SandboxUi;
use super::inspect::cell_text;
use crate::sandbox::tools::{Tool, ToolAction, ToolParams, act, place_min};
use crate::sandbox::view::Hit;
use bevy_ecs::world::World;
use dentlab_components::config::SimulationConfiguration;
use dentlab_systems::damage::damage_outcome;
use dentlab_systems::explosion::explosion_destroys;
use dentlab_systems::impact::{
    IMPACTOR_MAX_AGE_S, ImpactResponse, impact_response, impactor_flight,
};
use dentlab_systems::prelude::*;
use dentlab_systems::projectile::round_path;
use egui::{Color32, Pos2, Stroke, Vec2};
use glam::{IVec3, Vec3};
use std::collections::{BTreeMap, VecDeque};

/// The most block outlines a preview keeps (and draws): an explosion over a large grid may
/// destroy more; the label then gives the whole count.
pub const MAX_OUTLINES: usize = 2048;

/// The most bodies in flight drawn in one frame (the first by spawn number).
pub const MAX_DRAWN_FLIGHTS: usize = 512;

/// Positions kept in a body's trail (one a tick).
pub const TRAIL_TICKS: usize = 16;

/// What an outlined block is in a preview.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// The block the tool would act on.
    Target,
    /// Where Place would put a block: free.
    Ghost,
    /// Where Place would put a block, but it cannot go there.
    Refused,
    /// A block a round would hit and not destroy (it stops there).
    Hit,
    /// A block that would be destroyed (by a round, or by the explosion).
    Destroyed,
}

/// One block outlined: its box (the whole block, however many cells) in grid metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    /// The block's minimum corner, grid metres.
    pub min_m: Vec3,
    /// Its maximum corner, grid metres.
    pub max_m: Vec3,
    /// Its minimum cell.
    pub min_cell: IVec3,
    /// What it is.
    pub mark: Mark,
    /// Its place in order along a round's path (1 first), if any.
    pub number: Option<u32>,
}

impl Outline {
    fn of(min_cell: IVec3, size: BlockSize, mark: Mark, number: Option<u32>) -> Self {
        Self {
            min_m: min_cell.as_vec3() * CELL_SIZE_M,
            max_m: (min_cell + IVec3::splat(size.cells())).as_vec3() * CELL_SIZE_M,
            min_cell,
            mark,
            number,
        }
    }
}

/// How an impact of the tool's impulse lands on the impulse curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImpactBand {
    /// Below `MinCosmeticDeformationImpulse`: nothing happens.
    Nothing,
    /// A cosmetic dent of this strength, 0..=1.
    Cosmetic(f32),
    /// Above `MaxCosmeticDeformationImpulse` (below the damage threshold): the full dent,
    /// clamped.
    Clamped,
    /// At or above the damage threshold: this much damage.
    Damage(f32),
}

/// What a tool would touch from the hovered point, as data (what is drawn, and what tests
/// assert).
#[derive(Clone, Debug, PartialEq)]
pub struct Preview {
    /// The tool.
    pub tool: Tool,
    /// Blocks outlined (at most [`MAX_OUTLINES`]).
    pub outlines: Vec<Outline>,
    /// The words in the label beside it.
    pub label: String,
    /// False when the tool would do nothing there (a refused input, a block that cannot be
    /// placed, a cell with no block): drawn red.
    pub ok: bool,
    /// A polyline in grid metres: a round's ray from its origin to where it stops, a thrown
    /// body's flight to where it lands.
    pub path: Vec<Vec3>,
    /// Where the round stops, the body lands, or the impact or explosion is.
    pub point: Option<Vec3>,
    /// An impact's or a landing's normal at [`Self::point`] (drawn as an arrow); for an
    /// explosion, the normal of the rings' plane.
    pub normal: Option<Vec3>,
    /// An impact's band on the impulse curve.
    pub band: Option<ImpactBand>,
    /// An explosion's rings: radius in metres and its label in % of the full effect.
    pub rings: Vec<(f32, String)>,
    /// Blocks the action would destroy, all of them (the outlines may hold fewer).
    pub destroyed: usize,
}

impl Preview {
    fn new(tool: Tool) -> Self {
        Self {
            tool,
            outlines: Vec::new(),
            label: String::new(),
            ok: true,
            path: Vec::new(),
            point: None,
            normal: None,
            band: None,
            rings: Vec::new(),
            destroyed: 0,
        }
    }
}

/// What a body in flight is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Body {
    /// A projectile.
    Round,
    /// A thrown body (impactor).
    Thrown,
}

/// A body in flight as the last frame saw it.
#[derive(Clone, Debug, PartialEq)]
pub struct Flight {
    /// What it is.
    pub body: Body,
    /// Its spawn number.
    pub id: u64,
    /// Where it is, grid metres.
    pub position_m: Vec3,
    /// Its velocity, m/s.
    pub velocity_mps: Vec3,
    /// Its radius (0 for a round), metres.
    pub radius_m: f32,
    /// Its last positions, oldest first, one a tick (at most [`TRAIL_TICKS`], the current
    /// one last).
    pub trail: Vec<Vec3>,
}

/// What the preview and the flights were last computed from.
#[derive(Clone, Debug, PartialEq)]
struct Key {
    tool: Tool,
    params: ToolParams,
    hit: Hit,
    eye: Vec3,
    config: SimulationConfiguration,
    generation: u64,
    tick: u64,
    hash: u64,
}

/// The previews' cache and the trails of the bodies in flight.
#[derive(Default)]
pub(super) struct PreviewState {
    key: Option<Key>,
    preview: Option<Preview>,
    flights: Vec<Flight>,
    trails: BTreeMap<(Body, u64), VecDeque<Vec3>>,
    trails_of: Option<(u64, u64)>,
}

impl SandboxUi {
    /// What the current tool would touch at the hovered point (as the last frame computed
    /// it), `None` with nothing hovered or for Inspect.
    pub fn preview(&self) -> Option<&Preview> {
        self.previews.preview.as_ref()
    }

    /// The bodies in flight the last frame drew (at most [`MAX_DRAWN_FLIGHTS`]).
    pub fn in_flight(&self) -> &[Flight] {
        &self.previews.flights
    }

    /// What the current tool would touch at `hit`, seen from the camera (computed now, not
    /// cached).
    pub fn preview_at(&mut self, hit: &Hit) -> Option<Preview> {
        let eye = self.orbit.camera().eye;
        let config = self.session.config().clone();
        preview_of(self.tool, &self.params, hit, eye, &config, &mut self.session.built.sim.world)
    }

    /// Brings the preview and the flights up to date and draws them (the viewport calls it
    /// once a frame, after the hover is known).
    /// `to_screen` projects world metres; `hover_to_screen` the hovered grid's metres (the
    /// preview's).
    pub(super) fn preview_ui(
        &mut self,
        painter: &egui::Painter,
        to_screen: &dyn Fn(Vec3) -> Option<Pos2>,
        hover_to_screen: &dyn Fn(Vec3) -> Option<Pos2>,
    ) {
        self.update_preview();
        self.update_flights();
        if let Some(p) = &self.previews.preview {
            draw_preview(painter, hover_to_screen, p);
        }
        for f in &self.previews.flights {
            draw_flight(painter, to_screen, f);
        }
    }

    fn update_preview(&mut self) {
        let Some(hit) = self.hover.filter(|_| self.show_previews) else {
            self.previews.key = None;
            self.previews.preview = None;
            return;
        };
        let eye = self.orbit.camera().eye;
        let (generation, tick, hash) = (self.generation, self.session.tick(), self.session.hash);
        if self.previews.key.as_ref().is_some_and(|k| {
            k.tool == self.tool
                && k.hit == hit
                && k.eye == eye
                && (k.generation, k.tick, k.hash) == (generation, tick, hash)
                && k.params == self.params
                && k.config == *self.session.config()
        }) {
            return;
        }
        let key = Key {
            tool: self.tool,
            params: self.params.clone(),
            hit,
            eye,
            config: self.session.config().clone(),
            generation,
            tick,
            hash,
        };
        self.previews.preview = preview_of(
            key.tool,
            &key.params,
            &key.hit,
            key.eye,
            &key.config,
            &mut self.session.built.sim.world,
        );
        self.previews.key = Some(key);
    }

    fn update_flights(&mut self) {
        let now = (self.generation, self.session.tick());
        let w = &mut self.session.built.sim.world;
        // Bodies fly in their grid's metres; they are drawn in the world's.
        let placed = crate::world::placed_grids(w);
        let at = |g: GridId| placed.iter().find(|p| p.0 == g).map(|p| p.2).unwrap_or_default();
        let mut seen: Vec<(Body, u64, Vec3, Vec3, f32)> = Vec::new();
        let mut q = w.query::<&Projectile>();
        seen.extend(q.iter(w).map(|p| {
            let pl = at(p.grid);
            let (x, v) = (pl.to_world(p.position_m), pl.direction_to_world(p.velocity_mps));
            (Body::Round, p.id, x, v, 0.0)
        }));
        let mut q = w.query::<&Impactor>();
        seen.extend(q.iter(w).map(|b| {
            let pl = at(b.grid);
            let (x, v) = (pl.to_world(b.position_m), pl.direction_to_world(b.velocity_mps));
            (Body::Thrown, b.id, x, v, b.radius_m)
        }));
        seen.sort_by_key(|s| (s.1, s.0));
        seen.truncate(MAX_DRAWN_FLIGHTS);
        let st = &mut self.previews;
        if st.trails_of.is_some_and(|(g, t)| g != now.0 || t > now.1) {
            // A rebuilt world or a jump back: the old trails are of another run.
            st.trails.clear();
        }
        let new_tick = st.trails_of != Some(now);
        st.trails_of = Some(now);
        // Only the bodies still in flight keep a trail.
        let mut old = std::mem::take(&mut st.trails);
        st.flights.clear();
        for (body, id, position_m, velocity_mps, radius_m) in seen {
            let trail = st
                .trails
                .entry((body, id))
                .or_insert_with(|| old.remove(&(body, id)).unwrap_or_default());
            if new_tick || trail.is_empty() {
                trail.push_back(position_m);
                while trail.len() > TRAIL_TICKS {
                    trail.pop_front();
                }
            }
            st.flights.push(Flight {
                body,
                id,
                position_m,
                velocity_mps,
                radius_m,
                trail: trail.iter().copied().collect(),
            });
        }
    }
}

/// The block of `grid` at `cell` and its integrity.
fn block_and_hp(w: &World, grid: &BlockGrid, cell: IVec3) -> Option<(Block, f32)> {
    let (e, b) = grid.block_at(cell)?;
    Some((b, w.get::<Integrity>(e).map_or(0.0, |i| i.0)))
}

/// "light_armor 1 m, integrity 160 of 160".
fn block_words(config: &SimulationConfiguration, b: &Block, hp: f32) -> String {
    let def = config.block(b.kind);
    format!("{} {}, integrity {} of {}", def.name, b.size, number(hp), number(def.integrity))
}

/// A number as a person reads it: whole numbers without decimals.
fn number(v: f32) -> String {
    if v == v.round() && v.abs() < 1e9 { format!("{v:.0}") } else { format!("{v:.2}") }
}

/// What `tool` with `params` would touch at `hit` seen from `eye`, under `config`, in
/// `world`: `None` for Inspect or a hit on no grid.
pub fn preview_of(
    tool: Tool,
    params: &ToolParams,
    hit: &Hit,
    eye: Vec3,
    config: &SimulationConfiguration,
    world: &mut World,
) -> Option<Preview> {
    if tool == Tool::Inspect {
        return None;
    }
    let dt = world.get_resource::<FixedStep>().map_or(1.0 / 60.0, |s| s.0);
    // The eye in the hit grid's metres, as everything the preview shows.
    let eye = crate::world::placement_of(world, hit.grid).to_grid(eye);
    let mut q = world.query::<(&GridId, &BlockGrid)>();
    let w: &World = world;
    let (_, grid) = q.iter(w).find(|(id, _)| **id == hit.grid)?;
    let integrity = |e: bevy_ecs::entity::Entity| w.get::<Integrity>(e).map(|i| i.0);
    let mut p = Preview::new(tool);
    let action = act(tool, params, hit, eye, config);
    match action {
        ToolAction::Refused(why) => {
            p.ok = false;
            p.label = why;
            if tool == Tool::Place {
                // Where it would have gone, red.
                let at = place_min(params.place_size, hit);
                p.outlines.push(Outline::of(at, params.place_size, Mark::Refused, None));
            }
        }
        ToolAction::Place(crate::scenario::BlockSpec::Block { kind, size, at }) => {
            let min = IVec3::new(at.0, at.1, at.2);
            let b = Block { min, size, kind: BlockKindId(0) };
            match grid.check_free(&b) {
                Ok(()) => {
                    p.label = format!("place {kind} {size} at cell {}", cell_text(min));
                    p.outlines.push(Outline::of(min, size, Mark::Ghost, None));
                }
                Err(PlaceError::Overlap { other_min, .. }) => {
                    p.ok = false;
                    let what = block_and_hp(w, grid, other_min)
                        .map(|(o, _)| format!("{} {}", config.block(o.kind).name, o.size))
                        .unwrap_or_else(|| "a block".into());
                    p.label = format!(
                        "cannot place {kind} {size} at cell {}: occupied by the {what} at cell {}",
                        cell_text(min),
                        cell_text(other_min)
                    );
                    p.outlines.push(Outline::of(min, size, Mark::Refused, None));
                }
                Err(e) => {
                    p.ok = false;
                    p.label = format!("cannot place {kind} {size}: {e}");
                    p.outlines.push(Outline::of(min, size, Mark::Refused, None));
                }
            }
        }
        ToolAction::Place(_) | ToolAction::Inspect(..) | ToolAction::None => return None,
        ToolAction::Events(events) => {
            for e in events {
                match e {
                    SimEvent::Block(b) => block_preview(&mut p, config, w, grid, &b),
                    SimEvent::FireProjectile(f) => {
                        round_preview(&mut p, config, grid, &f, &integrity)
                    }
                    SimEvent::Impact(i) => {
                        let s = &config.grid_impact_damage_settings;
                        let band = match impact_response(s, i.impulse) {
                            ImpactResponse::Ignored => ImpactBand::Nothing,
                            ImpactResponse::Cosmetic(_)
                                if i.impulse > s.max_cosmetic_deformation_impulse =>
                            {
                                ImpactBand::Clamped
                            }
                            ImpactResponse::Cosmetic(t) => ImpactBand::Cosmetic(t),
                            ImpactResponse::Damage(d) => ImpactBand::Damage(d),
                        };
                        p.label = impact_words(i.impulse, s, band);
                        p.ok = band != ImpactBand::Nothing;
                        p.point = Some(i.point_m);
                        p.normal = Some(i.normal);
                        p.band = Some(band);
                    }
                    SimEvent::ThrowImpactor(t) => {
                        let body = Impactor::thrown(&t, 0);
                        let ticks = (IMPACTOR_MAX_AGE_S / dt).ceil() as u32 + 1;
                        let f = impactor_flight(grid, &body, dt, ticks);
                        let flown = f.positions_m.len().saturating_sub(1);
                        p.path = f.positions_m;
                        match f.landing {
                            Some(l) => {
                                let s = &config.grid_impact_damage_settings;
                                let what = match impact_response(s, l.impulse) {
                                    ImpactResponse::Ignored => "below the minimum: nothing".into(),
                                    ImpactResponse::Cosmetic(t) => {
                                        format!("a cosmetic dent ({:.0} %)", t * 100.0)
                                    }
                                    ImpactResponse::Damage(d) => format!("damage {}", number(d)),
                                };
                                p.point = Some(l.point_m);
                                p.normal = Some(l.normal);
                                p.label = format!(
                                    "lands after {flown} tick(s) ({:.2} s) at ({:.2}, {:.2}, {:.2}) m: \
                                     impulse {:.0} N·s, {what}",
                                    flown as f32 * dt,
                                    l.point_m.x,
                                    l.point_m.y,
                                    l.point_m.z,
                                    l.impulse
                                );
                            }
                            None => {
                                p.ok = false;
                                p.label = format!("misses: no contact in {flown} tick(s)");
                            }
                        }
                    }
                    SimEvent::Explosion(x) => {
                        p.point = Some(x.centre_m);
                        // The plane of the rings (no arrow is drawn for an explosion).
                        p.normal = Some(hit.normal);
                        p.rings.push((0.0, "100 %".into()));
                        for (frac, level) in super::iso_rings(&x.falloff, x.radius_m) {
                            p.rings.push((x.radius_m * frac, format!("{:.0} %", level * 100.0)));
                        }
                        let gone = explosion_destroys(&x, grid, integrity);
                        p.destroyed = gone.len();
                        for b in gone.iter().take(MAX_OUTLINES) {
                            p.outlines.push(Outline::of(b.min, b.size, Mark::Destroyed, None));
                        }
                        p.label = format!(
                            "explosion of radius {} m, damage {}: {} block(s) destroyed",
                            number(x.radius_m),
                            number(x.damage),
                            gone.len()
                        );
                    }
                }
            }
        }
    }
    Some(p)
}

fn impact_words(j: f32, s: &GridImpactDamageSettingsConfiguration, band: ImpactBand) -> String {
    match band {
        ImpactBand::Nothing => format!(
            "impulse {} N·s, below the minimum {} N·s: nothing",
            number(j),
            number(s.min_cosmetic_deformation_impulse)
        ),
        ImpactBand::Cosmetic(t) => {
            format!(
                "impulse {} N·s: a cosmetic dent ({:.0} % of the full one)",
                number(j),
                t * 100.0
            )
        }
        ImpactBand::Clamped => format!(
            "impulse {} N·s, above the maximum {} N·s: the full dent (clamped)",
            number(j),
            number(s.max_cosmetic_deformation_impulse)
        ),
        ImpactBand::Damage(d) => format!(
            "impulse {} N·s, at or above the damage threshold {} N·s: damage {}",
            number(j),
            number(s.damage_impulse_threshold),
            number(d)
        ),
    }
}

fn block_preview(
    p: &mut Preview,
    config: &SimulationConfiguration,
    w: &World,
    grid: &BlockGrid,
    e: &BlockEvent,
) {
    let Some((b, hp)) = block_and_hp(w, grid, e.cell) else {
        p.ok = false;
        p.label = format!("no block at cell {}", cell_text(e.cell));
        return;
    };
    let what = match e.action {
        BlockAction::DestroyByDamage => "destroyed by damage".to_string(),
        BlockAction::Remove => "removed (no bone moves)".to_string(),
        BlockAction::Grind(a) => format!("ground by {}", number(a)),
        BlockAction::Damage(d) => {
            let (o, left) = damage_outcome(hp, d);
            if o.destroyed {
                format!("damage {}: destroyed", number(d))
            } else {
                format!("damage {}: {} left", number(d), number(left))
            }
        }
        BlockAction::Repair(f) => format!("repaired {:.0} % of the way back", f * 100.0),
    };
    p.label = format!("{}; {what}", block_words(config, &b, hp));
    p.destroyed = usize::from(matches!(e.action, BlockAction::DestroyByDamage));
    let mark = if p.destroyed > 0 { Mark::Destroyed } else { Mark::Target };
    p.outlines.push(Outline::of(b.min, b.size, mark, None));
}

fn round_preview(
    p: &mut Preview,
    config: &SimulationConfiguration,
    grid: &BlockGrid,
    f: &FireProjectile,
    integrity: &dyn Fn(bevy_ecs::entity::Entity) -> Option<f32>,
) {
    let Some(def) = config.projectiles.definitions.iter().find(|d| d.name == f.kind) else {
        p.ok = false;
        p.label = format!("no projectile type {:?}", f.kind);
        return;
    };
    let warhead = ProjectileWarhead::resolve(def, config);
    let dir = f.direction.normalize_or_zero();
    // How far it flies: its range, or its fuse's distance.
    let fuse = warhead.as_ref().and_then(|w| match w.fuse {
        Fuse::Distance(m) if m <= def.max_range_m => Some(m),
        Fuse::EndOfRange => Some(def.max_range_m),
        _ => None,
    });
    let reach = fuse.unwrap_or(def.max_range_m);
    let to = f.origin_m + dir * reach;
    let path = round_path(grid, integrity, f.origin_m, to, def.damage, warhead.is_some());
    p.path = vec![f.origin_m, path.stop_m];
    p.point = Some(path.stop_m);
    p.destroyed = path.hits.iter().filter(|h| h.destroyed).count();
    for (i, h) in path.hits.iter().enumerate().take(MAX_OUTLINES) {
        let mark = if h.destroyed { Mark::Destroyed } else { Mark::Hit };
        p.outlines.push(Outline::of(h.block.min, h.block.size, mark, Some(i as u32 + 1)));
    }
    let ends = if path.stopped_at_hit {
        format!("stops at {:.2} m", (path.stop_m - f.origin_m).length())
    } else if fuse.is_some() {
        format!("detonates in the air at {} m", number(reach))
    } else {
        format!("flies on to its range, {} m", number(reach))
    };
    // A warhead explodes where the round stops: the blocks its blast would destroy too, the
    // block hit with the integrity the round's own damage left it.
    let mut boom = String::new();
    if let Some(w) = warhead.as_ref().filter(|_| path.stopped_at_hit || fuse.is_some()) {
        let struck = path.hits.last().and_then(|h| {
            let (e, _) = grid.block_at(h.block.min)?;
            Some((e, damage_outcome(integrity(e)?, h.damage).1))
        });
        let left = |e: bevy_ecs::entity::Entity| match struck {
            Some((s, hp)) if s == e => Some(hp),
            _ => integrity(e),
        };
        let blast = explosion_destroys(&w.explosion(f.grid, path.stop_m), grid, left);
        let on_path = p.outlines.len();
        for b in &blast {
            if p.outlines.len() < MAX_OUTLINES
                && !p.outlines[..on_path].iter().any(|o| o.min_cell == b.min)
            {
                p.outlines.push(Outline::of(b.min, b.size, Mark::Destroyed, None));
            }
        }
        p.destroyed += blast.len();
        boom = format!(
            "; its warhead explodes there (radius {} m): {} more block(s) destroyed",
            number(w.radius_m),
            blast.len()
        );
    }
    p.label = format!(
        "{} (damage {}): {} block(s) hit, {} destroyed; {ends}{boom}",
        def.name,
        number(def.damage),
        path.hits.len(),
        path.hits.iter().filter(|h| h.destroyed).count()
    );
    p.ok = !path.hits.is_empty() || fuse.is_some();
}

/// Pixel sizes: readable at any zoom.
const LABEL_PX: f32 = 13.0;
const MIN_BOX_PX: f32 = 6.0;
const ARROW_MIN_PX: f32 = 24.0;
const ARROW_MAX_PX: f32 = 96.0;
const DOT_MIN_PX: f32 = 3.0;
const DOT_MAX_PX: f32 = 24.0;

fn mark_colour(m: Mark) -> Color32 {
    match m {
        Mark::Target => Color32::YELLOW,
        Mark::Ghost => Color32::from_rgb(120, 220, 255),
        Mark::Refused => Color32::from_rgb(240, 60, 50),
        Mark::Hit => Color32::from_rgb(255, 170, 40),
        Mark::Destroyed => Color32::from_rgb(255, 80, 60),
    }
}

/// The 12 edges of a box, projected; a box smaller than [`MIN_BOX_PX`] on screen gets a
/// square of that size about its centre instead. Returns where its centre is on screen.
fn draw_box(
    painter: &egui::Painter,
    to_screen: &dyn Fn(Vec3) -> Option<Pos2>,
    lo: Vec3,
    hi: Vec3,
    stroke: Stroke,
) -> Option<Pos2> {
    let corner = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let pts: Vec<Option<Pos2>> = (0..8).map(|i| to_screen(corner(i))).collect();
    let centre = to_screen((lo + hi) * 0.5)?;
    let shown: Vec<Pos2> = pts.iter().flatten().copied().collect();
    let span = egui::Rect::from_points(&shown);
    if shown.len() < 8 || span.width().max(span.height()) < MIN_BOX_PX {
        painter.rect_stroke(
            egui::Rect::from_center_size(centre, Vec2::splat(MIN_BOX_PX)),
            0.0,
            stroke,
            egui::StrokeKind::Middle,
        );
        return Some(centre);
    }
    for a in 0..8 {
        for bit in [1, 2, 4] {
            let b = a | bit;
            if b != a
                && let (Some(p), Some(q)) = (pts[a], pts[b])
            {
                painter.line_segment([p, q], stroke);
            }
        }
    }
    Some(centre)
}

/// Text on a dark box at `at`, wrapped to the viewport's width and moved inside it.
fn label(painter: &egui::Painter, at: Pos2, text: &str, colour: Color32) {
    let clip = painter.clip_rect().shrink(4.0);
    let font = egui::FontId::proportional(LABEL_PX);
    let wrap = (clip.width() - 6.0).clamp(40.0, 420.0);
    let galley = painter.layout(text.to_owned(), font, colour, wrap);
    let size = galley.size();
    let x = at.x.min(clip.right() - size.x - 3.0).max(clip.left() + 3.0);
    let y = at.y.min(clip.bottom() - size.y - 3.0).max(clip.top() + 3.0);
    let at = Pos2::new(x, y);
    let rect = egui::Rect::from_min_size(at, size).expand(3.0);
    painter.rect_filled(rect, 3.0, Color32::from_black_alpha(170));
    painter.galley(at, galley, colour);
}

fn draw_preview(painter: &egui::Painter, to_screen: &dyn Fn(Vec3) -> Option<Pos2>, p: &Preview) {
    let mut anchor = None;
    for o in &p.outlines {
        let c = mark_colour(o.mark);
        let centre = draw_box(painter, to_screen, o.min_m, o.max_m, Stroke::new(2.0, c));
        if let (Some(n), Some(s)) = (o.number, centre) {
            label(painter, s + Vec2::new(4.0, -8.0), &n.to_string(), c);
        }
        anchor = anchor.or(centre);
    }
    let line = if p.ok { Color32::from_rgb(255, 230, 120) } else { Color32::from_rgb(240, 60, 50) };
    let pts: Vec<Pos2> = p.path.iter().filter_map(|v| to_screen(*v)).collect();
    if pts.len() > 1 {
        painter.add(egui::Shape::line(pts, Stroke::new(1.5, line)));
    }
    if let Some(pt) = p.point
        && let Some(s) = to_screen(pt)
    {
        painter.circle_filled(s, 4.0, line);
        if let Some(n) = p.normal.filter(|_| p.rings.is_empty()) {
            // The normal as an arrow, its length on screen kept between the pixel limits.
            if let Some(tip) = to_screen(pt + n.normalize_or(Vec3::Z)) {
                let d = tip - s;
                let len = d.length().clamp(ARROW_MIN_PX, ARROW_MAX_PX);
                let dir = if d.length() > 1e-3 { d / d.length() } else { Vec2::new(0.0, -1.0) };
                painter.arrow(s, dir * len, Stroke::new(2.0, line));
            }
        }
        anchor = anchor.or(Some(s));
        for (r, text) in &p.rings {
            let n = p.normal.unwrap_or(Vec3::Z).normalize_or(Vec3::Z);
            let u = n.any_orthonormal_vector();
            if let Some(q) = to_screen(pt + u * *r) {
                label(painter, q + Vec2::new(3.0, -LABEL_PX - 4.0), text, Color32::WHITE);
            }
        }
    }
    if let Some(a) = anchor {
        let colour = if p.ok { Color32::WHITE } else { Color32::from_rgb(255, 120, 110) };
        label(painter, a + Vec2::new(14.0, 10.0), &p.label, colour);
    }
}

fn draw_flight(painter: &egui::Painter, to_screen: &dyn Fn(Vec3) -> Option<Pos2>, f: &Flight) {
    let colour = match f.body {
        Body::Round => Color32::from_rgb(255, 240, 160),
        Body::Thrown => Color32::from_rgb(160, 230, 255),
    };
    let Some(s) = to_screen(f.position_m) else {
        return;
    };
    let pts: Vec<Pos2> = f.trail.iter().filter_map(|v| to_screen(*v)).collect();
    if pts.len() > 1 {
        painter.add(egui::Shape::line(pts, Stroke::new(1.5, colour.gamma_multiply(0.6))));
    }
    // Its size on screen (a round: none), kept readable.
    let r = to_screen(f.position_m + Vec3::Z * f.radius_m).map_or(0.0, |q| (q - s).length());
    painter.circle_filled(s, r.clamp(DOT_MIN_PX, DOT_MAX_PX), colour);
    // Where it will be a tenth of a second on, as a line kept between 8 and 60 px.
    if let Some(q) = to_screen(f.position_m + f.velocity_mps * 0.1) {
        let d = q - s;
        if d.length() > 1e-3 {
            painter.line_segment(
                [s, s + d / d.length() * d.length().clamp(8.0, 60.0)],
                Stroke::new(1.5, colour),
            );
        }
    }
}
