//! Image processing and analysis on the GPU (course chapter I, DESIGN §10): every
//! [`Op`] of `imsynth_kernel::image` as compute kernels in `shaders/image/`, a chain run in one
//! submission with the intermediate images kept on the device.
//!
//! - Layout ([`transfer`]): rows of `pitch(width)` pixels, 8-bit samples packed four to a word.
//! - Fusion: consecutive pointwise ops (colour, arithmetic, logic, thresholds, lookups, noise)
//!   become one dispatch of `pointwise.comp`, an interpreter of their instructions; ops that
//!   need a reduction first (equalise, Otsu, normalise) reduce the image before them and start
//!   a new pointwise pass; neighbourhood ops (filters, derivatives, morphology) and the
//!   labelling kernels are their own dispatches.
//! - Integer outputs (every 8-bit image, labels, component statistics, Otsu's threshold) are
//!   bit-identical to the CPU reference; f32 outputs agree within the tolerances that
//!   `tests/tests/image_gpu_cpu.rs` states.
//! - Limits: every buffer is checked against `maxStorageBufferRange` before it is allocated;
//!   an image (or intermediate) over it is refused with [`VkError::Limit`] naming the limit and
//!   the size needed (images are not split into bands).
//! - Every dispatch carries a debug label `image.<op>.<kernel>` (`image.gray+threshold` for a
//!   fused pass) and a pair of timestamps, returned in [`GpuOutput::timings`].

pub mod transfer;

use std::cell::OnceCell;

use imsynth_kernel::dmc::{DmcError, FrontEnd};
use imsynth_kernel::image::arith::{scalar_u8_operand, ArithOp, LogicOp, Operand};
use imsynth_kernel::image::colour::ColourSpace;
use imsynth_kernel::image::contour::{
    canny_threshold_f32, canny_threshold_i32, Canny, Laplacian, Norm, Sobel, SobelOutput,
};
use imsynth_kernel::image::filter::{gaussian_kernel_f32, gaussian_kernel_fixed, Gaussian};
use imsynth_kernel::image::gpu::{format, opcode, pitch, ImagePush, INSTR_WORDS};
use imsynth_kernel::image::histogram::Normalize;
use imsynth_kernel::image::label::{Component, ComponentSums, Connectivity};
use imsynth_kernel::image::morphology::{Element, MorphOp};
use imsynth_kernel::image::noise::{gauss_table, salt_pepper_thresholds, seed_key, NoiseKind};
use imsynth_kernel::image::op::operand_image;
use imsynth_kernel::image::segment::{
    threshold_params_u8, AdaptiveMethod, AdaptiveThreshold, Otsu, ThresholdType,
};
use imsynth_kernel::image::types::saturate_u8;
use imsynth_kernel::image::{AnyImage, Border, ImageError, Op, SampleType};

use crate::{Batch, Buffer, ComputePipeline, Context, DispatchTime, MemoryLocation, VkError};
use transfer::{format_of, image_words, pack, unpack};

