// Test pass: deform points with the shader's sample_offset, to compare with the CPU.

@group(0) @binding(0) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> offsets: array<vec4<f32>>;

@compute @workgroup_size(64)
fn cs_sample(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&points) {
        return;
    }
    offsets[i] = vec4<f32>(sample_offset(points[i].xyz), 0.0);
}
