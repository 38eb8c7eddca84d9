//! CMA-ES, the covariance matrix adaptation evolution strategy, as written in N. Hansen, "The CMA
//! Evolution Strategy: A Tutorial" (arXiv:1604.00772), with the tutorial's default parameters
//! (Table 1) and positive recombination weights only (the (μ/μ_w, λ)-CMA-ES of the tutorial's
//! Appendix C, `purecmaes.m`, without the "active" negative weights).
//!
//! Each generation samples λ points x_k = m + σ B D z_k (z_k ~ N(0, I), C = B D² Bᵀ), ranks them by
//! the objective, moves the mean to the weighted mean of the best μ, and adapts the step size σ by
//! cumulative step-size adaptation (path p_σ) and the covariance C by the rank-one (path p_c) and
//! rank-μ updates.
//!
//! Determinism: the samples come from a seeded generator owned by the optimiser, the λ evaluations
//! may run in parallel ([`CmaEs::minimise`] uses rayon) but are collected in sample order, and ties
//! are broken by sample index, so a seed gives the same run bit for bit at any thread count.

use rand_xoshiro::rand_core::{Rng as _, SeedableRng};
use rand_xoshiro::Xoshiro256StarStar;
use rayon::prelude::*;

/// A seeded generator: xoshiro256** (Blackman & Vigna) from `rand_xoshiro`, seeded through
/// splitmix64 (`SeedableRng::seed_from_u64`), with normal deviates by the Box–Muller transform.
/// Portable so a seed means the same numbers everywhere.
#[derive(Clone, Debug)]
pub struct Rng {
    bits: Xoshiro256StarStar,
    spare: Option<f64>,
}

