//! The skinning entry point: checks the buffers once, picks a kernel for the method and the
//! influence width, and runs it over fixed-size vertex blocks in parallel.

use glam::{Affine3A, Vec3, Vec3A};

use super::Influences;
use crate::error::{check_len, Error, Result};

/// How joint transforms are combined at a vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// The transform of the joint with the largest weight (segmented, no blending).
    Rigid,
    /// Linear blend skinning: the weighted sum of the matrices (collapses under twist).
    Linear,
    /// Dual quaternion skinning (Kavan et al. 2008), Blender's "Preserve Volume".
    DualQuat,
    /// Centre-of-rotation skinning (Le & Hodgins 2016): needs per-vertex centres, so it runs
    /// through [`super::cor::deform_cor`]; [`deform`] refuses it.
    Cor,
}

impl Method {
    /// The name used on the command line and in files: `rigid`, `lbs`, `dqs`, `cor`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Rigid => "rigid",
            Method::Linear => "lbs",
            Method::DualQuat => "dqs",
            Method::Cor => "cor",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Method> {
        match s {
            "rigid" => Ok(Method::Rigid),
            "lbs" => Ok(Method::Linear),
            "dqs" => Ok(Method::DualQuat),
            "cor" => Ok(Method::Cor),
            _ => Err(Error::invalid(
                "skinning method",
                format!("'{s}' is not one of lbs, dqs, cor, rigid"),
            )),
        }
    }
}

/// Vertices per parallel task. Fixed, so that the work split never depends on the thread count
/// (each vertex is computed alone anyway, so results are bit-identical for any split).
pub(super) const BLOCK: usize = 2048;

/// A skinning job over caller-owned buffers, as ozz-animation's `SkinningJob`: deforms bind-pose
/// `positions` (and `normals`, which may be empty) by the skinning `palette`.
///
/// Normals are transformed by the blended 3×3 and renormalised (exact for rotations and uniform
/// scale). [`SkinningJob::run`] runs on the current rayon pool; the per-vertex work allocates
/// nothing (DQS converts the palette into one small `Vec` per run, one entry per joint).
///
/// Run it from outside any pool, or from a thread that is one of the pool's workers
/// (`ThreadPoolBuilder::use_current_thread`): `pool.install(|| job.run())` from another thread
/// hands every call to a worker and puts the caller to sleep (`docs/bench/skinning.md`).
#[derive(Debug)]
pub struct SkinningJob<'a> {
    /// How joint transforms are combined at a vertex.
    pub method: Method,
    /// Skinning matrices, joint model matrix × inverse bind matrix (see [`super::palette`]):
    /// more than `influences.max_joint()` of them, all finite.
    pub palette: &'a [Affine3A],
    /// Joint indices into `palette` and weights, a fixed width per vertex; its vertex count is
    /// the job's.
    pub influences: &'a Influences,
    /// Bind-pose positions, one per vertex of `influences`.
    pub positions: &'a [Vec3],
    /// Bind-pose normals, one per vertex, or empty when there are none.
    pub normals: &'a [Vec3],
    /// Deformed positions, the length of `positions`.
    pub out_positions: &'a mut [Vec3],
    /// Deformed normals, the length of `normals` (empty when there are none).
    pub out_normals: &'a mut [Vec3],
    /// At most this many threads of the current pool (0 counts as 1, more than the pool has
    /// counts as the pool). With 1 the calling thread does all the work: for a job of a few tens
    /// of microseconds that is faster than waking a second thread. Same output whatever the
    /// count.
    pub threads: usize,
}

