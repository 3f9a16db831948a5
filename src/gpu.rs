//! Device and adapter selection, the features and limits the renderer relies on, readback.

use anyhow::{Result, anyhow, bail};
use std::fmt::Write as _;
use std::sync::{Arc, Mutex};

/// The features the renderer asks for when the adapter has them; none is required.
const WANTED_FEATURES: wgpu::Features =
    wgpu::Features::TIMESTAMP_QUERY.union(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS);
/// Of those, the ones WebGPU has (`timestamp-query`; timestamps inside encoders are native only).
const WEBGPU_FEATURES: wgpu::Features = wgpu::Features::TIMESTAMP_QUERY;

/// The limits a device is opened with (`--limits`, `SRRT_LIMITS`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DeviceLimits {
    /// Everything the adapter offers (the renderer reads them and never assumes more).
    #[default]
    Adapter,
    /// Exactly WebGPU's defaults (`wgpu::Limits::default()`) and only WebGPU's features: what
    /// a browser guarantees, to prove the renderer fits.
    Webgpu,
}

impl DeviceLimits {
    pub fn name(self) -> &'static str {
        match self {
            DeviceLimits::Adapter => "adapter",
            DeviceLimits::Webgpu => "webgpu",
        }
    }

    pub fn parse(s: &str) -> Result<DeviceLimits> {
        match s {
            "adapter" => Ok(DeviceLimits::Adapter),
            "webgpu" => Ok(DeviceLimits::Webgpu),
            _ => bail!("limits '{s}': expected 'adapter' or 'webgpu'"),
        }
    }
}

pub struct Gpu {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub features: wgpu::Features,
    pub limits: wgpu::Limits,
    /// What the device was opened with (`limits` holds the numbers).
    pub limits_choice: DeviceLimits,
    /// Validation errors, out-of-memory and device loss as the device reported them (wgpu's
    /// default handler would panic): read by [`Gpu::take_error`].
    errors: Arc<Mutex<Vec<String>>>,
}

/// How to pick an adapter: by a case-insensitive substring of its name (`--adapter`,
/// `SRRT_ADAPTER`), else the best kind: discrete GPU, integrated, virtual, then CPU (lavapipe);
/// and with which limits (`--limits`, `SRRT_LIMITS`).
#[derive(Clone, Debug, Default)]
pub struct AdapterChoice {
    pub name: Option<String>,
    pub limits: DeviceLimits,
}

impl AdapterChoice {
    /// `name` and `limits` as given, else `SRRT_ADAPTER` and `SRRT_LIMITS`, else the defaults.
    pub fn from_env_or(name: Option<String>, limits: Option<DeviceLimits>) -> Result<Self> {
        let env = |key: &str| std::env::var(key).ok().filter(|s| !s.is_empty());
        let limits = match (limits, env("SRRT_LIMITS")) {
            (Some(l), _) => l,
            (None, Some(v)) => DeviceLimits::parse(&v).map_err(|e| anyhow!("SRRT_LIMITS: {e}"))?,
            (None, None) => DeviceLimits::Adapter,
        };
        Ok(AdapterChoice {
            name: name.or_else(|| env("SRRT_ADAPTER")),
            limits,
        })
    }
}

fn kind_rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

const NO_DEVICE_HELP: &str = "no usable Vulkan device found: install a GPU driver, or Mesa's software Vulkan \
     (Debian/Ubuntu: `sudo apt-get install mesa-vulkan-drivers`), then run `srrt info`";

