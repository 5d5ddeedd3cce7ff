// The benchmarks' floor (feature `bench`): the same geometry, depth test and output as
// blinn_phong.wgsl's vs_main, with one flat color and no shading at all. The product build does
// not compile it.

@fragment
fn fs_flat() -> @location(0) vec4<f32> {
    return vec4<f32>(0.5, 0.5, 0.5, 1.0);
}
