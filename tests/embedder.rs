//! An embedder's side of the contract: a device of its own, with its own uncaptured-error
//! handler, lent to halfway through `GpuContext::from_device`, and wgpu named only through
//! `halfway::wgpu`. halfway leaves the handler alone, reports its own errors as `Result`s, and
//! draws into the embedder's texture exactly what it reads back from its own.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{Mat4, Vec3};
use halfway::wgpu;
use halfway::{Camera, ColorFormat, Error, GpuContext, GpuError, GpuRenderer, Light, Material, Scene, View, shapes};

/// The embedder's device on the adapter halfway would pick, and the count of errors its own
/// handler has heard.
fn embedders_device() -> (wgpu::Device, wgpu::Queue, wgpu::AdapterInfo, Arc<AtomicUsize>) {
    let best = halfway::list_adapters(None).into_iter().next().expect("an adapter (lavapipe)");
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    let adapter = adapters.into_iter().find(|a| a.get_info().name == best.name).expect("the adapter listed");
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).expect("a device");
    let heard = Arc::new(AtomicUsize::new(0));
    let counter = heard.clone();
    device.on_uncaptured_error(Arc::new(move |_| {
        counter.fetch_add(1, Ordering::SeqCst);
    }));
    (device, queue, adapter.get_info(), heard)
}

/// docs/shading.md's worked check: a unit sphere 5 units in front of the camera, lit along −Z with
/// k_d = 0.5 and no ambient, whose center pixel is 0.5 linear.
fn sphere_and_view(width: u32, height: u32) -> (Scene, View) {
    let mut scene = Scene::new();
    let gray = scene.add_material(Material::new(Vec3::splat(0.5), Vec3::ZERO, 1.0));
    let sphere = scene.add_mesh(shapes::uv_sphere(1.0, 64, 32, gray));
    scene.add_instance(sphere, Mat4::IDENTITY);
    scene.lights.push(Light::directional(Vec3::NEG_Z, Vec3::ONE));
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, Camera::perspective(0.6, 0.1));
    let mut view = View::new(camera, width, height);
    view.format = ColorFormat::Linear8;
    (scene, view)
}

fn texture(device: &wgpu::Device, width: u32, height: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("the embedder's"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// The RGBA bytes of `texture` (width a multiple of 64, so rows need no padding).
fn read(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture) -> Vec<u8> {
    let (width, height) = (texture.width(), texture.height());
    assert_eq!(width % 64, 0);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (width * height * 4) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(width * 4), rows_per_image: None },
        },
        texture.size(),
    );
    queue.submit([encoder.finish()]);
    buffer.slice(..).map_async(wgpu::MapMode::Read, |r| r.expect("mapped"));
    device.poll(wgpu::PollType::wait_indefinitely()).expect("polled");
    buffer.slice(..).get_mapped_range().expect("mapped range").to_vec()
}

#[test]
fn a_borrowed_device_keeps_its_owners_error_handler_and_draws_what_halfway_reads_back() {
    let (device, queue, info, heard) = embedders_device();
    let renderer = GpuRenderer::from_context(GpuContext::from_device(device.clone(), queue.clone(), Some(info)))
        .expect("halfway's pipelines on the embedder's device");

    // The embedder's own mistake (a buffer both mapped for reading and for writing) reaches the
    // embedder's handler: halfway has not replaced it.
    let _ = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("invalid on purpose"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
        mapped_at_creation: false,
    });
    assert_eq!(heard.load(Ordering::SeqCst), 1, "the embedder's handler was not called for its own error");

    // halfway's work on the device raises nothing there, and the picture is right.
    let (scene, view) = sphere_and_view(64, 33);
    let prepared = renderer.prepare(&scene).expect("prepared");
    let frame = renderer.render(&prepared, &view).expect("rendered");
    let center = frame.rgba8(32, 16).expect("an 8-bit frame");
    assert!(center[..3].iter().all(|&c| c.abs_diff(128) <= 1), "center {center:?}, expected 0.5 = 127.5/255");
    assert_eq!(center[3], 255);

    // render_into the embedder's texture: the same bytes as the frame read back.
    let target = texture(&device, 64, 33);
    let target_view = target.create_view(&Default::default());
    renderer.render_into(&prepared, &view, &target_view, wgpu::TextureFormat::Rgba8Unorm).expect("render_into");
    let drawn = read(&device, &queue, &target);
    assert!(drawn == frame.to_rgba8(ColorFormat::Linear8), "render_into drew other pixels than render read back");
    assert_eq!(heard.load(Ordering::SeqCst), 1, "halfway's own calls reached the embedder's handler");
}

