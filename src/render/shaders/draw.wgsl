// Block faces skinned by the bone lattice, five ways of colouring them, and gizmo lines.

const CELL_SIZE_M: f32 = 0.25;
const VIEW_SHADED: u32 = 0u;
const VIEW_HEATMAP: u32 = 1u;
const VIEW_GIZMOS: u32 = 2u;
const VIEW_WIREFRAME: u32 = 3u;
const VIEW_CAUSE: u32 = 4u;

struct Globals {
    view_proj: mat4x4<f32>,
    // Camera position (xyz).
    eye: vec4<f32>,
    // Direction towards the light (xyz).
    light_dir: vec4<f32>,
    // x: view mode, y: heatmap full-scale offset in metres, z: how far back towards the
    // previous tick the bones are drawn (0: the last tick, 1: the one before; 1 - alpha).
    params: vec4<f32>,
    // UVs of the armour mesh's faces: face f, corner (u, v) in (0,0) (1,0) (0,1) (1,1) order,
    // two corners per vec4.
    face_uv: array<vec4<f32>, 12>,
};

@group(0) @binding(0) var<uniform> globals: Globals;
@group(0) @binding(1) var armour: texture_2d_array<f32>;
@group(0) @binding(2) var armour_sampler: sampler;
// The previous tick's bones, laid out as `bones` (the same buffer when none are kept); read by
// `sample_previous_offset`, generated from `sample_offset` (renderer.rs, draw_shader_source).
@group(1) @binding(2) var<storage, read> previous: array<vec4<f32>>;

// Where the grid sits in the world: the world directions of its x, y and z axes (entries ±1
// or 0) and the world position of its origin. Applied after the bone deformation.
struct Placement {
    x: vec4<f32>,
    y: vec4<f32>,
    z: vec4<f32>,
    translation: vec4<f32>,
};
@group(1) @binding(3) var<uniform> placement: Placement;

// A point in the grid's metres, in world metres.
fn to_world(p: vec3<f32>) -> vec3<f32> {
    return placement.x.xyz * p.x + placement.y.xyz * p.y + placement.z.xyz * p.z
        + placement.translation.xyz;
}

// A direction in the grid's axes, in world axes.
fn direction_to_world(d: vec3<f32>) -> vec3<f32> {
    return placement.x.xyz * d.x + placement.y.xyz * d.y + placement.z.xyz * d.z;
}

struct QuadIn {
    @location(0) origin: vec3<i32>,
    @location(1) packed: u32,
    @location(2) edges: u32,
};

struct FaceOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) @interpolate(flat) layer: u32,
    @location(3) offset: vec3<f32>,
    @location(4) cause: vec3<f32>,
    @location(5) st: vec2<f32>,
    @location(6) @interpolate(flat) nominal: vec3<f32>,
};

fn face_uv_corner(face: u32, corner: u32) -> vec2<f32> {
    let i = face * 4u + corner;
    let v = globals.face_uv[i / 2u];
    return select(v.xy, v.zw, (i & 1u) == 1u);
}

// Whether walking point `p` of an edge of `len` cells is a vertex: its ends always, inner
// points where the edge's nibble `mask` (bits from the edge's low end) marks them.
fn edge_vertex(mask: u32, p: u32, len: u32, reversed: bool) -> bool {
    if p == 0u || p >= len {
        return true;
    }
    let o = select(p, len - p, reversed);
    return ((mask >> (o - 1u)) & 1u) == 1u;
}

// Where vertex `vi` of a quad sits, in cells from its origin along the face's two walking
// axes (a, b), for a quad of `ea` × `eb` cells. Plain quads are a triangle strip of 4.
// Split quads are a fan of up to 16 triangles (48 vertices) from the centre to the boundary,
// walked counter-clockwise (edges b = 0, a = ea, b = eb, a = 0), with a vertex at each end
// and at each marked inner point; `masks` holds each walking edge's nibble. Unused steps
// collapse onto the centre and draw nothing.
fn quad_point(vi: u32, split: bool, ea: f32, eb: f32, masks: vec4<u32>) -> vec2<f32> {
    if !split {
        // A strip: (0,0) (1,0) (0,1) (1,1).
        return vec2<f32>(f32(vi & 1u) * ea, f32(vi >> 1u) * eb);
    }
    let seg = vi / 3u;
    let k = vi % 3u;
    let edge = seg / 4u;
    let j = seg % 4u;
    let len = u32(select(eb, ea, (edge & 1u) == 0u));
    let mask = masks[edge];
    let reversed = edge >= 2u;
    let centre = vec2<f32>(ea, eb) * 0.5;
    if k == 0u || j >= len || !edge_vertex(mask, j, len, reversed) {
        return centre;
    }
    var p = j;
    if k == 2u {
        p = j + 1u;
        while p < len && !edge_vertex(mask, p, len, reversed) {
            p += 1u;
        }
    }
    let t = f32(p);
    switch edge {
        case 0u: { return vec2<f32>(t, 0.0); }
        case 1u: { return vec2<f32>(ea, t); }
        case 2u: { return vec2<f32>(ea - t, eb); }
        default: { return vec2<f32>(0.0, eb - t); }
    }
}