impl Gpu {
    /// A headless device.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new(choice: &AdapterChoice) -> Result<Gpu> {
        pollster::block_on(Self::new_async(choice))
    }

    /// A headless device, without blocking (the browser's, which cannot block).
    pub async fn new_async(choice: &AdapterChoice) -> Result<Gpu> {
        Self::open(choice, &Self::instance(), None).await
    }

    /// A device that can present to `surface` (made from `instance`): for a window.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn for_surface(choice: &AdapterChoice, instance: &wgpu::Instance, surface: &wgpu::Surface) -> Result<Gpu> {
        pollster::block_on(Self::open(choice, instance, Some(surface)))
    }

    /// The instance devices come from (`WGPU_BACKEND` picks backends; default: the primary).
    pub fn instance() -> wgpu::Instance {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        wgpu::Instance::new(desc)
    }

    async fn open(
        choice: &AdapterChoice,
        instance: &wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Gpu> {
        let mut adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
        if let Some(surface) = surface {
            adapters.retain(|a| a.is_surface_supported(surface));
        }
        if adapters.is_empty() {
            bail!(NO_DEVICE_HELP);
        }
        adapters.sort_by_key(|a| {
            let i = a.get_info();
            (kind_rank(i.device_type), i.backend != wgpu::Backend::Vulkan)
        });
        let adapter = match &choice.name {
            None => adapters.into_iter().next().expect("non-empty"),
            Some(want) => {
                let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
                let want_l = want.to_lowercase();
                adapters
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&want_l))
                    .ok_or_else(|| anyhow!("no adapter matches '{want}'; available: {}", names.join(", ")))?
            }
        };
        let mut info = adapter.get_info();
        if info.name.is_empty() {
            // Browsers may keep the adapter's description to themselves.
            info.name = format!("{} adapter ({:?})", info.backend, info.device_type);
        }
        let mut features = adapter.features() & WANTED_FEATURES;
        if choice.limits == DeviceLimits::Webgpu {
            features &= WEBGPU_FEATURES;
        }
        // Wall-clock profiling on a CPU adapter: lavapipe's timestamps after rasterizing passes
        // are wrong (the shade pass reads 0.06 ms after them, 84 ms alone). SRRT_NO_TIMESTAMPS=1
        // forces the wall clock anywhere, =0 keeps the timestamps even on a CPU. A browser's
        // device keeps them: its clock cannot wait for a pass.
        let wall_clock = match std::env::var("SRRT_NO_TIMESTAMPS") {
            Ok(v) => v != "0",
            Err(_) => info.device_type == wgpu::DeviceType::Cpu && info.backend != wgpu::Backend::BrowserWebGpu,
        };
        if wall_clock {
            features = features.difference(WANTED_FEATURES);
        }
        // Ask for everything the adapter offers (or WebGPU's defaults); the renderer reads these
        // limits, never assumes.
        let limits = match choice.limits {
            DeviceLimits::Adapter => adapter.limits(),
            DeviceLimits::Webgpu => wgpu::Limits::default(),
        };
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("srrt"),
                required_features: features,
                required_limits: limits.clone(),
                ..Default::default()
            })
            .await
            .map_err(|e| {
                anyhow!(
                    "cannot open adapter '{}' with {} limits: {e}",
                    info.name,
                    choice.limits.name()
                )
            })?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let push = |errors: &Arc<Mutex<Vec<String>>>| {
            let errors = errors.clone();
            move |message: String| errors.lock().unwrap_or_else(|p| p.into_inner()).push(message)
        };
        let on_error = push(&errors);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| on_error(e.to_string())));
        let on_lost = push(&errors);
        device.set_device_lost_callback(move |reason, message| {
            // Dropping the device at exit is not a loss.
            if reason != wgpu::DeviceLostReason::Destroyed {
                on_lost(format!("the GPU device was lost ({reason:?}): {message}"));
            }
        });
        Ok(Gpu {
            adapter,
            device,
            queue,
            info,
            features,
            limits,
            limits_choice: choice.limits,
            errors,
        })
    }

    /// Whether the device has reported an error not yet taken.
    pub fn has_error(&self) -> bool {
        !self.errors.lock().unwrap_or_else(|p| p.into_inner()).is_empty()
    }

    /// The first error the device reported since the last call (and how many followed), if any.
    pub fn take_error(&self) -> Option<String> {
        let errors = std::mem::take(&mut *self.errors.lock().unwrap_or_else(|p| p.into_inner()));
        let first = errors.first()?.split_whitespace().collect::<Vec<_>>().join(" ");
        // Every one of them for RUST_LOG=srrt=debug (a refused layout makes many).
        for e in &errors[1..] {
            log::debug!("and: {}", e.split_whitespace().collect::<Vec<_>>().join(" "));
        }
        Some(match errors.len() {
            1 => first,
            n => format!("{first} (and {} more)", n - 1),
        })
    }

    /// Tests only: makes the device report a validation error (a buffer both mappable for
    /// reading and storage, which WebGPU forbids).
    #[doc(hidden)]
    pub fn provoke_validation_error(&self) {
        let _ = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("deliberately invalid"),
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
    }

    /// Whether passes are timed on the GPU (with timestamps between passes natively, or at the
    /// beginning of empty passes where only WebGPU's `timestamp-query` is there).
    pub fn has_timestamps(&self) -> bool {
        self.features.contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// Blocks until all submitted work is done.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| anyhow!("GPU wait failed: {e}"))?;
        Ok(())
    }

    /// Resolves when all submitted work is done: natively at once (it waits); in a browser
    /// when the queue says so, by which time the device has reported the work's errors.
    pub async fn work_done(&self) -> Result<()> {
        self.wait()?;
        if cfg!(target_arch = "wasm32") {
            let (done, finished) = futures_channel::oneshot::channel();
            self.queue.on_submitted_work_done(move || {
                let _ = done.send(());
            });
            finished.await.map_err(|_| anyhow!("the GPU queue was dropped"))?;
        }
        Ok(())
    }

    /// Copies `size` bytes of `buffer` (which needs `COPY_SRC`) back to the CPU.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_buffer(&self, buffer: &wgpu::Buffer, offset: u64, size: u64) -> Result<Vec<u8>> {
        pollster::block_on(self.read_buffer_async(buffer, offset, size))
    }

    /// [`Gpu::read_buffer`] as a future: natively it is ready at once (it waits for the GPU);
    /// in the browser, which never blocks, it is ready when the page's event loop has mapped
    /// the copy. The frame's own readbacks (the packed count, the counters, the timestamps) go
    /// through it so that one frame's code runs in both.
    pub async fn read_buffer_async(&self, buffer: &wgpu::Buffer, offset: u64, size: u64) -> Result<Vec<u8>> {
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(buffer, offset, &staging, 0, size);
        self.queue.submit([enc.finish()]);
        self.map_read(&staging).await
    }

    async fn map_read(&self, staging: &wgpu::Buffer) -> Result<Vec<u8>> {
        let slice = staging.slice(..);
        let (tx, rx) = futures_channel::oneshot::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.await
            .map_err(|_| anyhow!("readback was dropped"))?
            .map_err(|e| anyhow!("readback failed: {e}"))?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| anyhow!("readback failed: {e}"))?
            .to_vec();
        staging.unmap();
        Ok(data)
    }

    /// Reads mip 0 of a 2D texture (which needs `COPY_SRC`) as tightly packed rows.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_texture(&self, texture: &wgpu::Texture) -> Result<Vec<u8>> {
        self.read_texture_level(texture, 0)
    }

    /// Mip level `level` of a 2D texture, row-major, rows unpadded.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_texture_level(&self, texture: &wgpu::Texture, level: u32) -> Result<Vec<u8>> {
        pollster::block_on(self.read_texture_level_async(texture, level))
    }

    /// [`Gpu::read_texture_level`] as a future (see [`Gpu::read_buffer_async`]).
    pub async fn read_texture_level_async(&self, texture: &wgpu::Texture, level: u32) -> Result<Vec<u8>> {
        let (w, h) = ((texture.width() >> level).max(1), (texture.height() >> level).max(1));
        let texel = texture
            .format()
            .block_copy_size(None)
            .ok_or_else(|| anyhow!("cannot read back a {:?} texture", texture.format()))?;
        let row = w * texel;
        let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("texture readback"),
            size: padded as u64 * h as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                mip_level: level,
                ..texture.as_image_copy()
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([enc.finish()]);
        let data = self.map_read(&staging).await?;
        let mut out = Vec::with_capacity((row * h) as usize);
        for y in 0..h as usize {
            out.extend_from_slice(&data[y * padded as usize..y * padded as usize + row as usize]);
        }
        Ok(out)
    }

    /// An RGBA float texture (32- or 16-bit channels) read back as `[f32; 4]` per texel,
    /// row-major.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_rgba_f32(&self, texture: &wgpu::Texture) -> Result<Vec<[f32; 4]>> {
        let bytes = self.read_texture(texture)?;
        match texture.format() {
            wgpu::TextureFormat::Rgba32Float => Ok(bytemuck::pod_collect_to_vec(&bytes)),
            wgpu::TextureFormat::Rgba16Float => {
                let halves: Vec<half::f16> = bytemuck::pod_collect_to_vec(&bytes);
                Ok(halves
                    .chunks_exact(4)
                    .map(|c| [c[0].to_f32(), c[1].to_f32(), c[2].to_f32(), c[3].to_f32()])
                    .collect())
            }
            f => Err(anyhow!("cannot read a {f:?} texture as RGBA floats")),
        }
    }

    /// A 2D texture of one mip level and one sample.
    pub fn texture_2d(
        &self,
        label: &str,
        (width, height): (u32, u32),
        format: wgpu::TextureFormat,
        usage: wgpu::TextureUsages,
        view_formats: &[wgpu::TextureFormat],
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats,
        })
    }

    /// A shader module from WGSL parts joined in order (shared modules first: WGSL has no
    /// imports).
    pub fn shader(&self, label: &str, parts: &[&str]) -> wgpu::ShaderModule {
        self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(parts.join("\n").into()),
        })
    }

    /// The compute pipeline of `entry` in `module` (labelled `entry`).
    pub fn compute_pipeline(
        &self,
        layout: &wgpu::PipelineLayout,
        module: &wgpu::ShaderModule,
        entry: &str,
    ) -> wgpu::ComputePipeline {
        self.compute_pipeline_with(layout, module, entry, &[])
    }

    /// [`Gpu::compute_pipeline`] with values for pipeline-overridable constants.
    pub fn compute_pipeline_with(
        &self,
        layout: &wgpu::PipelineLayout,
        module: &wgpu::ShaderModule,
        entry: &str,
        constants: &[(&str, f64)],
    ) -> wgpu::ComputePipeline {
        self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(layout),
            module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            cache: None,
        })
    }

    /// What `srrt info` prints.
    pub fn describe(&self) -> String {
        let i = &self.info;
        let l = &self.limits;
        let mut s = String::new();
        let _ = writeln!(s, "adapter:  {} ({:?}, {:?} backend)", i.name, i.device_type, i.backend);
        let _ = writeln!(s, "driver:   {} {}", i.driver, i.driver_info);
        let _ = writeln!(
            s,
            "limits:   {} ({})",
            self.limits_choice.name(),
            match self.limits_choice {
                DeviceLimits::Adapter => "all the adapter offers",
                DeviceLimits::Webgpu => "exactly WebGPU's defaults and WebGPU's features",
            }
        );
        let _ = writeln!(s, "features used by srrt:");
        for (f, name, what) in [
            (
                wgpu::Features::TIMESTAMP_QUERY,
                "TIMESTAMP_QUERY",
                "per-pass GPU timings",
            ),
            (
                wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS,
                "TIMESTAMP_QUERY_INSIDE_ENCODERS",
                "timestamps between passes",
            ),
        ] {
            let mark = if self.features.contains(f) {
                "yes"
            } else {
                "no (wall-clock timings instead)"
            };
            let _ = writeln!(s, "  {name}: {mark} — {what}");
        }
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        let _ = writeln!(s, "limits the renderer depends on:");
        let _ = writeln!(
            s,
            "  max storage buffer binding:  {:.0} MiB",
            mib(l.max_storage_buffer_binding_size)
        );
        let _ = writeln!(s, "  max buffer size:             {:.0} MiB", mib(l.max_buffer_size));
        let _ = writeln!(
            s,
            "  storage buffers per stage:   {}",
            l.max_storage_buffers_per_shader_stage
        );
        let _ = writeln!(s, "  max 2D texture:              {}", l.max_texture_dimension_2d);
        let _ = writeln!(
            s,
            "  color attachments:           {} ({} bytes/sample)",
            l.max_color_attachments, l.max_color_attachment_bytes_per_sample
        );
        let _ = writeln!(
            s,
            "  compute workgroups per dim:  {}",
            l.max_compute_workgroups_per_dimension
        );
        let _ = write!(
            s,
            "  compute invocations/group:   {}",
            l.max_compute_invocations_per_workgroup
        );
        s
    }
}

