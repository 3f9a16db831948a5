//! The Rust structs that the shaders read (uniforms, parameters, vertices, lights, materials,
//! BVH nodes) have the sizes of their WGSL twins, as naga lays those out: a field added on one
//! side only fails here, not as garbage on the GPU. (The bindings also carry their sizes, which
//! wgpu checks against the shaders when it makes the pipelines.)

use std::mem::size_of;

/// Every `struct` of a WGSL file, with its size in bytes as naga lays it out.
fn wgsl_struct_sizes(source: &str) -> Vec<(String, usize)> {
    // The struct declarations alone (the files' other code needs the parts prepended to it).
    let mut decls = String::new();
    let mut rest = source;
    while let Some(start) = rest.find("\nstruct ") {
        let from = &rest[start..];
        let end = from.find("\n}").expect("a struct ends with a closing brace") + 2;
        decls.push_str(&from[..end]);
        rest = &from[end..];
    }
    let module = naga::front::wgsl::parse_str(&decls).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&decls)));
    module
        .types
        .iter()
        .filter_map(|(_, ty)| match (&ty.name, &ty.inner) {
            (Some(name), naga::TypeInner::Struct { span, .. }) => Some((name.clone(), *span as usize)),
            _ => None,
        })
        .collect()
}

#[test]
fn rust_structs_have_the_sizes_of_their_wgsl_twins() {
    let twins: [(&str, &str, usize); 13] = [
        (
            // TraceParams holds a Grid.
            concat!(
                include_str!("representation/grid.wgsl"),
                "\n",
                include_str!("trace/trace.wgsl")
            ),
            "TraceParams",
            size_of::<super::trace::TraceParams>(),
        ),
        (
            include_str!("representation/packed.wgsl"),
            "PackedParams",
            size_of::<crate::render::representation::packed::PackedParams>(),
        ),
        (
            include_str!("representation/pool_params.wgsl"),
            "PoolParams",
            size_of::<crate::render::representation::pool::PoolParams>(),
        ),
        (
            include_str!("deferred/gbuffer.wgsl"),
            "Camera",
            size_of::<crate::render::deferred::gbuffer::CameraUniform>(),
        ),
        (
            include_str!("deferred/shade.wgsl"),
            "ShadeParams",
            size_of::<crate::render::deferred::shade::ShadeParams>(),
        ),
        (
            include_str!("scene_gpu/animate.wgsl"),
            "MeshTransform",
            size_of::<crate::render::scene_gpu::animate::MeshTransform>(),
        ),
        (
            include_str!("representation/grid.wgsl"),
            "Grid",
            size_of::<crate::render::representation::grid::GridUniform>(),
        ),
        (
            include_str!("representation/voxels.wgsl"),
            "VoxelRegion",
            size_of::<crate::render::representation::voxels::VoxelRegion>(),
        ),
        (
            include_str!("scene_gpu/vertex.wgsl"),
            "Vertex",
            size_of::<super::scene_gpu::GpuVertex>(),
        ),
        (
            include_str!("shading.wgsl"),
            "PointLight",
            size_of::<super::shading::GpuLight>(),
        ),
        (
            include_str!("shading.wgsl"),
            "Material",
            size_of::<super::shading::GpuMaterial>(),
        ),
        (
            include_str!("shading.wgsl"),
            "Lighting",
            size_of::<super::shading::GpuLighting>(),
        ),
        (
            include_str!("trace/trace_bvh.wgsl"),
            "BvhNode",
            size_of::<crate::render::trace::bvh::GpuBvhNode>(),
        ),
    ];
    for (source, name, rust) in twins {
        let sizes = wgsl_struct_sizes(source);
        let wgsl = sizes
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no struct {name} in its shader ({sizes:?})"))
            .1;
        assert_eq!(rust, wgsl, "{name}: {rust} bytes in Rust, {wgsl} in WGSL");
    }
}
