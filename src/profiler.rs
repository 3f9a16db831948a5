//! Per-pass milliseconds: GPU timestamps written between passes when the adapter supports it,
//! otherwise wall-clock time around a separate submission per pass (which also serialises the
//! passes, so only use those numbers as a rough guide). In a browser without timestamps, which
//! cannot wait for one pass, only the whole frame is timed: from its first pass until the queue
//! says its work is done.

use crate::gpu::Gpu;
use anyhow::Result;
use serde::ser::{Serialize, SerializeMap, Serializer};
use web_time::Instant;

/// Milliseconds per named pass, in the order they ran, and the frame's total.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PassTimings {
    pub passes: Vec<(String, f64)>,
    /// First pass start to last pass end (GPU), or the sum of the passes (wall clock).
    pub total: f64,
    pub source: TimingSource,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TimingSource {
    #[default]
    GpuTimestamps,
    WallClock,
}

impl PassTimings {
    pub fn get(&self, name: &str) -> Option<f64> {
        self.passes.iter().find(|(n, _)| n == name).map(|(_, ms)| *ms)
    }
}

impl Serialize for PassTimings {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.passes.len() + 1))?;
        for (name, ms) in &self.passes {
            map.serialize_entry(name, ms)?;
        }
        map.serialize_entry("total", &self.total)?;
        map.end()
    }
}

struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    capacity: u32,
    period_ns: f32,
    /// Timestamps between passes (native); without, as WebGPU has it, each is an empty compute
    /// pass's beginning.
    inside_encoders: bool,
}

impl Timestamps {
    fn write(&self, encoder: &mut wgpu::CommandEncoder, index: u32) {
        if self.inside_encoders {
            encoder.write_timestamp(&self.set, index);
        } else {
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("timestamp"),
                timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                    query_set: &self.set,
                    beginning_of_pass_write_index: Some(index),
                    end_of_pass_write_index: None,
                }),
            });
        }
    }
}

pub struct Profiler {
    timestamps: Option<Timestamps>,
    names: Vec<&'static str>,
    wall_ms: Vec<f64>,
    /// The browser's clock at the frame's first pass (wall clock in a browser only).
    frame_start: Option<Instant>,
    /// Where in the frame the device first reported an error: before or in which pass (wall
    /// clock only: with timestamps the frame is one submission).
    failed: Option<String>,
}

impl Profiler {
    pub fn new(gpu: &Gpu, max_scopes: u32) -> Profiler {
        let timestamps = gpu.has_timestamps().then(|| {
            let capacity = max_scopes * 2;
            Timestamps {
                set: gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("pass timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: capacity,
                }),
                resolve: gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamp resolve"),
                    size: capacity as u64 * 8,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
                capacity,
                period_ns: gpu.queue.get_timestamp_period(),
                inside_encoders: gpu.features.contains(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS),
            }
        });
        Profiler {
            timestamps,
            names: Vec::new(),
            wall_ms: Vec::new(),
            frame_start: None,
            failed: None,
        }
    }

    /// Records `f` into `encoder` as the pass `name`.
    pub fn scope<R>(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        name: &'static str,
        f: impl FnOnce(&mut wgpu::CommandEncoder) -> R,
    ) -> R {
        match &self.timestamps {
            Some(ts) if (self.names.len() as u32) * 2 < ts.capacity => {
                let i = self.names.len() as u32 * 2;
                ts.write(encoder, i);
                let r = f(encoder);
                ts.write(encoder, i + 1);
                self.names.push(name);
                r
            }
            Some(_) => {
                log::warn!("profiler: more passes than query slots; '{name}' is not timed");
                f(encoder)
            }
            None if cfg!(target_arch = "wasm32") => {
                self.frame_start.get_or_insert_with(Instant::now);
                self.names.push(name);
                f(encoder)
            }
            None => {
                let submit = |enc: &mut wgpu::CommandEncoder| {
                    let done = std::mem::replace(enc, gpu.device.create_command_encoder(&Default::default()));
                    gpu.queue.submit([done.finish()]);
                    let _ = gpu.wait();
                };
                submit(encoder);
                if self.failed.is_none() && gpu.has_error() {
                    self.failed = Some(format!("before the pass '{name}'"));
                }
                let start = Instant::now();
                let r = f(encoder);
                submit(encoder);
                self.wall_ms.push(start.elapsed().as_secs_f64() * 1e3);
                self.names.push(name);
                if self.failed.is_none() && gpu.has_error() {
                    self.failed = Some(format!("in the pass '{name}'"));
                }
                r
            }
        }
    }

    /// Copies the timestamps out; call once after the last scope, before submitting.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Some(ts) = &self.timestamps
            && !self.names.is_empty()
        {
            encoder.resolve_query_set(&ts.set, 0..self.names.len() as u32 * 2, &ts.resolve, 0);
        }
    }

    /// Reads the frame's timings (after its submission) and starts a new frame; an error the
    /// device reported during the frame is returned, naming the pass where it can.
    pub async fn finish(&mut self, gpu: &Gpu) -> Result<PassTimings> {
        let names = std::mem::take(&mut self.names);
        let wall = std::mem::take(&mut self.wall_ms);
        let failed = self.failed.take();
        gpu.work_done().await?;
        if let Some(e) = gpu.take_error() {
            match failed {
                Some(place) => anyhow::bail!("the GPU reported an error {place}: {e}"),
                None => anyhow::bail!(
                    "the GPU reported an error in this frame (passes: {}): {e}",
                    names.join(", ")
                ),
            }
        }
        if let Some(start) = self.frame_start.take() {
            return Ok(PassTimings {
                passes: Vec::new(),
                total: start.elapsed().as_secs_f64() * 1e3,
                source: TimingSource::WallClock,
            });
        }
        let Some(ts) = &self.timestamps else {
            let passes: Vec<(String, f64)> = names.iter().map(|n| n.to_string()).zip(wall).collect();
            let total = passes.iter().map(|(_, ms)| ms).sum();
            return Ok(PassTimings {
                passes,
                total,
                source: TimingSource::WallClock,
            });
        };
        if names.is_empty() {
            return Ok(PassTimings::default());
        }
        let bytes = gpu.read_buffer_async(&ts.resolve, 0, names.len() as u64 * 16).await?;
        let ticks: &[u64] = bytemuck::cast_slice(&bytes);
        let ms = |a: u64, b: u64| b.saturating_sub(a) as f64 * ts.period_ns as f64 * 1e-6;
        let passes = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.to_string(), ms(ticks[2 * i], ticks[2 * i + 1])))
            .collect();
        let total = ms(ticks[0], ticks[ticks.len() - 1]);
        Ok(PassTimings {
            passes,
            total,
            source: TimingSource::GpuTimestamps,
        })
    }
}