impl SkinningJob<'_> {
    /// Checks the size contracts of the fields and that the palette covers every influence and
    /// is finite.
    pub fn validate(&self) -> Result<()> {
        let n = self.influences.vertex_count();
        check_len("positions", self.positions.len(), n)?;
        check_len("output positions", self.out_positions.len(), n)?;
        if !self.normals.is_empty() {
            check_len("normals", self.normals.len(), n)?;
        }
        check_len("output normals", self.out_normals.len(), self.normals.len())?;
        if n == 0 {
            return Ok(());
        }
        if self.influences.max_joint() >= self.palette.len() {
            return Err(Error::invalid(
                "palette",
                format!(
                    "has {} matrices, the influences use joint {}",
                    self.palette.len(),
                    self.influences.max_joint()
                ),
            ));
        }
        if let Some(i) = self.palette.iter().position(|m| !m.is_finite()) {
            return Err(Error::invalid(
                format!("palette matrix {i}"),
                "is not finite",
            ));
        }
        Ok(())
    }

    /// [`SkinningJob::validate`], then writes `out_positions` and `out_normals`.
    pub fn run(&mut self) -> Result<()> {
        self.validate()?;
        if self.influences.vertex_count() == 0 {
            return Ok(());
        }
        let palette = self.palette;
        let buffers = Buffers {
            threads: self.threads.clamp(1, rayon::current_num_threads()),
            influences: self.influences,
            positions: self.positions,
            normals: self.normals,
            out_positions: &mut *self.out_positions,
            out_normals: &mut *self.out_normals,
        };
        match self.method {
            Method::Rigid => buffers.run(&super::rigid::Rigid { palette }),
            Method::Linear => buffers.run(&super::linear::Linear { palette }),
            Method::DualQuat => {
                let dq = super::dual_quat::DqPalette::new(palette);
                if dq.is_rigid() {
                    buffers.run(&dq.rigid())
                } else {
                    buffers.run(&dq.scaled())
                }
            }
            Method::Cor => {
                return Err(Error::invalid(
                    "skinning method cor",
                    "needs centres: skin::cor",
                ))
            }
        }
        Ok(())
    }
}

/// A [`SkinningJob`] on every thread of the current pool, in one call.
pub fn deform(
    method: Method,
    palette: &[Affine3A],
    influences: &Influences,
    positions: &[Vec3],
    normals: &[Vec3],
    out_positions: &mut [Vec3],
    out_normals: &mut [Vec3],
) -> Result<()> {
    SkinningJob {
        method,
        palette,
        influences,
        positions,
        normals,
        out_positions,
        out_normals,
        threads: rayon::current_num_threads(),
    }
    .run()
}

/// What a deformer computes per vertex: a blended transform from the vertex's influences, then
/// its action on a point and on a normal. `joints` and `weights` have the influence width; the
/// kernels loop over them, which the compiler unrolls when the width is a constant.
pub(super) trait Kernel: Sync {
    type Blend;
    fn blend(&self, joints: &[u16], weights: &[f32]) -> Self::Blend;
    fn point(blend: &Self::Blend, p: Vec3A) -> Vec3A;
    fn normal(blend: &Self::Blend, n: Vec3A) -> Vec3A;

    /// Blends four consecutive vertices (`joints` and `weights` hold `4 * width` entries); one at
    /// a time unless a kernel does better with the vertices in SIMD lanes.
    #[inline(always)]
    fn blend4(&self, joints: &[u16], weights: &[f32], width: usize) -> [Self::Blend; 4] {
        std::array::from_fn(|i| {
            self.blend(
                &joints[i * width..(i + 1) * width],
                &weights[i * width..(i + 1) * width],
            )
        })
    }

    /// Skins a block with the widest SIMD the CPU and the kernel have: [`block`] compiled for
    /// AVX2 + FMA ([`block_avx2`]) unless a kernel has its own lane kernels (LBS and rigid DQS:
    /// AVX-512 where the CPU has it and the block fits, else AVX2). `W` is the influence width,
    /// 0 when only known at run time.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (`crate::cpu::avx2`).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn block_simd<const W: usize>(&self, b: Block<'_>)
    where
        Self: Sized,
    {
        // SAFETY: the caller promises AVX2 and FMA, `block_avx2`'s features.
        unsafe { block_avx2::<Self, W>(self, b) }
    }
}

