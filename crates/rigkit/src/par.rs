//! Parallel regions on the current rayon pool whose workers stay awake for a short while after
//! each region, so that the next region finds them running instead of asleep.
//!
//! Why: between two parallel calls an idle rayon worker yields 33 times (a few µs) and then
//! sleeps on a condition variable. Waking it again takes from ~1 µs on a bare-metal core to more
//! than 500 µs on a VM whose idle vCPUs halt (a Firecracker guest with `guest_halt_poll_ns = 0`,
//! `docs/bench/skinning.md`), which is longer than a whole 65,536-vertex skinning call. OpenMP
//! runtimes keep their threads spinning for a while after a parallel region for the same reason
//! (`KMP_BLOCKTIME`, `GOMP_SPINCOUNT`: ~200 ms by default); here the wait is much shorter and
//! gives way at once on a busy machine.
//!
//! How: when a region ends, every worker of the pool gets a *linger* job (a rayon broadcast, so
//! it runs on that worker and is never stolen). A lingering worker looks for rayon work
//! (`rayon::yield_now`, so jobs injected from outside the pool are still taken) and otherwise
//! yields its core to the OS scheduler, until one of these happens:
//! - a region starts or ends anywhere ([`warm`] counts them: the *epoch*), so lingers never
//!   stack up and a stale one is a no-op; the new region's tasks are then taken from the deques;
//! - it ran a rayon job (rayon's own loop takes over);
//! - [`linger()`] (default [`LINGER`]) has passed since it started lingering;
//! - one `sched_yield` took longer than [`CONTENDED`]: another thread wanted this core, so the
//!   machine is busy and waiting would only take CPU time from that thread (issue 6's rule: no
//!   busy-wait slowdown when oversubscribed).
//!
//! Cost: each region ending costs at most `threads × LINGER` of CPU time that the machine had
//! no other use for (a caller skinning once per 16 ms frame on 2 threads: ≤ 1 ms of otherwise
//! idle CPU per frame, ~3 % of a core each), one small allocation (the broadcast job) and a wake-up
//! of workers that were asleep. Results never depend on it: it only changes who runs when.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How long a worker stays awake after a region by default, waiting for the next one.
/// Back-to-back calls (a mesh after a mesh, the passes of a crowd step) are microseconds apart;
/// a caller that waits longer than this pays the wake-up as before.
pub const LINGER: Duration = Duration::from_micros(500);

/// The linger in nanoseconds ([`set_linger`]).
static LINGER_NS: AtomicU64 = AtomicU64::new(LINGER.as_nanos() as u64);

/// Sets how long workers linger after a region, for the whole process (default [`LINGER`]);
/// zero turns lingering off (e.g. on battery, or when every call is a frame apart).
pub fn set_linger(linger: Duration) {
    LINGER_NS.store(linger.as_nanos().min(u64::MAX as u128) as u64, Ordering::Relaxed);
}

/// The current linger ([`set_linger`]).
pub fn linger() -> Duration {
    Duration::from_nanos(LINGER_NS.load(Ordering::Relaxed))
}

/// A `sched_yield` that returns later than this means another thread ran on the core: stop
/// lingering. An idle core returns from it in 0.2–2 µs.
pub const CONTENDED: Duration = Duration::from_micros(50);

/// Regions started or ended so far (two per region): a linger lasts while it is unchanged.
static EPOCH: AtomicU64 = AtomicU64::new(0);

/// Runs `f`, which may use the current rayon pool's threads in any way (`join`, `par_iter`,
/// scopes), then leaves each worker of that pool lingering for up to [`linger`].
///
/// The start is announced before `f` pushes any work, so lingering workers leave their wait and
/// find the work in the deques. A sequence of parallel passes (a simulation step) wraps each pass
/// in `warm`, from inside one `install`: the workers then stay awake through the sequential
/// code between passes.
pub fn warm<R>(f: impl FnOnce() -> R) -> R {
    EPOCH.fetch_add(1, Ordering::SeqCst);
    let r = f();
    let epoch = EPOCH.fetch_add(1, Ordering::SeqCst) + 1;
    let linger = linger();
    if !linger.is_zero() {
        rayon::spawn_broadcast(move |_| wait(epoch, linger));
    }
    r
}

/// Calls `work` on the calling thread and, at the same time, on `helpers` tasks of the current
/// rayon pool, and returns when all calls have returned (inside [`warm`] when `helpers > 0`).
///
/// `work` takes items from a shared source until none is left, so whoever is running does the
/// work: a caller outside the pool (Python, a game loop) starts at once instead of handing the job
/// over and sleeping, and a helper that starts late (or never, on a busy core) only takes less.
pub fn region(helpers: usize, work: impl Fn() + Sync) {
    if helpers == 0 {
        return work();
    }
    warm(|| {
        rayon::in_place_scope(|s| {
            for _ in 0..helpers {
                s.spawn(|_| work());
            }
            work();
        })
    })
}

/// The linger job: see the module documentation.
fn wait(epoch: u64, linger: Duration) {
    let start = Instant::now();
    let mut before = start;
    while EPOCH.load(Ordering::SeqCst) == epoch {
        match rayon::yield_now() {
            Some(rayon::Yield::Idle) => std::thread::yield_now(),
            // Ran a job, or not on a worker (cannot happen for a broadcast): back to rayon.
            _ => return,
        }
        let now = Instant::now();
        if now - start > linger || now - before > CONTENDED {
            return;
        }
        before = now;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    /// Every item is taken exactly once, on 1 to 4 threads, inside and outside a pool, and with
    /// back-to-back regions (lingering workers take the next region's tasks).
    #[test]
    fn every_item_is_done_once() {
        for threads in 1..=4 {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            for round in 0..50 {
                let next = AtomicUsize::new(0);
                let done: Vec<AtomicUsize> = (0..100).map(|_| AtomicUsize::new(0)).collect();
                let work = || loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(d) = done.get(i) else { break };
                    d.fetch_add(1, Ordering::Relaxed);
                };
                if round % 2 == 0 {
                    pool.install(|| region(threads - 1, work));
                } else {
                    region(threads - 1, work);
                }
                assert!(done.iter().all(|d| d.load(Ordering::Relaxed) == 1), "{threads} threads, round {round}");
            }
        }
    }

    /// A linger gives way: a job injected from outside the pool while its workers linger runs
    /// at once, not when the linger ends (which would make the median install ~LINGER).
    #[test]
    fn lingering_workers_take_injected_jobs() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let mut times: Vec<Duration> = (0..21)
            .map(|_| {
                pool.install(|| region(1, || {}));
                let t = Instant::now();
                pool.install(|| ());
                t.elapsed()
            })
            .collect();
        times.sort();
        assert!(times[10] < LINGER / 4, "median install {:?} while the pool lingered", times[10]);
    }
}