/// The attachment of a render pass that only writes storage buffers (a render pipeline needs
/// at least one): a small R8 target that is never written (empty write mask, discarded).
pub struct StorageOnlyTarget {
    view: wgpu::TextureView,
}

impl StorageOnlyTarget {
    const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

    /// A target of `size`² pixels: the viewport of the rasterization.
    pub fn new(gpu: &Gpu, size: u32) -> StorageOnlyTarget {
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("storage-only target"),
            size: wgpu::Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: Self::FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        StorageOnlyTarget {
            view: texture.create_view(&Default::default()),
        }
    }

    pub fn attachment(&self) -> wgpu::RenderPassColorAttachment<'_> {
        wgpu::RenderPassColorAttachment {
            view: &self.view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                store: wgpu::StoreOp::Discard,
            },
        }
    }

    /// A two-sided, depth-less pipeline of `vs_main` and `fs_main` for such a pass.
    pub fn pipeline(
        gpu: &Gpu,
        label: &str,
        layout: &wgpu::PipelineLayout,
        module: &wgpu::ShaderModule,
        buffers: &[Option<wgpu::VertexBufferLayout>],
    ) -> wgpu::RenderPipeline {
        Self::pipeline_of(gpu, label, layout, module, buffers, &[])
    }

    /// [`StorageOnlyTarget::pipeline`] without vertex buffers, with pipeline-overridable
    /// constants for the fragment stage.
    pub fn pipeline_with(
        gpu: &Gpu,
        label: &str,
        layout: &wgpu::PipelineLayout,
        module: &wgpu::ShaderModule,
        constants: &[(&str, f64)],
    ) -> wgpu::RenderPipeline {
        Self::pipeline_of(gpu, label, layout, module, &[], constants)
    }

    fn pipeline_of(
        gpu: &Gpu,
        label: &str,
        layout: &wgpu::PipelineLayout,
        module: &wgpu::ShaderModule,
        buffers: &[Option<wgpu::VertexBufferLayout>],
        constants: &[(&str, f64)],
    ) -> wgpu::RenderPipeline {
        let target = wgpu::ColorTargetState {
            format: Self::FORMAT,
            blend: None,
            write_mask: wgpu::ColorWrites::empty(),
        };
        gpu.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers,
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants,
                    ..Default::default()
                },
                targets: &[Some(target)],
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}