/// The slices of one block of vertices: `width` influences per vertex; `normals` and
/// `out_normals` are empty when there are no normals.
pub(super) struct Block<'a> {
    pub width: usize,
    pub joints: &'a [u16],
    pub weights: &'a [f32],
    pub positions: &'a [Vec3],
    pub out_positions: &'a mut [Vec3],
    pub normals: &'a [Vec3],
    pub out_normals: &'a mut [Vec3],
}

struct Buffers<'a> {
    /// At most the current pool's.
    threads: usize,
    influences: &'a Influences,
    positions: &'a [Vec3],
    normals: &'a [Vec3],
    out_positions: &'a mut [Vec3],
    out_normals: &'a mut [Vec3],
}

impl Buffers<'_> {
    /// Dispatches on the width: 3, 4 and 8 get their own compiled loop, others the generic one.
    fn run<K: Kernel>(self, kernel: &K) {
        match self.influences.width() {
            3 => self.run_width::<K, 3>(kernel),
            4 => self.run_width::<K, 4>(kernel),
            8 => self.run_width::<K, 8>(kernel),
            _ => self.run_width::<K, 0>(kernel),
        }
    }

    /// `W == 0` means the width is only known at run time.
    ///
    /// The blocks are shared by [`crate::threads::claim_each`]: the calling thread skins blocks
    /// itself and `threads - 1` tasks on the current rayon pool join it.
    fn run_width<K: Kernel, const W: usize>(self, kernel: &K) {
        let width = self.influences.width();
        let normals = self
            .normals
            .chunks(BLOCK)
            .map(Some)
            .chain(std::iter::repeat_with(|| None));
        let out_normals = self
            .out_normals
            .chunks_mut(BLOCK)
            .map(Some)
            .chain(std::iter::repeat_with(|| None));
        let blocks = self
            .influences
            .joints()
            .chunks(BLOCK * width)
            .zip(self.influences.weights().chunks(BLOCK * width))
            .zip(
                self.positions
                    .chunks(BLOCK)
                    .zip(self.out_positions.chunks_mut(BLOCK)),
            )
            .zip(normals.zip(out_normals))
            .map(
                |(((joints, weights), (positions, out_positions)), (normals, out_normals))| Block {
                    width,
                    joints,
                    weights,
                    positions,
                    out_positions,
                    normals: normals.unwrap_or(&[]),
                    out_normals: out_normals.unwrap_or(&mut []),
                },
            );
        let count = self.positions.len().div_ceil(BLOCK);
        crate::threads::claim_each(self.threads, count, blocks, |b| dispatch::<K, W>(kernel, b));
    }
}

/// Runs the kernel's SIMD block ([`Kernel::block_simd`]) when the CPU has AVX2 and FMA (the
/// default build targets plain x86-64, SSE2), else [`block`] as built.
#[inline(always)]
fn dispatch<K: Kernel, const W: usize>(kernel: &K, b: Block<'_>) {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2() {
        // SAFETY: the features were just detected.
        unsafe { kernel.block_simd::<W>(b) };
        return;
    }
    block::<K, W>(kernel, b)
}

/// [`block`] compiled for AVX2 + FMA (callable where the CPU has them, `crate::cpu::avx2`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
pub(super) fn block_avx2<K: Kernel, const W: usize>(kernel: &K, b: Block<'_>) {
    block::<K, W>(kernel, b)
}

/// Starts of the `lanes`-vertex groups covering `0..n` (`n >= lanes`): when `n` is not a
/// multiple of `lanes` the last group is the last `lanes` vertices, overlapping the one before
/// (those vertices are computed again, to the same bits).
#[inline(always)]
pub(super) fn group_starts(n: usize, lanes: usize) -> impl Iterator<Item = usize> {
    let last = (!n.is_multiple_of(lanes)).then_some(n - lanes);
    (0..n / lanes).map(move |g| lanes * g).chain(last)
}

