use rigkit::perf::SkinningWorkload;
use rigkit::skin::Method;
fn main() {
    let width: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut w = SkinningWorkload::new(65_536, width, 64).unwrap();
    for m in [Method::Linear, Method::DualQuat, Method::Rigid] {
        let mut best = std::time::Duration::MAX;
        for _ in 0..200 { let t = std::time::Instant::now(); pool.install(|| w.run(m)).unwrap(); best = best.min(t.elapsed()); }
        println!("width {width} {m}: min {:?} = {:.1} M/s", best, 65536.0 / best.as_secs_f64() / 1e6);
    }
}