@vertex
fn vs_face(@builtin(vertex_index) vi: u32, q: QuadIn) -> FaceOut {
    let face = q.packed & 7u;
    let axis = face >> 1u;
    let positive = (face & 1u) == 1u;
    let du = f32((q.packed >> 3u) & 15u);
    let dv = f32((q.packed >> 7u) & 15u);
    let u0 = f32((q.packed >> 11u) & 15u);
    let v0 = f32((q.packed >> 15u) & 15u);
    let n = f32((q.packed >> 19u) & 15u);
    let layer = q.packed >> 23u;
    let split = q.edges != 0u;
    // Edge nibbles in (u, v) terms: v = 0, u = du, v = dv, u = 0.
    let e = vec4<u32>(q.edges & 15u, (q.edges >> 4u) & 15u, (q.edges >> 8u) & 15u, (q.edges >> 12u) & 15u);

    // Faces looking down an axis walk (v, u) instead of (u, v), which turns the winding so
    // every face is counter-clockwise seen from outside.
    var off: vec2<f32>;
    if positive {
        // Walking (u, v): edges v = 0, u = du, v = dv, u = 0.
        off = quad_point(vi, split, du, dv, e);
    } else {
        // Walking (v, u): edges u = 0, v = dv, u = du, v = 0.
        off = quad_point(vi, split, dv, du, e.wzyx).yx;
    }
    let st = off / vec2<f32>(du, dv);
    let ua = (axis + 1u) % 3u;
    let va = (axis + 2u) % 3u;
    // Cell coordinates are whole numbers (or halves at a fan's centre): exact in f32, so the
    // same grid point gives bit-identical positions in every quad that has it.
    var cell = vec3<f32>(q.origin);
    cell[ua] += off.x;
    cell[va] += off.y;
    var nominal = vec3<f32>(0.0);
    nominal[axis] = select(-1.0, 1.0, positive);

    let rest = cell * CELL_SIZE_M;
    var offset = sample_offset(rest);
    // Between two ticks: the last at back = 0 (exactly, as if there were no previous), the
    // one before at back = 1 (exactly), a mix between.
    let back = globals.params.z;
    if back > 0.0 {
        let before = sample_previous_offset(rest);
        offset = select(mix(offset, before, back), before, back >= 1.0);
    }
    let world = to_world(rest + offset);

    // Texture coordinates: where the vertex sits on the block face, mapped through the
    // armour mesh's UVs of that face.
    let fu = (u0 + st.x * du) / n;
    let fv = (v0 + st.y * dv) / n;
    let uv = mix(
        mix(face_uv_corner(face, 0u), face_uv_corner(face, 1u), fu),
        mix(face_uv_corner(face, 2u), face_uv_corner(face, 3u), fu),
        fv,
    );

    var out: FaceOut;
    out.clip = globals.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.uv = uv;
    out.layer = layer;
    out.offset = offset;
    out.cause = vec3<f32>(0.0);
    if u32(globals.params.x) == VIEW_CAUSE {
        out.cause = sample_cause_colour(rest);
    }
    out.st = st;
    out.nominal = direction_to_world(nominal);
    return out;
}

// Blue → cyan → green → yellow → red over 0..1.
fn heat(t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0) * 4.0;
    let r = clamp(x - 2.0, 0.0, 1.0);
    let g = clamp(x, 0.0, 1.0) - clamp(x - 3.0, 0.0, 1.0);
    let b = 1.0 - clamp(x - 1.0, 0.0, 1.0);
    return vec3<f32>(r, g, b);
}

// Light reaching a surface of unit `normal`: one light and a hemisphere ambient.
fn light_at(normal: vec3<f32>) -> f32 {
    let l = normalize(globals.light_dir.xyz);
    let diffuse = max(dot(normal, l), 0.0);
    // Hemisphere ambient: a little more from above (z up) than from below.
    let ambient = 0.28 + 0.12 * normal.z;
    return ambient + 0.75 * diffuse;
}

// The colour of a surface point in the view: `edge` is how much of a wireframe line covers
// the pixel (0 off every line).
fn view_colour(albedo: vec3<f32>, light: f32, offset: vec3<f32>, cause: vec3<f32>, edge: f32) -> vec3<f32> {
    let mode = u32(globals.params.x);
    var colour = albedo * light;
    if mode == VIEW_HEATMAP {
        let t = length(offset) / max(globals.params.y, 1e-6);
        colour = heat(t) * (0.45 + 0.55 * light);
    } else if mode == VIEW_GIZMOS {
        colour = mix(colour, vec3<f32>(0.85), 0.55);
    } else if mode == VIEW_WIREFRAME {
        colour = mix(vec3<f32>(0.93) * (0.6 + 0.4 * light), WIRE_COLOUR, edge);
    } else if mode == VIEW_CAUSE {
        colour = cause * light;
    }
    return colour;
}