/// One block: groups of four vertices through [`Kernel::blend4`]; when the count is not a
/// multiple of four, the last group is the block's last four vertices (recomputing up to three,
/// with the same result), so that every vertex of a block of four or more takes the same
/// arithmetic. Blocks of fewer than four vertices go one by one.
#[inline(always)]
pub(super) fn block<K: Kernel, const W: usize>(kernel: &K, b: Block<'_>) {
    let width = if W == 0 { b.width } else { W };
    let (js, ws, ps, out, ns, out_n) = (
        b.joints,
        b.weights,
        b.positions,
        b.out_positions,
        b.normals,
        b.out_normals,
    );
    let n = ps.len();
    if n < 4 {
        for v in 0..n {
            let blend = kernel.blend(
                &js[v * width..(v + 1) * width],
                &ws[v * width..(v + 1) * width],
            );
            out[v] = K::point(&blend, Vec3A::from(ps[v])).into();
            if !ns.is_empty() {
                out_n[v] = K::normal(&blend, Vec3A::from(ns[v])).into();
            }
        }
        return;
    }
    for v in group_starts(n, 4) {
        let e = v * width;
        let blend = kernel.blend4(&js[e..e + 4 * width], &ws[e..e + 4 * width], width);
        for (i, m) in blend.iter().enumerate() {
            out[v + i] = K::point(m, Vec3A::from(ps[v + i])).into();
        }
        if !ns.is_empty() {
            for (i, m) in blend.iter().enumerate() {
                out_n[v + i] = K::normal(m, Vec3A::from(ns[v + i])).into();
            }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::skin::{dual_quat::DqPalette, linear::Linear, rigid::Rigid};
    use glam::{Affine3A, Quat};

    /// A random rigid palette, `width` random weights per vertex, unit normals.
    struct SkinningWorkload {
        palette: Vec<Affine3A>,
        influences: Influences,
        positions: Vec<Vec3>,
        normals: Vec<Vec3>,
    }

    impl SkinningWorkload {
        fn new(vertices: usize, width: usize, joints: usize) -> Result<Self> {
            let mut rng = Rng(0x5eed_0001);
            let mut v = || Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric());
            let palette = (0..joints)
                .map(|_| {
                    let (a, b) = (v(), v());
                    let q = Quat::from_xyzw(a.x, a.y, a.z, b.x + 1.5).normalize();
                    Affine3A::from_rotation_translation(q, b)
                })
                .collect();
            let positions = (0..vertices).map(|_| v()).collect();
            let normals = (0..vertices).map(|_| v().normalize_or(Vec3::Y)).collect();
            let js = (0..vertices * width)
                .map(|_| (rng.next_f32() * joints as f32) as u16 % joints as u16)
                .collect();
            let ws = (0..vertices * width)
                .map(|_| rng.next_f32() + 0.01)
                .collect();
            Ok(SkinningWorkload {
                palette,
                influences: Influences::new(width, js, ws, joints)?,
                positions,
                normals,
            })
        }

        fn vertex_count(&self) -> usize {
            self.positions.len()
        }
    }

    #[test]
    fn a_job_checks_its_size_contracts_and_gives_the_same_bits_on_any_thread_count() {
        let w = SkinningWorkload::new(5000, 4, 16).unwrap();
        let n = w.vertex_count();
        let run = |threads: usize| {
            let (mut p, mut q) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
            SkinningJob {
                method: Method::DualQuat,
                palette: &w.palette,
                influences: &w.influences,
                positions: &w.positions,
                normals: &w.normals,
                out_positions: &mut p,
                out_normals: &mut q,
                threads,
            }
            .run()
            .unwrap();
            (p, q)
        };
        let one = run(1);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        assert!(pool.install(|| run(usize::MAX)) == one);
        assert!(run(0) == one);

        let mut out = vec![Vec3::ZERO; n];
        let mut job = SkinningJob {
            method: Method::Linear,
            palette: &w.palette[..3],
            influences: &w.influences,
            positions: &w.positions,
            normals: &[],
            out_positions: &mut out,
            out_normals: &mut [],
            threads: 1,
        };
        assert!(job
            .validate()
            .unwrap_err()
            .to_string()
            .contains("3 matrices"));
        job.palette = &w.palette;
        assert!(job.validate().is_ok());
        job.normals = &w.normals[..n - 1];
        assert!(job.run().is_err());
    }

    /// Rust does not fuse multiplies and adds on its own, and the 8-lane DQS does the 4-lane
    /// blend's operations in its order, so the AVX2 build must give the bits of the baseline build
    /// (which CPUs without AVX2 run, and this test otherwise never would), for every block length.
    #[test]
    fn avx2_build_gives_the_bits_of_the_baseline_build() {
        if !crate::cpu::or_skip(crate::cpu::avx2(), "skin::deform avx2 bits", "AVX2") {
            return;
        }
        /// Output bits of one block of the first `len` vertices, with width `W` (0: run time).
        fn bits<K: Kernel, const W: usize>(
            k: &K,
            w: &SkinningWorkload,
            len: usize,
            avx2: bool,
        ) -> [Vec<u32>; 2] {
            let width = w.influences.width();
            let (mut p, mut q) = (vec![Vec3::ZERO; len], vec![Vec3::ZERO; len]);
            let b = Block {
                width,
                joints: &w.influences.joints()[..len * width],
                weights: &w.influences.weights()[..len * width],
                positions: &w.positions[..len],
                out_positions: &mut p,
                normals: &w.normals[..len],
                out_normals: &mut q,
            };
            if avx2 {
                // SAFETY: detected by the caller.
                unsafe { k.block_simd::<W>(b) }
            } else {
                block::<K, W>(k, b)
            }
            [p, q].map(|v| {
                v.iter()
                    .flat_map(|x| x.to_array().map(f32::to_bits))
                    .collect()
            })
        }
        fn compare<K: Kernel>(k: &K, w: &SkinningWorkload) {
            let width = w.influences.width();
            // Every way a block can end: lengths around the 4- and 8-vertex groups.
            for len in [w.vertex_count(), 1, 3, 4, 5, 7, 8, 9, 12, 15, 16, 17] {
                let base = bits::<K, 0>(k, w, len, false);
                let fixed = match width {
                    3 => [
                        bits::<K, 3>(k, w, len, false),
                        bits::<K, 3>(k, w, len, true),
                    ],
                    4 => [
                        bits::<K, 4>(k, w, len, false),
                        bits::<K, 4>(k, w, len, true),
                    ],
                    8 => [
                        bits::<K, 8>(k, w, len, false),
                        bits::<K, 8>(k, w, len, true),
                    ],
                    _ => [bits::<K, 0>(k, w, len, true), bits::<K, 0>(k, w, len, true)],
                };
                assert!(
                    bits::<K, 0>(k, w, len, true) == base,
                    "{len} vertices of width {width}, run-time width"
                );
                assert!(
                    fixed[0] == base && fixed[1] == base,
                    "{len} vertices of width {width}"
                );
            }
        }
        // 64 joints, and palettes small enough for the 8-lane DQS's register table.
        for (width, joints) in [
            (3, 64),
            (4, 64),
            (5, 64),
            (8, 64),
            (3, 3),
            (4, 8),
            (5, 8),
            (8, 5),
        ] {
            let mut w = SkinningWorkload::new(1003, width, joints).unwrap();
            compare(
                &Linear {
                    palette: &w.palette,
                },
                &w,
            );
            compare(
                &Rigid {
                    palette: &w.palette,
                },
                &w,
            );
            compare(&DqPalette::new(&w.palette).rigid(), &w);
            w.palette.iter_mut().for_each(|m| {
                m.matrix3 *= glam::Mat3A::from_diagonal(glam::Vec3::new(1.5, 0.7, 1.0))
            });
            compare(&DqPalette::new(&w.palette).scaled(), &w);
        }
    }
}