/// Failure of a GPU image chain: the op and its image (the same errors as the CPU), or the
/// Vulkan layer (including device limits).
#[derive(Debug, thiserror::Error)]
pub enum GpuImageError {
    /// Bad parameters, or an image an op does not apply to.
    #[error(transparent)]
    Image(#[from] ImageError),
    /// A Vulkan failure or a device limit.
    #[error(transparent)]
    Vk(#[from] VkError),
}

/// Short alias.
pub type Result<T> = std::result::Result<T, GpuImageError>;

/// What a GPU chain produced (as `imsynth_kernel::image::ChainOutput`, with timings).
#[derive(Clone, Debug)]
pub struct GpuOutput {
    /// The last image.
    pub image: AnyImage,
    /// Otsu's threshold of the last `otsu` op.
    pub threshold: Option<u8>,
    /// The components of the last `label` op.
    pub components: Option<Vec<Component>>,
    /// GPU time of every dispatch, labelled.
    pub timings: Vec<DispatchTime>,
}

/// The compute kernels of `shaders/image/`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kernel {
    Pointwise,
    SepRow,
    SepCol,
    Deriv,
    Median,
    Morph,
    Histogram,
    MinMax,
    Scan,
    Uf,
    Canny,
    Label,
}

const KERNELS: usize = 12;

impl Kernel {
    fn spec(self) -> (&'static str, &'static [u8], u32) {
        match self {
            Self::Pointwise => ("image.pointwise", spirv!("image_pointwise"), 6),
            Self::SepRow => ("image.sep_row", spirv!("image_sep_row"), 3),
            Self::SepCol => ("image.sep_col", spirv!("image_sep_col"), 3),
            Self::Deriv => ("image.deriv", spirv!("image_deriv"), 2),
            Self::Median => ("image.median", spirv!("image_median"), 2),
            Self::Morph => ("image.morph", spirv!("image_morph"), 3),
            Self::Histogram => ("image.histogram", spirv!("image_histogram"), 2),
            Self::MinMax => ("image.minmax", spirv!("image_minmax"), 2),
            Self::Scan => ("image.scan", spirv!("image_scan"), 2),
            Self::Uf => ("image.uf", spirv!("image_uf"), 2),
            Self::Canny => ("image.canny", spirv!("image_canny"), 7),
            Self::Label => ("image.label", spirv!("image_label"), 7),
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The image kernels of one context (pipelines built on first use).
pub struct ImageGpu<'c> {
    ctx: &'c Context,
    pipelines: [OnceCell<ComputePipeline<'c>>; KERNELS],
    gauss: OnceCell<Buffer<'c>>,
}

/// An image on the device: a buffer of the recorder and its shape.
#[derive(Clone, Copy, Debug)]
struct Img {
    buf: usize,
    width: u32,
    height: u32,
    channels: u32,
    ty: SampleType,
}

/// Pointwise instructions waiting to run on `src`.
struct Group {
    src: Img,
    instrs: Vec<[u32; INSTR_WORDS]>,
    operand: Option<usize>,
    ty: SampleType,
    channels: u32,
    names: Vec<&'static str>,
}

/// Where the components of a `label` op are read back.
struct LabelReadback {
    offsets: usize,
    chunks: u32,
    area: usize,
    boxes: usize,
    sums: usize,
}

/// One chain being recorded into a batch.
struct Recorder<'g, 'c> {
    gpu: &'g ImageGpu<'c>,
    batch: Batch<'c>,
    bufs: Vec<Buffer<'c>>,
    program: Vec<u32>,
    program_buf: usize,
    values: Vec<u32>,
    values_len: usize,
    values_buf: usize,
    dummy: usize,
    last: bool,
    group: Option<Group>,
    otsu_at: Option<usize>,
    label: Option<LabelReadback>,
    operands: Vec<(String, usize, AnyImageKind)>,
}

/// Shape of an operand image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct AnyImageKind {
    width: u32,
    height: u32,
    channels: u32,
    ty: SampleType,
}

fn kind_of(i: &AnyImage) -> AnyImageKind {
    AnyImageKind {
        width: i.width(),
        height: i.height(),
        channels: i.channels(),
        ty: i.sample_type(),
    }
}

fn f(v: f32) -> u32 {
    v.to_bits()
}

/// The `values` words an op needs (host data or GPU results).
fn values_needed(op: &Op) -> usize {
    match op {
        Op::Equalize => 4 * 256,
        Op::Otsu(_) => 1,
        Op::Normalize(_) => 2,
        Op::MultiThreshold(m) => 2 * m.thresholds.len() + 1,
        _ => 0,
    }
}

fn threshold_code(kind: ThresholdType) -> u32 {
    match kind {
        ThresholdType::Binary => 0,
        ThresholdType::BinaryInv => 1,
        ThresholdType::Trunc => 2,
        ThresholdType::ToZero => 3,
        ThresholdType::ToZeroInv => 4,
    }
}

fn arith_code(op: ArithOp) -> u32 {
    match op {
        ArithOp::Add => 0,
        ArithOp::Sub => 1,
        ArithOp::Mul => 2,
        ArithOp::Div => 3,
    }
}

fn logic_code(op: LogicOp) -> u32 {
    match op {
        LogicOp::And => 0,
        LogicOp::Or => 1,
        LogicOp::Xor => 2,
    }
}

/// The GLSL span words of element rows (`first | last << 16`, ones for an empty row).
fn span_words(rows: &[Option<(u32, u32)>]) -> Vec<u32> {
    rows.iter()
        .map(|r| r.map_or(u32::MAX, |(a, b)| a | (b << 16)))
        .collect()
}

impl<'c> ImageGpu<'c> {
    /// The image kernels on `ctx` (pipelines are created when first used).
    #[must_use]
    pub fn new(ctx: &'c Context) -> Self {
        Self {
            ctx,
            pipelines: Default::default(),
            gauss: OnceCell::new(),
        }
    }

    fn pipeline(&self, k: Kernel) -> crate::Result<&ComputePipeline<'c>> {
        let cell = &self.pipelines[k.index()];
        if cell.get().is_none() {
            let (name, spirv, bindings) = k.spec();
            let push = std::mem::size_of::<ImagePush>() as u32;
            let _ = cell.set(ComputePipeline::new(self.ctx, name, spirv, bindings, push)?);
        }
        cell.get().ok_or_else(|| VkError::BufferUse {
            name: k.spec().0.into(),
            reason: "pipeline missing".into(),
        })
    }

    fn gauss_table(&self) -> crate::Result<&Buffer<'c>> {
        if self.gauss.get().is_none() {
            let _ = self.gauss.set(Buffer::from_slice(
                self.ctx,
                "image.gauss_table",
                &gauss_table(),
            )?);
        }
        self.gauss.get().ok_or_else(|| VkError::BufferUse {
            name: "image.gauss_table".into(),
            reason: "table missing".into(),
        })
    }

    /// Runs `ops` on `input` in one submission (operand `image=input` only).
    ///
    /// # Errors
    /// As `imsynth_kernel::image::run_chain`, a device limit, or a Vulkan failure.
    pub fn run_chain(&self, ops: &[Op], input: &AnyImage) -> Result<GpuOutput> {
        self.run_chain_with(ops, input, &[])
    }