const WIRE_COLOUR: vec3<f32> = vec3<f32>(0.05, 0.08, 0.12);

@fragment
fn fs_face(in: FaceOut) -> @location(0) vec4<f32> {
    // The normal of the deformed surface, from screen-space derivatives of its position:
    // dents catch the light without a CPU remesh.
    var normal = normalize(cross(dpdx(in.world), dpdy(in.world)));
    if dot(normal, in.nominal) < 0.0 {
        normal = -normal;
    }
    let light = light_at(normal);
    let albedo = textureSample(armour, armour_sampler, in.uv, in.layer).rgb;
    let w = fwidth(in.st);
    let edge = min(in.st, vec2<f32>(1.0) - in.st) / max(w, vec2<f32>(1e-6));
    let e = 1.0 - clamp(min(edge.x, edge.y) - 0.5, 0.0, 1.0);
    return vec4<f32>(view_colour(albedo, light, in.offset, in.cause, e), 1.0);
}

// A vertex of a block model (one of a split model's, `model_split.rs`) and the instance: the
// block's minimum cell and its type's texture layer.
struct ModelIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) colour: vec4<f32>,
    @location(4) texture: u32,
    @location(5) origin: vec3<i32>,
    @location(6) layer: u32,
};

struct ModelOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) @interpolate(flat) layer: u32,
    @location(3) offset: vec3<f32>,
    @location(4) cause: vec3<f32>,
    // Where the point is drawn at rest (world metres): its flat normal against the deformed
    // one's says how a dent turns the model's own normal.
    @location(5) rest: vec3<f32>,
    @location(6) normal: vec3<f32>,
    @location(7) colour: vec3<f32>,
};

// A texture word that means "the block type's own layer" (model_split.rs, BLOCK_TYPE_LAYER).
const BLOCK_TYPE_LAYER: u32 = 0xffffffffu;

fn model_vertex(m: ModelIn) -> ModelOut {
    // As for face quads: whole-cell points are exact, so a point shared with a neighbour (a
    // box edge, a lattice plane) is deformed bit for bit alike.
    let rest = (vec3<f32>(m.origin) + m.position) * CELL_SIZE_M;
    var offset = sample_offset(rest);
    let back = globals.params.z;
    if back > 0.0 {
        let before = sample_previous_offset(rest);
        offset = select(mix(offset, before, back), before, back >= 1.0);
    }
    let world = to_world(rest + offset);
    var out: ModelOut;
    out.clip = globals.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.uv = m.uv;
    out.layer = select(m.texture, m.layer, m.texture == BLOCK_TYPE_LAYER);
    out.offset = offset;
    out.cause = vec3<f32>(0.0);
    if u32(globals.params.x) == VIEW_CAUSE {
        out.cause = sample_cause_colour(rest);
    }
    out.rest = to_world(rest);
    out.normal = direction_to_world(m.normal);
    out.colour = m.colour.rgb;
    return out;
}

@vertex
fn vs_model(m: ModelIn) -> ModelOut {
    return model_vertex(m);
}

// Wireframe lines over a model's triangles: drawn a hair nearer than the faces they edge.
@vertex
fn vs_model_edge(m: ModelIn) -> ModelOut {
    var out = model_vertex(m);
    out.clip.z -= 2e-6 * out.clip.w;
    return out;
}

// A unit vector along `v` (zero for a zero vector).
fn unit_or_zero(v: vec3<f32>) -> vec3<f32> {
    return v * inverseSqrt(max(dot(v, v), 1e-30));
}

@fragment
fn fs_model(in: ModelOut) -> @location(0) vec4<f32> {
    let own = unit_or_zero(in.normal);
    // The model's normal, turned as the surface is: by the deformed flat normal less the
    // flat normal at rest (both from screen-space derivatives, both facing the model's way).
    var bent = unit_or_zero(cross(dpdx(in.world), dpdy(in.world)));
    var resting = unit_or_zero(cross(dpdx(in.rest), dpdy(in.rest)));
    if dot(bent, own) < 0.0 {
        bent = -bent;
    }
    if dot(resting, own) < 0.0 {
        resting = -resting;
    }
    let normal = unit_or_zero(own + bent - resting);
    let light = light_at(normal);
    let albedo = textureSample(armour, armour_sampler, in.uv, in.layer).rgb * in.colour;
    return vec4<f32>(view_colour(albedo, light, in.offset, in.cause, 0.0), 1.0);
}

@fragment
fn fs_model_edge(in: ModelOut) -> @location(0) vec4<f32> {
    return vec4<f32>(WIRE_COLOUR, 1.0);
}

struct LineIn {
    @location(0) position: vec3<f32>,
    @location(1) colour: vec4<f32>,
};

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

@vertex
fn vs_line(v: LineIn) -> LineOut {
    var out: LineOut;
    out.clip = globals.view_proj * vec4<f32>(v.position, 1.0);
    out.colour = v.colour;
    return out;
}

@fragment
fn fs_line(in: LineOut) -> @location(0) vec4<f32> {
    return in.colour;
}