impl Rng {
    /// A generator from a seed (any value, 0 included).
    pub fn new(seed: u64) -> Rng {
        Rng {
            bits: Xoshiro256StarStar::seed_from_u64(seed),
            spare: None,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.bits.next_u64()
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal deviate.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u1 in (0, 1] so the logarithm is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

/// When a run stops.
#[derive(Clone, Debug)]
pub struct Stop {
    /// Stop once the best objective value is at or below this.
    pub target: f64,
    /// Stop after this many objective evaluations (checked after each generation).
    pub max_evaluations: usize,
    /// Stop when σ times the largest standard deviation of C falls below this.
    pub tol_x: f64,
}

impl Default for Stop {
    fn default() -> Self {
        Stop {
            target: f64::NEG_INFINITY,
            max_evaluations: 100_000,
            tol_x: 1e-12,
        }
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The best value reached [`Stop::target`].
    Target,
    /// [`Stop::max_evaluations`] were spent.
    Evaluations,
    /// The distribution shrank below [`Stop::tol_x`].
    TolX,
}

/// What one generation did (for progress reports).
#[derive(Clone, Debug)]
pub struct Generation {
    /// Generation number, from 1.
    pub generation: usize,
    /// Evaluations so far.
    pub evaluations: usize,
    /// Best objective value of this generation.
    pub best: f64,
    /// Best objective value of the run so far.
    pub best_ever: f64,
    /// Step size after the update.
    pub sigma: f64,
}

/// The result of [`CmaEs::minimise`].
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Best point evaluated.
    pub x: Vec<f64>,
    /// Its objective value.
    pub f: f64,
    /// Objective evaluations spent.
    pub evaluations: usize,
    /// Generations run.
    pub generations: usize,
    /// Why the run stopped.
    pub reason: StopReason,
}

/// The state of a CMA-ES run in `n` dimensions.
#[derive(Clone, Debug)]
pub struct CmaEs {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mueff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
    mean: Vec<f64>,
    sigma: f64,
    pc: Vec<f64>,
    ps: Vec<f64>,
    /// Covariance, row-major n × n.
    c: Vec<f64>,
    /// Eigenvectors of C (columns), row-major.
    b: Vec<f64>,
    /// Square roots of C's eigenvalues.
    d: Vec<f64>,
    generation: usize,
    evaluations: usize,
    rng: Rng,
    best: (Vec<f64>, f64),
}

impl CmaEs {
    /// A run from mean `x0` with step size `sigma0`, population `lambda` (None: the tutorial's
    /// default 4 + ⌊3 ln n⌋) and the generator seeded by `seed`.
    pub fn new(x0: &[f64], sigma0: f64, lambda: Option<usize>, seed: u64) -> CmaEs {
        let n = x0.len().max(1);
        let nf = n as f64;
        let lambda = lambda
            .unwrap_or(4 + (3.0 * nf.ln()).floor() as usize)
            .max(2);
        let mu = lambda / 2;
        // w'_i = ln((λ + 1) / 2) − ln i, i = 1..μ, normalised to sum 1.
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        let damps = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let mut eye = vec![0.0; n * n];
        for i in 0..n {
            eye[i * n + i] = 1.0;
        }
        CmaEs {
            n,
            lambda,
            weights,
            mueff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            chi_n,
            mean: x0.to_vec(),
            sigma: sigma0,
            pc: vec![0.0; n],
            ps: vec![0.0; n],
            c: eye.clone(),
            b: eye,
            d: vec![1.0; n],
            generation: 0,
            evaluations: 0,
            rng: Rng::new(seed),
            best: (x0.to_vec(), f64::INFINITY),
        }
    }

    /// Population size λ.
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// The distribution's mean.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The step size σ.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Objective evaluations told so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Best point told so far and its value.
    pub fn best(&self) -> (&[f64], f64) {
        (&self.best.0, self.best.1)
    }

    /// λ new candidate points x_k = m + σ B D z_k.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let n = self.n;
        (0..self.lambda)
            .map(|_| {
                let z: Vec<f64> = (0..n).map(|_| self.rng.normal()).collect();
                (0..n)
                    .map(|i| {
                        let bdz: f64 = (0..n).map(|j| self.b[i * n + j] * self.d[j] * z[j]).sum();
                        self.mean[i] + self.sigma * bdz
                    })
                    .collect()
            })
            .collect()
    }

    /// Updates the distribution from the points of the last [`CmaEs::ask`] and their objective
    /// values (smaller is better; NaN ranks last). Returns this generation's summary.
    pub fn tell(&mut self, xs: &[Vec<f64>], fs: &[f64]) -> Generation {
        let n = self.n;
        let nf = n as f64;
        let mu = self.weights.len();
        // Rank by value, ties (and NaN) by sample index.
        let mut order: Vec<usize> = (0..xs.len()).collect();
        let key = |f: f64| if f.is_nan() { f64::INFINITY } else { f };
        order.sort_by(|&a, &b| key(fs[a]).total_cmp(&key(fs[b])).then(a.cmp(&b)));
        self.generation += 1;
        self.evaluations += xs.len();
        let gen_best = key(fs[order[0]]);
        if gen_best < self.best.1 {
            self.best = (xs[order[0]].clone(), gen_best);
        }
        // y_i = (x_i:λ − m) / σ; mean move ⟨y⟩_w.
        let old = self.mean.clone();
        let ys: Vec<Vec<f64>> = order[..mu]
            .iter()
            .map(|&k| (0..n).map(|i| (xs[k][i] - old[i]) / self.sigma).collect())
            .collect();
        let yw: Vec<f64> = (0..n)
            .map(|i| (0..mu).map(|k| self.weights[k] * ys[k][i]).sum())
            .collect();
        for i in 0..n {
            self.mean[i] = old[i] + self.sigma * yw[i];
        }
        // C^(-1/2) ⟨y⟩_w = B D⁻¹ Bᵀ ⟨y⟩_w.
        let bt_y: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| self.b[i * n + j] * yw[i]).sum::<f64>() / self.d[j])
            .collect();
        let inv_sqrt_c_y: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| self.b[i * n + j] * bt_y[j]).sum())
            .collect();
        let a = (self.cs * (2.0 - self.cs) * self.mueff).sqrt();
        for (p, y) in self.ps.iter_mut().zip(&inv_sqrt_c_y) {
            *p = (1.0 - self.cs) * *p + a * y;
        }
        let ps_norm = self.ps.iter().map(|v| v * v).sum::<f64>().sqrt();
        let g = self.generation as f64;
        let h_sigma = ps_norm / (1.0 - (1.0 - self.cs).powf(2.0 * g)).sqrt()
            < (1.4 + 2.0 / (nf + 1.0)) * self.chi_n;
        let hs = if h_sigma { 1.0 } else { 0.0 };
        let a = hs * (self.cc * (2.0 - self.cc) * self.mueff).sqrt();
        for (p, y) in self.pc.iter_mut().zip(&yw) {
            *p = (1.0 - self.cc) * *p + a * y;
        }
        // C ← (1 − c1 − cμ) C + c1 (p_c p_cᵀ + δ(h_σ) C) + cμ Σ w_i y_i y_iᵀ,
        // δ(h_σ) = (1 − h_σ) c_c (2 − c_c).
        let delta = (1.0 - hs) * self.cc * (2.0 - self.cc);
        for i in 0..n {
            for j in 0..=i {
                let rank_mu: f64 = (0..mu).map(|k| self.weights[k] * ys[k][i] * ys[k][j]).sum();
                let v = (1.0 - self.c1 - self.cmu) * self.c[i * n + j]
                    + self.c1 * (self.pc[i] * self.pc[j] + delta * self.c[i * n + j])
                    + self.cmu * rank_mu;
                self.c[i * n + j] = v;
                self.c[j * n + i] = v;
            }
        }
        // σ ← σ exp((c_σ / d_σ)(‖p_σ‖ / E‖N(0, I)‖ − 1)).
        self.sigma *= ((self.cs / self.damps) * (ps_norm / self.chi_n - 1.0)).exp();
        // Eigendecomposition every generation (n is small here; the tutorial allows it lazily).
        let (vals, vecs) = symmetric_eigen(&self.c, n);
        self.b = vecs;
        self.d = vals.iter().map(|v| v.max(1e-300).sqrt()).collect();
        Generation {
            generation: self.generation,
            evaluations: self.evaluations,
            best: gen_best,
            best_ever: self.best.1,
            sigma: self.sigma,
        }
    }

    /// σ times the largest standard deviation of the distribution.
    pub fn spread(&self) -> f64 {
        let n = self.n;
        let max_c = (0..n).map(|i| self.c[i * n + i]).fold(0.0f64, f64::max);
        self.sigma * max_c.sqrt()
    }

    /// Minimises `f` until `stop`, evaluating each generation's points in parallel (rayon) and
    /// calling `progress` after each generation.
    pub fn minimise<F, P>(&mut self, f: F, stop: &Stop, mut progress: P) -> Outcome
    where
        F: Fn(&[f64]) -> f64 + Sync,
        P: FnMut(&Generation),
    {
        let reason = loop {
            let xs = self.ask();
            let fs: Vec<f64> = xs.par_iter().map(|x| f(x)).collect();
            let g = self.tell(&xs, &fs);
            progress(&g);
            if self.best.1 <= stop.target {
                break StopReason::Target;
            }
            if self.evaluations >= stop.max_evaluations {
                break StopReason::Evaluations;
            }
            if self.spread() < stop.tol_x {
                break StopReason::TolX;
            }
        };
        Outcome {
            x: self.best.0.clone(),
            f: self.best.1,
            evaluations: self.evaluations,
            generations: self.generation,
            reason,
        }
    }
}

