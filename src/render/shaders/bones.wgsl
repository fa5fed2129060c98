// The bone lattice of one grid and the deformation of a mesh point: the same function as
// `BoneStorage::sample` (components/src/bones.rs), term for term and in the same order.

// Bone spacing in metres (BONE_SPACING_M) and bones per chunk edge.
const BONE_SPACING_M: f32 = 1.0;
const CHUNK_EDGE: i32 = 8;
const CHUNK_BONES: i32 = 512;

struct GridInfo {
    // First chunk of the dense box of chunks held on the GPU (chunk coordinates).
    chunk_lo: vec4<i32>,
    // Chunks in the box along each axis.
    chunk_dims: vec4<i32>,
};

@group(1) @binding(0) var<uniform> grid: GridInfo;
// Per bone: offset in metres (xyz) and the code of the trigger that moved it last (w, 0 =
// never). Chunk by chunk in (z, y, x) order of the box, each chunk's bones in (z, y, x) order.
@group(1) @binding(1) var<storage, read> bones: array<vec4<f32>>;

// Offset and cause of bone `b`; zero for bones outside the box (never stored: at rest).
fn bone_at(b: vec3<i32>) -> vec4<f32> {
    // Arithmetic shift and mask: floor division and Euclidean remainder by 8.
    let rel = (b >> vec3<u32>(3u)) - grid.chunk_lo.xyz;
    let dims = grid.chunk_dims.xyz;
    if any(rel < vec3<i32>(0)) || any(rel >= dims) {
        return vec4<f32>(0.0);
    }
    let l = b & vec3<i32>(CHUNK_EDGE - 1);
    let chunk = (rel.z * dims.y + rel.y) * dims.x + rel.x;
    return bones[chunk * CHUNK_BONES + (l.z * CHUNK_EDGE + l.y) * CHUNK_EDGE + l.x];
}

// The trilinear interpolation of the offsets of the 8 bones of the lattice cell containing
// `x` (grid metres).
fn sample_offset(x: vec3<f32>) -> vec3<f32> {
    let g = x / BONE_SPACING_M;
    let base = floor(g);
    let f = g - base;
    let b = vec3<i32>(base);
    var acc = vec3<f32>(0.0);
    // Fast path: the whole lattice cell inside one stored chunk (7 cells in 8 along each
    // axis), its 8 bones at fixed strides from the first.
    let rel = (b >> vec3<u32>(3u)) - grid.chunk_lo.xyz;
    let dims = grid.chunk_dims.xyz;
    let l = b & vec3<i32>(CHUNK_EDGE - 1);
    if all(l < vec3<i32>(CHUNK_EDGE - 1)) && all(rel >= vec3<i32>(0)) && all(rel < dims) {
        let first = ((rel.z * dims.y + rel.y) * dims.x + rel.x) * CHUNK_BONES
            + (l.z * CHUNK_EDGE + l.y) * CHUNK_EDGE + l.x;
        for (var corner = 0; corner < 8; corner++) {
            let o = vec3<i32>(corner & 1, (corner >> 1u) & 1, (corner >> 2u) & 1);
            let w = select(vec3<f32>(1.0) - f, f, o == vec3<i32>(1));
            let i = first + (o.z * CHUNK_EDGE + o.y) * CHUNK_EDGE + o.x;
            acc += bones[i].xyz * (w.x * w.y * w.z);
        }
        return acc;
    }
    for (var corner = 0; corner < 8; corner++) {
        let o = vec3<i32>(corner & 1, (corner >> 1u) & 1, (corner >> 2u) & 1);
        let w = select(vec3<f32>(1.0) - f, f, o == vec3<i32>(1));
        acc += bone_at(b + o).xyz * (w.x * w.y * w.z);
    }
    return acc;
}

// Per-vertex colour of the causes of the 8 bones around `x`, weighted like the offsets.
fn sample_cause_colour(x: vec3<f32>) -> vec3<f32> {
    let g = x / BONE_SPACING_M;
    let base = floor(g);
    let f = g - base;
    let b = vec3<i32>(base);
    var acc = vec3<f32>(0.0);
    for (var corner = 0; corner < 8; corner++) {
        let o = vec3<i32>(corner & 1, (corner >> 1u) & 1, (corner >> 2u) & 1);
        let w = select(vec3<f32>(1.0) - f, f, o == vec3<i32>(1));
        acc += cause_colour(u32(bone_at(b + o).w)) * (w.x * w.y * w.z);
    }
    return acc;
}

// Colour of a trigger code (Trigger::number: 1 destruction, 2 explosion, 3 projectile,
// 4 impact, 5 repair; 0 never moved).
fn cause_colour(code: u32) -> vec3<f32> {
    switch code {
        case 1u: { return vec3<f32>(0.90, 0.20, 0.15); }
        case 2u: { return vec3<f32>(1.00, 0.62, 0.05); }
        case 3u: { return vec3<f32>(0.20, 0.45, 0.95); }
        case 4u: { return vec3<f32>(0.25, 0.80, 0.30); }
        case 5u: { return vec3<f32>(0.75, 0.35, 0.90); }
        default: { return vec3<f32>(0.55, 0.55, 0.55); }
    }
}