#[test]
fn halfways_own_validation_errors_come_back_as_results_not_to_the_handler() {
    let (device, queue, info, heard) = embedders_device();
    let renderer = GpuRenderer::from_context(GpuContext::from_device(device.clone(), queue, Some(info)))
        .expect("halfway's pipelines on the embedder's device");
    let (scene, view) = sphere_and_view(64, 32);
    let prepared = renderer.prepare(&scene).expect("prepared");

    // A target of another size than the view: wgpu refuses the pass.
    let small = texture(&device, 16, 16);
    let result = renderer.render_into(&prepared, &view, &small.create_view(&Default::default()), small.format());
    match result {
        Err(Error::Gpu(GpuError::Wgpu(wgpu::Error::Validation { .. }))) => {}
        other => panic!("expected wgpu's validation error as GpuError::Wgpu, got {other:?}"),
    }
    assert_eq!(heard.load(Ordering::SeqCst), 0, "halfway's error went to the embedder's handler");

    // The renderer is still usable afterwards.
    let target = texture(&device, 64, 32);
    renderer
        .render_into(&prepared, &view, &target.create_view(&Default::default()), target.format())
        .expect("a fitting target renders");
    assert_eq!(heard.load(Ordering::SeqCst), 0);
}

/// `render_views` (view i + 1 drawn while view i is read back) gives each view's frame exactly
/// as `render` does: views of two sizes, a float one, one with 4 samples and one that reads
/// depth back (drawn on its own), in one call.
#[test]
fn render_views_gives_what_render_gives_view_by_view() {
    let renderer = GpuRenderer::new(&halfway::GpuOptions::default()).unwrap();
    let (scene, view) = sphere_and_view(48, 32);
    let prepared = renderer.prepare(&scene).unwrap();
    let mut views = Vec::new();
    for i in 0..7 {
        let mut v = view.clone();
        v.camera.world_from_view = Mat4::from_rotation_y(i as f32 * 0.3) * v.camera.world_from_view;
        if i % 3 == 1 {
            (v.width, v.height) = (32, 32);
        }
        match i {
            2 => v.format = ColorFormat::LinearF32,
            4 => v.samples = 4,
            5 => v.read_depth = true,
            _ => {}
        }
        views.push(v);
    }
    let frames = renderer.render_views(&prepared, &views).unwrap();
    assert_eq!(frames.len(), views.len());
    for (i, (frame, view)) in frames.iter().zip(&views).enumerate() {
        assert_eq!(*frame, renderer.render(&prepared, view).unwrap(), "view {i}");
    }
    // The views differ (the camera turns), so a frame in the wrong place would be caught.
    assert_ne!(frames[0], frames[3]);
}

/// Every adapter listed either renders float frames (a float picture, an AOV) or refuses them
/// with `GpuError::NoFloatTargets`, as its context's `can_render` says: never with a wgpu
/// validation error from deep inside. GL's llvmpipe here cannot; lavapipe can. An 8-bit
/// picture renders on each.
#[test]
fn an_adapter_without_float_targets_refuses_float_frames_by_name() {
    let (scene, view) = sphere_and_view(16, 16);
    let mut float = view.clone();
    float.format = ColorFormat::LinearF32;
    let (mut rendered, mut refused) = (0, 0);
    for (i, adapter) in halfway::list_adapters(None).iter().enumerate() {
        let options = halfway::GpuOptions::default().with_adapter_index(Some(i));
        let renderer = GpuRenderer::new(&options).expect("a renderer on a listed adapter");
        let prepared = renderer.prepare(&scene).expect("prepare");
        let name = &adapter.name;
        renderer.render(&prepared, &view).unwrap_or_else(|e| panic!("{name}: an 8-bit picture: {e}"));
        let can = renderer.context().can_render(ColorFormat::LinearF32);
        let float_picture = renderer.render(&prepared, &float).map(|_| ());
        let aov = renderer.render_aov(&prepared, &view, halfway::Aov::Depth).map(|_| ());
        for result in [float_picture, aov] {
            match result {
                Ok(()) if can => rendered += 1,
                Err(Error::Gpu(GpuError::NoFloatTargets)) if !can => refused += 1,
                other => panic!("{name} (float targets: {can}): {other:?}"),
            }
        }
    }
    // Lavapipe renders them; where GL is listed too (here), it refuses.
    assert!(rendered >= 2, "{rendered} float frames rendered, {refused} refused");
    eprintln!("{rendered} float frames rendered, {refused} refused by name");
}

/// `GpuOptions::adapter_index` takes the adapter `list_adapters` lists at that index (the
/// numbering `halfway adapters` prints), is refused past the end and beside a name.
#[test]
fn an_adapter_index_takes_the_adapter_listed_there() {
    let listed = halfway::list_adapters(None);
    assert!(!listed.is_empty());
    for (i, adapter) in listed.iter().enumerate() {
        let context = GpuContext::new(&halfway::GpuOptions::default().with_adapter_index(Some(i))).expect("a device");
        assert_eq!(context.adapter_summary().as_ref(), Some(adapter), "index {i}");
    }
    let past = GpuContext::new(&halfway::GpuOptions::default().with_adapter_index(Some(listed.len())));
    assert!(
        matches!(past, Err(GpuError::NoAdapterAt { index, ref available }) if index == listed.len() && available.len() == listed.len())
    );
    let both = GpuContext::new(
        &halfway::GpuOptions::default().with_adapter(Some("llvmpipe".into())).with_adapter_index(Some(0)),
    );
    assert!(matches!(both, Err(GpuError::AdapterChoice { index: 0, .. })));
}