/// Eigenvalues and eigenvectors (columns of the row-major result) of a symmetric n × n matrix,
/// by nalgebra's symmetric eigensolver (Householder tridiagonalisation and implicit QR).
pub fn symmetric_eigen(m: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let eigen = nalgebra::DMatrix::from_row_slice(n, n, m).symmetric_eigen();
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            v[i * n + k] = eigen.eigenvectors[(i, k)];
        }
    }
    (eigen.eigenvalues.iter().copied().collect(), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The crate generator gives the numbers of the hand-written xoshiro256** it replaced (first
    /// outputs computed from the reference algorithm), so old seeds and presets still reproduce.
    #[test]
    fn generator_matches_reference_xoshiro256starstar() {
        for (seed, want) in [
            (
                0u64,
                [
                    0x99ec5f36cb75f2b4u64,
                    0xbf6e1f784956452a,
                    0x1a5f849d4933e6e0,
                ],
            ),
            (
                2007,
                [0xcf986d412efeaaae, 0x1053cbde1253c995, 0x28e6275d36d7dbc2],
            ),
        ] {
            let mut r = Rng::new(seed);
            assert_eq!(
                [r.next_u64(), r.next_u64(), r.next_u64()],
                want,
                "seed {seed}"
            );
        }
    }

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[0] * w[0] - w[1]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    fn rastrigin(x: &[f64]) -> f64 {
        10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (2.0 * std::f64::consts::PI * v).cos())
                .sum::<f64>()
    }

    fn run(
        f: fn(&[f64]) -> f64,
        x0: &[f64],
        sigma: f64,
        lambda: Option<usize>,
        seed: u64,
    ) -> Outcome {
        let stop = Stop {
            target: 1e-8,
            max_evaluations: 200_000,
            tol_x: 1e-14,
        };
        CmaEs::new(x0, sigma, lambda, seed).minimise(f, &stop, |_| {})
    }

    #[test]
    fn default_parameters_match_the_tutorial() {
        // Tutorial Table 1 for n = 10: λ = 10, μ = 5, μ_eff ≈ 3.17.
        let es = CmaEs::new(&[0.0; 10], 1.0, None, 1);
        assert_eq!((es.lambda, es.weights.len()), (10, 5));
        assert!((es.mueff - 3.1672).abs() < 1e-3, "{}", es.mueff);
        assert!((es.weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn symmetric_eigen_reconstructs() {
        let m = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 1.0];
        let (d, v) = symmetric_eigen(&m, 3);
        for i in 0..3 {
            for j in 0..3 {
                let r: f64 = (0..3).map(|k| v[i * 3 + k] * d[k] * v[j * 3 + k]).sum();
                assert!((r - m[i * 3 + j]).abs() < 1e-12);
            }
        }
    }

    // The bound both checks use is `purecmaes.m`'s own budget, stopeval = 1e3 n² (tutorial,
    // Appendix C), i.e. 100,000 in 10-D; the runs need far less (see docs/bench/physics.md).
    #[test]
    fn sphere_10d_reaches_1e_8() {
        for seed in 1..=3 {
            let out = run(sphere, &[1.0; 10], 0.5, None, seed);
            assert_eq!(out.reason, StopReason::Target, "seed {seed}: {out:?}");
            eprintln!(
                "sphere 10-D seed {seed}: f {:.2e} after {} evaluations",
                out.f, out.evaluations
            );
            assert!(
                out.evaluations <= 2_000,
                "seed {seed}: {} evaluations",
                out.evaluations
            );
        }
    }

    #[test]
    fn rosenbrock_10d_reaches_1e_8() {
        let mut solved = 0;
        for seed in 1..=3 {
            let out = run(rosenbrock, &[0.0; 10], 0.5, None, seed);
            if out.reason == StopReason::Target {
                solved += 1;
                eprintln!(
                    "rosenbrock 10-D seed {seed}: f {:.2e} after {} evaluations",
                    out.f, out.evaluations
                );
                assert!(
                    out.evaluations <= 10_000,
                    "seed {seed}: {} evaluations",
                    out.evaluations
                );
                assert!(out.x.iter().all(|v| (v - 1.0).abs() < 1e-3), "{:?}", out.x);
            }
        }
        // The tutorial notes Rosenbrock's local minimum near (−1, 1, …) catches a small share of
        // runs; all three seeds here reach the global one.
        assert_eq!(solved, 3);
    }

    #[test]
    fn rastrigin_10d_needs_a_large_population() {
        // Hansen & Kern 2004: on 10-D Rastrigin the default λ = 10 nearly always ends in a local
        // minimum, λ of a few hundred finds the global one.
        let small = run(rastrigin, &[3.0; 10], 2.0, None, 7);
        assert!(small.f > 0.5, "default λ should stall: {small:?}");
        let big = run(rastrigin, &[3.0; 10], 2.0, Some(200), 7);
        assert_eq!(big.reason, StopReason::Target, "{big:?}");
        eprintln!(
            "rastrigin 10-D: λ 10 stalls at f {:.2} after {} evaluations; λ 200 reaches {:.2e} after {}",
            small.f, small.evaluations, big.f, big.evaluations
        );
    }

    #[test]
    fn same_seed_same_run_at_any_thread_count() {
        let go = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| run(rosenbrock, &[0.0; 10], 0.5, None, 11))
        };
        let (a, b) = (go(1), go(2));
        assert_eq!(a.evaluations, b.evaluations);
        assert_eq!(a.f.to_bits(), b.f.to_bits());
        assert!(a
            .x
            .iter()
            .zip(&b.x)
            .all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}