    /// Runs `ops` on `input` in one submission with named operand images for `image=NAME`.
    ///
    /// # Errors
    /// As `imsynth_kernel::image::run_chain_with`, a device limit, or a Vulkan failure.
    pub fn run_chain_with(
        &self,
        ops: &[Op],
        input: &AnyImage,
        operands: &[(&str, &AnyImage)],
    ) -> Result<GpuOutput> {
        // Check the whole chain on the host first (types, channels, operands), with the CPU's
        // own errors.
        let mut kind = (input.sample_type(), input.channels());
        for op in ops {
            if let Some(name) = op.operand_name() {
                let other = operand_image(op, name, input, operands)?;
                let expected = AnyImageKind {
                    width: input.width(),
                    height: input.height(),
                    channels: kind.1,
                    ty: kind.0,
                };
                if kind_of(other) != expected {
                    return Err(ImageError::ShapeMismatch {
                        op: op.name(),
                        expected: format!(
                            "{}x{}, {} channels, {}",
                            expected.width, expected.height, expected.channels, expected.ty
                        ),
                        got: other.shape(),
                    }
                    .into());
                }
            }
            kind = op.output_kind(kind.0, kind.1)?;
        }
        let ctx = self.ctx;
        let mut rec = Recorder {
            gpu: self,
            batch: Batch::new(ctx, "image")?,
            bufs: Vec::new(),
            program: Vec::new(),
            program_buf: 0,
            values: Vec::new(),
            values_len: 0,
            values_buf: 0,
            dummy: 0,
            last: false,
            group: None,
            otsu_at: None,
            label: None,
            operands: Vec::new(),
        };
        let program_words = (ops.len().max(1) * INSTR_WORDS) as u64;
        rec.program_buf = rec.alloc_host("image.program", program_words)?;
        let values_words = ops.iter().map(values_needed).sum::<usize>().max(1) as u64;
        rec.values_buf = rec.alloc_host("image.values", values_words)?;
        rec.values = vec![0; values_words as usize];
        rec.dummy = rec.alloc_host("image.unbound", 1)?;
        let source = rec.upload("image.input", input)?;
        rec.operands
            .push(("input".into(), source.buf, kind_of(input)));
        for op in ops {
            if let Some(name) = op.operand_name() {
                if rec.operands.iter().all(|(n, _, _)| n != name) {
                    let img = operands
                        .iter()
                        .find(|(n, _)| *n == name)
                        .map(|(_, i)| *i)
                        .ok_or_else(|| ImageError::UnknownOperand {
                            op: op.name(),
                            name: name.into(),
                            known: "input".into(),
                        })?;
                    let up = rec.upload(&format!("image.operand.{name}"), img)?;
                    rec.operands.push((name.into(), up.buf, kind_of(img)));
                }
            }
        }
        let mut current = source;
        for (i, op) in ops.iter().enumerate() {
            rec.last = i + 1 == ops.len();
            current = rec.op(op, current)?;
        }
        rec.last = true;
        let out = rec.flush(current)?;
        rec.finish(out)
    }
}

/// The slot of the shared Gaussian table among a dispatch's buffers.
const GAUSS_SLOT: usize = usize::MAX;

impl<'c> Recorder<'_, 'c> {
    fn ctx(&self) -> &'c Context {
        self.gpu.ctx
    }

    /// A device buffer of `words` words (read back when `readable`), checked against the
    /// binding limit first.
    fn alloc(&mut self, what: &str, words: u64, readable: bool) -> Result<usize> {
        let limit = self.ctx().info().max_storage_buffer_range;
        let bytes = words.checked_mul(4).ok_or_else(|| VkError::Limit {
            what: what.into(),
            value: u64::MAX,
            limit,
            limit_name: "maxStorageBufferRange",
        })?;
        self.ctx().check_storage_range(what, bytes)?;
        let location = if readable {
            MemoryLocation::GpuToCpu
        } else {
            MemoryLocation::GpuOnly
        };
        self.bufs
            .push(Buffer::new(self.ctx(), what, bytes, location)?);
        Ok(self.bufs.len() - 1)
    }

    /// A host-written buffer of `words` words.
    fn alloc_host(&mut self, what: &str, words: u64) -> Result<usize> {
        let bytes = words.saturating_mul(4);
        self.ctx().check_storage_range(what, bytes)?;
        self.bufs.push(Buffer::new(
            self.ctx(),
            what,
            bytes,
            MemoryLocation::CpuToGpu,
        )?);
        Ok(self.bufs.len() - 1)
    }

    fn host_buffer(&mut self, what: &str, words: &[u32]) -> Result<usize> {
        let i = self.alloc_host(what, words.len().max(1) as u64)?;
        self.bufs[i].write(bytemuck::cast_slice(words))?;
        Ok(i)
    }

    fn upload(&mut self, what: &str, image: &AnyImage) -> Result<Img> {
        let needed = image_words(
            image.width(),
            image.height(),
            image.channels(),
            image.sample_type(),
        )
        .unwrap_or(u64::MAX);
        let name = format!("{what} ({})", image.shape());
        self.ctx()
            .check_storage_range(&name, needed.saturating_mul(4))?;
        let words = pack(image);
        let buf = self.host_buffer(&name, &words)?;
        Ok(Img {
            buf,
            width: image.width(),
            height: image.height(),
            channels: image.channels(),
            ty: image.sample_type(),
        })
    }

    /// A new image of the size of `like` (read back when it is the chain's last).
    fn image(&mut self, what: &str, like: Img, ty: SampleType, channels: u32) -> Result<Img> {
        let words = image_words(like.width, like.height, channels, ty).unwrap_or(u64::MAX);
        let name = format!(
            "{what} ({}x{}, {channels} channels, {ty})",
            like.width, like.height
        );
        let buf = self.alloc(&name, words, self.last)?;
        Ok(Img {
            buf,
            width: like.width,
            height: like.height,
            channels,
            ty,
        })
    }

    fn push(img: Img) -> ImagePush {
        ImagePush {
            width: img.width,
            height: img.height,
            channels: img.channels,
            pitch: pitch(img.width),
            src_format: format_of(img.ty),
            dst_format: format_of(img.ty),
            dst_channels: img.channels,
            ..ImagePush::default()
        }
    }

    /// Invocations of kernels that write 4 samples each.
    fn quads(img: Img) -> u64 {
        u64::from(img.height) * u64::from(pitch(img.width)) * u64::from(img.channels) / 4
    }

    /// Records `k` over `invocations` invocations of `local` per workgroup (a 2D grid past
    /// `maxComputeWorkGroupCount[0]`; `row_width` counts invocations, or workgroups when
    /// `by_workgroup`). Buffer slots index the recorder's buffers, or [`GAUSS_SLOT`].
    #[allow(clippy::too_many_arguments)]
    fn dispatch(
        &mut self,
        k: Kernel,
        slots: &[usize],
        mut push: ImagePush,
        invocations: u64,
        local: u32,
        by_workgroup: bool,
        label: &str,
    ) -> Result<()> {
        let groups = invocations.div_ceil(u64::from(local)).max(1);
        let max_x = u64::from(self.ctx().info().max_compute_work_group_count[0].max(1));
        let grid = if groups <= max_x {
            [groups as u32, 1, 1]
        } else {
            [
                max_x as u32,
                u32::try_from(groups.div_ceil(max_x)).unwrap_or(u32::MAX),
                1,
            ]
        };
        push.row_width = if by_workgroup {
            grid[0]
        } else {
            grid[0].saturating_mul(local)
        };
        let gpu = self.gpu;
        let pipeline = gpu.pipeline(k)?;
        let gauss = if slots.contains(&GAUSS_SLOT) {
            Some(gpu.gauss_table()?)
        } else {
            None
        };
        let refs: Vec<&Buffer<'c>> = slots
            .iter()
            .map(|&s| match (s, gauss) {
                (GAUSS_SLOT, Some(g)) => g,
                (i, _) => &self.bufs[i],
            })
            .collect();
        self.batch
            .dispatch(pipeline, &refs, bytemuck::bytes_of(&push), grid, label)?;
        Ok(())
    }

    fn fill(&mut self, buf: usize, value: u32) {
        self.batch.fill(&self.bufs[buf], value);
    }

    /// Reserves `n` words of the values buffer; returns the offset.
    fn reserve(&mut self, n: usize) -> u32 {
        let at = self.values_len;
        self.values_len += n;
        at as u32
    }

    /// Runs the pending pointwise group (if any) and returns the image it makes.
    fn flush(&mut self, current: Img) -> Result<Img> {
        let Some(g) = self.group.take() else {
            return Ok(current);
        };
        let label = format!("image.{}", g.names.join("+"));
        let out = self.image(&label, g.src, g.ty, g.channels)?;
        let base = self.program.len() as u32;
        for ins in &g.instrs {
            self.program.extend_from_slice(ins);
        }
        let mut push = Self::push(g.src);
        push.dst_format = format_of(g.ty);
        push.dst_channels = g.channels;
        push.count = g.instrs.len() as u32;
        push.p[0] = base;
        let gauss = if g.instrs.iter().any(|i| i[0] == opcode::NOISE_GAUSS) {
            GAUSS_SLOT
        } else {
            self.dummy
        };
        let operand = g.operand.unwrap_or(self.dummy);
        let slots = [
            g.src.buf,
            out.buf,
            operand,
            self.program_buf,
            self.values_buf,
            gauss,
        ];
        self.dispatch(
            Kernel::Pointwise,
            &slots,
            push,
            Self::quads(Img {
                channels: 4,
                ..g.src
            }) / 4,
            64,
            false,
            &label,
        )?;
        Ok(out)
    }

    /// Adds a pointwise instruction on `current` (the pending group's value); a group reads at
    /// most one operand image, so another operand first runs the group.
    #[allow(clippy::too_many_arguments)]
    fn pointwise(
        &mut self,
        current: Img,
        name: &'static str,
        ins: [u32; INSTR_WORDS],
        operand: Option<usize>,
        ty: SampleType,
        channels: u32,
    ) -> Result<Img> {
        let clash = matches!((&self.group, operand), (Some(g), Some(o)) if g.operand.is_some_and(|x| x != o));
        let current = if clash {
            self.materialise(current)?
        } else {
            current
        };
        let g = self.group.get_or_insert_with(|| Group {
            src: current,
            instrs: Vec::new(),
            operand: None,
            ty: current.ty,
            channels: current.channels,
            names: Vec::new(),
        });
        g.instrs.push(ins);
        if operand.is_some() {
            g.operand = operand;
        }
        g.ty = ty;
        g.channels = channels;
        g.names.push(name);
        Ok(Img {
            ty,
            channels,
            ..current
        })
    }

    /// The current image materialised (pending pointwise work run into a device image).
    fn materialise(&mut self, current: Img) -> Result<Img> {
        let was_last = self.last;
        self.last = false;
        let out = self.flush(current);
        self.last = was_last;
        out
    }

    fn operand_buffer(&self, name: &str) -> usize {
        self.operands
            .iter()
            .find(|(n, _, _)| n == name)
            .map_or(self.dummy, |(_, b, _)| *b)
    }

    fn op(&mut self, op: &Op, current: Img) -> Result<Img> {
        let (ty, channels) = op.output_kind(current.ty, current.channels)?;
        let u8 = current.ty == SampleType::U8;
        let name = op.name();
        let mut ins = [0_u32; INSTR_WORDS];
        match op {
            Op::Gray | Op::Hsv | Op::Yuv | Op::Rgb(_) | Op::Not => {
                ins[0] = match op {
                    Op::Gray => opcode::GRAY,
                    Op::Hsv => opcode::HSV,
                    Op::Yuv => opcode::YUV,
                    Op::Rgb(ColourSpace::Hsv) => opcode::RGB_FROM_HSV,
                    Op::Rgb(ColourSpace::Yuv) => opcode::RGB_FROM_YUV,
                    Op::Rgb(ColourSpace::Gray) => opcode::RGB_FROM_GRAY,
                    _ => opcode::NOT,
                };
                self.pointwise(current, name, ins, None, ty, channels)
            }
            Op::Arith(a) => {
                ins[0] = opcode::ARITH;
                ins[1] = arith_code(a.op);
                let operand = match &a.operand {
                    Operand::Scalar(s) => {
                        ins[3] = f(if u8 {
                            scalar_u8_operand(a.op, *s)
                        } else {
                            *s as f32
                        });
                        None
                    }
                    Operand::Image(n) => {
                        ins[2] = 1;
                        Some(self.operand_buffer(n))
                    }
                };
                ins[4] = f(a.scale as f32);
                ins[5] = f(a.alpha as f32);
                ins[6] = f(a.beta as f32);
                ins[7] = f(a.gamma as f32);
                self.pointwise(current, name, ins, operand, ty, channels)
            }
            Op::Logic(l, operand) => {
                ins[0] = opcode::LOGIC;
                ins[1] = logic_code(*l);
                let image = match operand {
                    Operand::Scalar(s) if u8 => {
                        ins[3] = u32::from(imsynth_kernel::image::arith::logic_scalar_u8(*l, *s)?);
                        None
                    }
                    Operand::Scalar(s) => {
                        ins[3] = f(*s as f32);
                        None
                    }
                    Operand::Image(n) => Some(self.operand_buffer(n)),
                };
                ins[2] = u32::from(image.is_some());
                self.pointwise(current, name, ins, image, ty, channels)
            }
            Op::Threshold(t) => {
                ins[0] = opcode::THRESHOLD;
                ins[1] = threshold_code(t.kind);
                if u8 {
                    let (ti, m) = threshold_params_u8(t);
                    ins[2] = ti as u32;
                    ins[3] = u32::from(m);
                } else {
                    ins[2] = f(t.thresh as f32);
                    ins[3] = f(t.maxval.unwrap_or(1.0) as f32);
                }
                self.pointwise(current, name, ins, None, ty, channels)
            }
            Op::MultiThreshold(m) => {
                let at = self.reserve(2 * m.thresholds.len() + 1) as usize;
                for (i, &t) in m.thresholds.iter().enumerate() {
                    self.values[at + i] = if u8 {
                        t.floor().clamp(-1.0, 255.0) as i32 as u32
                    } else {
                        f(t as f32)
                    };
                }
                for (i, l) in m.class_levels().iter().enumerate() {
                    self.values[at + m.thresholds.len() + i] = u32::from(*l);
                }
                ins[0] = opcode::MULTI;
                ins[1] = m.thresholds.len() as u32;
                ins[2] = at as u32;
                self.pointwise(current, name, ins, None, ty, channels)
            }
            Op::Noise(n) => {
                match n.kind {
                    NoiseKind::Gaussian { mean, sigma } => {
                        ins[0] = opcode::NOISE_GAUSS;
                        ins[1] = seed_key(n.seed, 0);
                        ins[2] = f(mean as f32);
                        ins[3] = f(sigma as f32);
                    }
                    NoiseKind::SaltPepper { amount } => {
                        let (tp, ts) = salt_pepper_thresholds(amount);
                        ins[0] = opcode::NOISE_SP;
                        ins[1] = seed_key(n.seed, 1);
                        ins[2] = tp as u32;
                        ins[3] = (tp >> 32) as u32;
                        ins[4] = ts as u32;
                        ins[5] = (ts >> 32) as u32;
                    }
                }
                self.pointwise(current, name, ins, None, ty, channels)
            }
            Op::Equalize => {
                let src = self.materialise(current)?;
                let hist = self.histogram(src, "image.equalize.histogram")?;
                let at = self.reserve(256 * src.channels as usize);
                let mut push = Self::push(src);
                push.mode = 0;
                push.p[0] = at;
                self.dispatch(
                    Kernel::Scan,
                    &[hist, self.values_buf],
                    push,
                    1,
                    1,
                    false,
                    "image.equalize.lut",
                )?;
                ins[0] = opcode::LUT;
                ins[1] = at;
                self.pointwise(src, name, ins, None, ty, channels)
            }
            Op::Otsu(o) => self.otsu(current, o, ty, channels),
            Op::Normalize(n) => self.normalize(current, n, ty, channels),
            Op::AdaptiveThreshold(a) => self.adaptive(current, a, ty, channels),
            Op::Gaussian(g) => self.gaussian(current, g),
            Op::Box { ksize, border } => self.box_filter(current, *ksize, *border),
            Op::Median { ksize } => {
                let src = self.materialise(current)?;
                let out = self.image("image.median", src, ty, channels)?;
                let mut push = Self::push(src);
                push.ksize = *ksize;
                self.dispatch(
                    Kernel::Median,
                    &[src.buf, out.buf],
                    push,
                    Self::quads(src),
                    64,
                    false,
                    "image.median",
                )?;
                Ok(out)
            }
            Op::Sobel(s) => self.deriv(current, Deriv::Sobel(*s), ty, channels),
            Op::Laplacian(l) => self.deriv(current, Deriv::Laplacian(*l), ty, channels),
            Op::Canny(c) => self.canny(current, c),
            Op::Morph(m, e) => self.morph(current, *m, e),
            Op::Label(c) => self.label(current, *c),
        }
    }

    /// 256-bin histograms of `src` (8-bit) into a new buffer.
    fn histogram(&mut self, src: Img, label: &str) -> Result<usize> {
        let hist = self.alloc(label, u64::from(src.channels) * 256, false)?;
        self.fill(hist, 0);
        let push = Self::push(src);
        self.dispatch(
            Kernel::Histogram,
            &[src.buf, hist],
            push,
            Self::quads(src),
            256,
            false,
            label,
        )?;
        Ok(hist)
    }

    fn otsu(&mut self, current: Img, o: &Otsu, ty: SampleType, channels: u32) -> Result<Img> {
        let src = self.materialise(current)?;
        let hist = self.histogram(src, "image.otsu.histogram")?;
        let at = self.reserve(1);
        let mut push = Self::push(src);
        push.mode = 1;
        push.p[0] = at;
        self.dispatch(
            Kernel::Scan,
            &[hist, self.values_buf],
            push,
            1,
            1,
            false,
            "image.otsu.threshold",
        )?;
        self.otsu_at = Some(at as usize);
        let mut ins = [0_u32; INSTR_WORDS];
        ins[0] = opcode::OTSU;
        ins[1] = at;
        ins[2] = u32::from(imsynth_kernel::image::types::saturate_u8_f64(o.maxval));
        ins[3] = u32::from(o.invert);
        self.pointwise(src, "otsu", ins, None, ty, channels)
    }

    fn normalize(
        &mut self,
        current: Img,
        n: &Normalize,
        ty: SampleType,
        channels: u32,
    ) -> Result<Img> {
        let src = self.materialise(current)?;
        let mm = self.alloc("image.normalize.minmax", 2, false)?;
        self.fill(mm, u32::MAX);
        let push = Self::push(src);
        self.dispatch(
            Kernel::MinMax,
            &[src.buf, mm],
            push,
            Self::quads(src) * if src.ty == SampleType::U8 { 1 } else { 4 },
            256,
            false,
            "image.normalize.minmax",
        )?;
        let at = self.reserve(2);
        let beta = n
            .beta
            .unwrap_or(if ty == SampleType::U8 { 255.0 } else { 1.0 });
        let mut push = Self::push(src);
        push.mode = 2;
        push.p[0] = at;
        let (a, b) = (n.alpha.to_bits(), beta.to_bits());
        push.p[1] = a as u32;
        push.p[2] = (a >> 32) as u32;
        push.p[3] = b as u32;
        push.p[4] = (b >> 32) as u32;
        self.dispatch(
            Kernel::Scan,
            &[mm, self.values_buf],
            push,
            1,
            1,
            false,
            "image.normalize.coefficients",
        )?;
        let mut ins = [0_u32; INSTR_WORDS];
        ins[0] = opcode::NORMALIZE;
        ins[1] = at;
        ins[2] = u32::from(ty == SampleType::U8);
        self.pointwise(src, "normalize", ins, None, ty, channels)
    }

    /// Row pass then column pass of a separable filter: `row_mode`, `col_mode` as in the
    /// shaders, taps as words, the constant sample and constant row, and the column pass's
    /// extra word (box area or scale).
    #[allow(clippy::too_many_arguments)]
    fn separable(
        &mut self,
        src: Img,
        label: &str,
        (row_mode, col_mode): (u32, u32),
        taps: &[u32],
        border: Border,
        (constant, constant_row, extra): (u32, u32, u32),
        out_ty: SampleType,
    ) -> Result<Img> {
        let ksize = taps.len() as u32;
        let taps_buf = self.host_buffer(&format!("{label}.taps"), taps)?;
        let inter_words =
            u64::from(src.height) * u64::from(pitch(src.width)) * u64::from(src.channels)
                / if row_mode == 0 { 2 } else { 1 };
        let inter = self.alloc(
            &format!(
                "{label}.rows ({}x{}, {} channels)",
                src.width, src.height, src.channels
            ),
            inter_words,
            false,
        )?;
        let mut push = Self::push(src);
        push.mode = row_mode;
        push.ksize = ksize;
        push.border = border.code();
        push.p[0] = constant;
        self.dispatch(
            Kernel::SepRow,
            &[src.buf, taps_buf, inter],
            push,
            Self::quads(src),
            64,
            false,
            &format!("{label}.row"),
        )?;
        let out = self.image(label, src, out_ty, src.channels)?;
        let mut push = Self::push(src);
        push.mode = col_mode;
        push.ksize = ksize;
        push.border = border.code();
        push.dst_format = format_of(out_ty);
        push.p[0] = constant_row;
        push.p[1] = extra;
        self.dispatch(
            Kernel::SepCol,
            &[inter, taps_buf, out.buf],
            push,
            Self::quads(src),
            64,
            false,
            &format!("{label}.col"),
        )?;
        Ok(out)
    }

    fn gaussian(&mut self, current: Img, g: &Gaussian) -> Result<Img> {
        let src = self.materialise(current)?;
        if src.ty == SampleType::U8 {
            let k = gaussian_kernel_fixed(g.size(true) as usize, g.sigma);
            let c = u32::from(saturate_u8(g.border.value()));
            let row: u32 = k.iter().map(|&t| t * c).sum();
            self.separable(
                src,
                "image.gaussian",
                (0, 0),
                &k,
                g.border,
                (c, row, 0),
                SampleType::U8,
            )
        } else {
            let k = gaussian_kernel_f32(g.size(false) as usize, g.sigma);
            let c = g.border.value();
            let mut row = 0.0_f32;
            for &t in &k {
                row += t * c;
            }
            let taps: Vec<u32> = k.iter().map(|&t| f(t)).collect();
            self.separable(
                src,
                "image.gaussian",
                (2, 2),
                &taps,
                g.border,
                (f(c), f(row), 0),
                SampleType::F32,
            )
        }
    }

    fn box_filter(&mut self, current: Img, ksize: u32, border: Border) -> Result<Img> {
        let src = self.materialise(current)?;
        if src.ty == SampleType::U8 {
            if ksize > 257 {
                return Err(ImageError::BadParam {
                    op: "box",
                    param: "ksize",
                    value: ksize.to_string(),
                    reason: "the GPU box filter keeps row sums in 16 bits: at most 257".into(),
                }
                .into());
            }
            let c = u32::from(saturate_u8(border.value()));
            let taps = vec![1_u32; ksize as usize];
            self.separable(
                src,
                "image.box",
                (0, 1),
                &taps,
                border,
                (c, c * ksize, ksize * ksize),
                SampleType::U8,
            )
        } else {
            let c = border.value();
            let mut row = 0.0_f32;
            for _ in 0..ksize {
                row += 1.0 * c;
            }
            let taps = vec![f(1.0); ksize as usize];
            let scale = 1.0 / (ksize * ksize) as f32;
            self.separable(
                src,
                "image.box",
                (2, 4),
                &taps,
                border,
                (f(c), f(row), f(scale)),
                SampleType::F32,
            )
        }
    }

    fn adaptive(
        &mut self,
        current: Img,
        a: &AdaptiveThreshold,
        ty: SampleType,
        channels: u32,
    ) -> Result<Img> {
        let src = self.materialise(current)?;
        let mean = match a.method {
            AdaptiveMethod::Mean => {
                let taps = vec![1_u32; a.block as usize];
                self.separable(
                    src,
                    "image.adaptive_threshold.mean",
                    (0, 1),
                    &taps,
                    Border::Replicate,
                    (0, 0, a.block * a.block),
                    SampleType::U8,
                )?
            }
            AdaptiveMethod::Gaussian => {
                let taps: Vec<u32> = gaussian_kernel_f32(a.block as usize, 0.0)
                    .iter()
                    .map(|&t| f(t))
                    .collect();
                self.separable(
                    src,
                    "image.adaptive_threshold.mean",
                    (1, 3),
                    &taps,
                    Border::Replicate,
                    (0, 0, 0),
                    SampleType::U8,
                )?
            }
        };
        let mut ins = [0_u32; INSTR_WORDS];
        ins[0] = opcode::ADAPTIVE;
        ins[1] = a.delta() as u32;
        ins[2] = if a.maxval < 0.0 {
            0
        } else {
            u32::from(imsynth_kernel::image::types::saturate_u8_f64(a.maxval))
        };
        ins[3] = u32::from(a.invert);
        self.pointwise(src, "adaptive_threshold", ins, Some(mean.buf), ty, channels)
    }

    fn deriv(&mut self, current: Img, d: Deriv, ty: SampleType, channels: u32) -> Result<Img> {
        let src = self.materialise(current)?;
        let name = match d {
            Deriv::Sobel(_) => "image.sobel",
            Deriv::Laplacian(_) => "image.laplacian",
        };
        let out = self.image(name, src, ty, channels)?;
        let mut push = Self::push(src);
        push.dst_format = format_of(ty);
        let border = match d {
            Deriv::Sobel(s) => {
                push.mode = 0;
                push.p[0] = match s.output {
                    SobelOutput::Dx => 0,
                    SobelOutput::Dy => 1,
                    SobelOutput::Magnitude => 2,
                    SobelOutput::Direction => 3,
                };
                push.p[1] = u32::from(s.norm == Norm::L2);
                s.border
            }
            Deriv::Laplacian(l) => {
                push.mode = 1;
                push.p[2] = l.neighbours;
                l.border
            }
        };
        push.border = border.code();
        push.p[3] = if src.ty == SampleType::U8 {
            f(f32::from(saturate_u8(border.value())))
        } else {
            f(border.value())
        };
        self.dispatch(
            Kernel::Deriv,
            &[src.buf, out.buf],
            push,
            Self::quads(src),
            64,
            false,
            name,
        )?;
        Ok(out)
    }

    /// Union-find over the non-zero pixels of `fg` (1 channel; `class_map` for Canny's u32
    /// map indexed without padding) with `connectivity`; returns the label buffer.
    fn union_find(
        &mut self,
        fg: Img,
        class_map: bool,
        connectivity: u32,
        label: &str,
    ) -> Result<usize> {
        let n = u64::from(fg.width) * u64::from(fg.height);
        let l = self.alloc(
            &format!("{label}.labels ({}x{})", fg.width, fg.height),
            n,
            false,
        )?;
        let mut push = Self::push(fg);
        if class_map {
            push.pitch = fg.width;
            push.src_format = format::U32;
        }
        push.p[0] = connectivity;
        for (mode, what) in [(0, "init"), (1, "merge"), (2, "compress")] {
            push.mode = mode;
            self.dispatch(
                Kernel::Uf,
                &[fg.buf, l],
                push,
                n,
                64,
                false,
                &format!("{label}.{what}"),
            )?;
        }
        Ok(l)
    }

    fn canny(&mut self, current: Img, c: &Canny) -> Result<Img> {
        let src = self.materialise(current)?;
        let n = u64::from(src.width) * u64::from(src.height);
        let what = |s: &str| format!("image.canny.{s} ({}x{})", src.width, src.height);
        let mag = self.alloc(&what("magnitude"), n, false)?;
        let sector = self.alloc(&what("sector"), n, false)?;
        let class = self.alloc(&what("class"), n, false)?;
        let flags = self.alloc(&what("flags"), n, false)?;
        let mut push = Self::push(src);
        if src.ty == SampleType::U8 {
            push.p[0] = canny_threshold_i32(c.low, c.l2) as u32;
            push.p[1] = canny_threshold_i32(c.high, c.l2) as u32;
        } else {
            push.p[0] = f(canny_threshold_f32(c.low, c.l2));
            push.p[1] = f(canny_threshold_f32(c.high, c.l2));
        }
        push.p[2] = u32::from(c.l2);
        let d = self.dummy;
        push.mode = 0;
        self.dispatch(
            Kernel::Canny,
            &[src.buf, mag, sector, class, d, flags, d],
            push,
            n,
            64,
            false,
            "image.canny.gradient",
        )?;
        push.mode = 1;
        self.dispatch(
            Kernel::Canny,
            &[src.buf, mag, sector, class, d, flags, d],
            push,
            n,
            64,
            false,
            "image.canny.suppression",
        )?;
        let class_img = Img {
            buf: class,
            ty: SampleType::U32,
            ..src
        };
        let l = self.union_find(class_img, true, 8, "image.canny.hysteresis")?;
        self.fill(flags, 0);
        push.mode = 2;
        self.dispatch(
            Kernel::Canny,
            &[src.buf, mag, sector, class, l, flags, d],
            push,
            n,
            64,
            false,
            "image.canny.strong",
        )?;
        let out = self.image("image.canny", src, SampleType::U8, 1)?;
        push.mode = 3;
        let quads = u64::from(src.height) * u64::from(pitch(src.width) / 4);
        self.dispatch(
            Kernel::Canny,
            &[src.buf, mag, sector, class, l, flags, out.buf],
            push,
            quads,
            64,
            false,
            "image.canny.edges",
        )?;
        Ok(out)
    }

    fn morph(&mut self, current: Img, m: MorphOp, e: &Element) -> Result<Img> {
        let src = self.materialise(current)?;
        let passes: Vec<u32> = match m {
            MorphOp::Erode => vec![0],
            MorphOp::Dilate => vec![1],
            MorphOp::Open => vec![0, 1],
            MorphOp::Close => vec![1, 0],
        };
        let rect = e.rows.iter().all(|r| *r == Some((0, e.size - 1)));
        // A rectangle is a row element then a column element.
        let elements: Vec<(u32, u32, Vec<u32>)> = if rect && e.size > 1 {
            vec![
                (1, e.size, span_words(&[Some((0, e.size - 1))])),
                (e.size, 1, span_words(&vec![Some((0, 0)); e.size as usize])),
            ]
        } else {
            vec![(e.size, e.size, span_words(&e.rows))]
        };
        let mut spans = Vec::new();
        for (k, (_, _, words)) in elements.iter().enumerate() {
            spans.push(self.host_buffer(&format!("image.{}.element{k}", morph_name(m)), words)?);
        }
        let steps = passes.len() * elements.len();
        let mut img = src;
        let mut step = 0;
        for &mode in &passes {
            for (k, (eh, ew, _)) in elements.iter().enumerate() {
                step += 1;
                let was_last = self.last;
                self.last = was_last && step == steps;
                let out = self.image(
                    &format!("image.{}", morph_name(m)),
                    img,
                    img.ty,
                    img.channels,
                );
                self.last = was_last;
                let out = out?;
                let mut push = Self::push(img);
                push.mode = mode;
                push.p[0] = *eh;
                push.p[1] = *ew;
                let label = format!(
                    "image.{}.{}",
                    morph_name(m),
                    if mode == 0 { "erode" } else { "dilate" }
                );
                self.dispatch(
                    Kernel::Morph,
                    &[img.buf, spans[k], out.buf],
                    push,
                    Self::quads(img),
                    64,
                    false,
                    &label,
                )?;
                img = out;
            }
        }
        Ok(img)
    }

    fn label(&mut self, current: Img, c: Connectivity) -> Result<Img> {
        let src = self.materialise(current)?;
        let (w, h) = (u64::from(src.width), u64::from(src.height));
        let conn = if c == Connectivity::Four { 4 } else { 8 };
        let l = self.union_find(src, false, conn, "image.label")?;
        let n = w * h;
        let chunks = n.div_ceil(1024).max(1);
        let most = if c == Connectivity::Four {
            n.div_ceil(2)
        } else {
            w.div_ceil(2) * h.div_ceil(2)
        }
        .max(1);
        let counts = self.alloc("image.label.counts", chunks, false)?;
        let offsets = self.alloc("image.label.offsets", chunks + 1, true)?;
        let area = self.alloc(
            &format!("image.label.area (up to {most} components)"),
            most,
            true,
        )?;
        let boxes = self.alloc(
            &format!("image.label.boxes (up to {most} components)"),
            4 * most,
            true,
        )?;
        let sums = self.alloc(
            &format!("image.label.sums (up to {most} components)"),
            4 * most,
            true,
        )?;
        self.fill(area, 0);
        self.fill(boxes, u32::MAX);
        self.fill(sums, 0);
        let out = self.image("image.label", src, SampleType::U32, 1)?;
        let mut push = Self::push(src);
        push.count = chunks as u32;
        let slots = [l, counts, offsets, out.buf, area, boxes, sums];
        push.mode = 0;
        self.dispatch(
            Kernel::Label,
            &slots,
            push,
            chunks * 256,
            256,
            true,
            "image.label.count",
        )?;
        let mut scan = Self::push(src);
        scan.mode = 3;
        scan.count = chunks as u32;
        self.dispatch(
            Kernel::Scan,
            &[counts, offsets],
            scan,
            1,
            1,
            false,
            "image.label.offsets",
        )?;
        push.mode = 1;
        self.dispatch(
            Kernel::Label,
            &slots,
            push,
            chunks * 256,
            256,
            true,
            "image.label.number",
        )?;
        push.mode = 2;
        let strips = u64::from(pitch(src.width)).div_ceil(32) * h;
        self.dispatch(
            Kernel::Label,
            &slots,
            push,
            strips,
            256,
            true,
            "image.label.final",
        )?;
        self.label = Some(LabelReadback {
            offsets,
            chunks: chunks as u32,
            area,
            boxes,
            sums,
        });
        Ok(out)
    }

    /// Submits and reads back the output image and the results.
    fn finish(mut self, out: Img) -> Result<GpuOutput> {
        let program = std::mem::take(&mut self.program);
        if !program.is_empty() {
            self.bufs[self.program_buf].write(bytemuck::cast_slice(&program))?;
        }
        let values = std::mem::take(&mut self.values);
        self.bufs[self.values_buf].write(bytemuck::cast_slice(&values))?;
        let timings = self.batch.submit()?;
        let words = image_words(out.width, out.height, out.channels, out.ty).unwrap_or(0) as usize;
        let data: Vec<u32> = self.bufs[out.buf].read(words)?;
        let image = unpack(&data, out.width, out.height, out.channels, out.ty)?;
        let threshold = match self.otsu_at {
            Some(at) => {
                let v: Vec<u32> = self.bufs[self.values_buf].read(at + 1)?;
                Some(v[at] as u8)
            }
            None => None,
        };
        let components = match &self.label {
            Some(r) => {
                let offsets: Vec<u32> = self.bufs[r.offsets].read(r.chunks as usize + 1)?;
                let count = offsets[r.chunks as usize] as usize;
                let area: Vec<u32> = self.bufs[r.area].read(count)?;
                let boxes: Vec<u32> = self.bufs[r.boxes].read(4 * count)?;
                let sums: Vec<u64> = self.bufs[r.sums].read(2 * count)?;
                Some(
                    (0..count)
                        .map(|i| {
                            ComponentSums {
                                area: u64::from(area[i]),
                                x: (boxes[4 * i], !boxes[4 * i + 2]),
                                y: (boxes[4 * i + 1], !boxes[4 * i + 3]),
                                sum: (sums[2 * i], sums[2 * i + 1]),
                            }
                            .component(i as u32 + 1)
                        })
                        .collect(),
                )
            }
            None => None,
        };
        Ok(GpuOutput {
            image,
            threshold,
            components,
            timings,
        })
    }
}

/// A derivative op.
#[derive(Clone, Copy)]
enum Deriv {
    Sobel(Sobel),
    Laplacian(Laplacian),
}

fn morph_name(m: MorphOp) -> &'static str {
    match m {
        MorphOp::Erode => "erode",
        MorphOp::Dilate => "dilate",
        MorphOp::Open => "open",
        MorphOp::Close => "close",
    }
}

/// The Data Matrix reader's front end on the GPU: each image op the reader asks for
/// (`imsynth_kernel::dmc::localise`) runs as its kernel, so a reading with this front end
/// equals one with the CPU reference `imsynth_kernel::dmc::Cpu` (`tests/tests/dmc_gpu_cpu.rs`).
/// A device error or limit is reported as the reader's image-step error.
impl FrontEnd for ImageGpu<'_> {
    fn run(&self, op: &Op, image: &AnyImage) -> std::result::Result<AnyImage, DmcError> {
        self.run_chain(std::slice::from_ref(op), image)
            .map(|out| out.image)
            .map_err(|e| DmcError::Image(format!("GPU front end: {e}")))
    }
}