/// Bind group layout entries of the kinds the passes use.
pub mod layout {
    use wgpu::{BindGroupLayoutEntry, BindingType, BufferBindingType, ShaderStages};

    pub fn buffer(binding: u32, visibility: ShaderStages, ty: BufferBindingType) -> BindGroupLayoutEntry {
        BindGroupLayoutEntry {
            binding,
            visibility,
            ty: BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }
    }

    /// `entry` with the size of one `T` as its minimum: wgpu then checks, when it makes a
    /// pipeline, that the shader's struct (or array element) is no larger than `T`, and when it
    /// makes a bind group, that the buffer holds one (the sizes themselves are tested equal:
    /// `render/wgsl_twins.rs`).
    pub fn sized<T>(entry: BindGroupLayoutEntry) -> BindGroupLayoutEntry {
        let BindingType::Buffer {
            ty, has_dynamic_offset, ..
        } = entry.ty
        else {
            panic!("only a buffer binding has a size");
        };
        BindGroupLayoutEntry {
            ty: BindingType::Buffer {
                ty,
                has_dynamic_offset,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<T>() as u64),
            },
            ..entry
        }
    }

    pub fn uniform(binding: u32, visibility: ShaderStages) -> BindGroupLayoutEntry {
        buffer(binding, visibility, BufferBindingType::Uniform)
    }

    pub fn storage(binding: u32, visibility: ShaderStages, read_only: bool) -> BindGroupLayoutEntry {
        buffer(binding, visibility, BufferBindingType::Storage { read_only })
    }

    /// A 2D depth texture, for `textureLoad`.
    pub fn depth_texture(binding: u32, visibility: ShaderStages) -> BindGroupLayoutEntry {
        BindGroupLayoutEntry {
            ty: BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Depth,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            ..texture(binding, visibility, false)
        }
    }

    /// A write-only 2D storage texture of `format`.
    pub fn storage_texture(
        binding: u32,
        visibility: ShaderStages,
        format: wgpu::TextureFormat,
    ) -> BindGroupLayoutEntry {
        BindGroupLayoutEntry {
            binding,
            visibility,
            ty: BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format,
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            count: None,
        }
    }

    /// A 2D float texture; `filterable` for sampling, not for `textureLoad` of 32-bit floats.
    pub fn texture(binding: u32, visibility: ShaderStages, filterable: bool) -> BindGroupLayoutEntry {
        BindGroupLayoutEntry {
            binding,
            visibility,
            ty: BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        }
    }
}
