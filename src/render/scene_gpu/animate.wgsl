// Moving objects: each frame, every vertex of the scene at rest (its pose at t = 0, uploaded
// once) is transformed by its mesh's matrix into the vertex buffer the other passes read, so
// the voxels and A-buffers are rebuilt from the moved geometry. Prepended by vertex.wgsl.

struct MeshTransform {
    position: mat4x4<f32>,
    // The inverse transpose, for normals.
    normal: mat4x4<f32>,
}

@group(0) @binding(0) var<storage, read> rest: array<Vertex>;
@group(0) @binding(1) var<storage, read> transforms: array<MeshTransform>;
@group(0) @binding(2) var<storage, read_write> moved: array<Vertex>;

const GROUP: u32 = 64u;

@compute @workgroup_size(64)
fn animate(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    // Two-dimensional dispatch: a large scene needs more than 65,535 groups.
    let i = id.y * groups.x * GROUP + id.x;
    if i >= arrayLength(&rest) {
        return;
    }
    var v = rest[i];
    let m = transforms[v.mesh];
    v.position = (m.position * vec4<f32>(v.position, 1.0)).xyz;
    let n = (m.normal * vec4<f32>(v.normal, 0.0)).xyz;
    v.normal = select(v.normal, normalize(n), dot(n, n) > 1e-20);
    moved[i] = v;
}
