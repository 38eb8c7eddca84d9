//! Threading shared by the crate: the calling thread always works, helpers join it.
//!
//! Two shapes of work share this module:
//! - [`claim_each`]: one job cut into blocks (skinning), claimed in turn by the calling thread
//!   and up to `threads - 1` tasks spawned on the current rayon pool. A caller outside the pool
//!   (Python, a game loop) starts at once instead of handing the job over and sleeping.
//! - [`Team`]: the calling thread and a pool's threads held together for a whole
//!   [`Sim::run`](crate::crowd::Sim::run), sharing every pass of every step.
//!
//! A crowd step is a handful of short passes over the agents (a jam step ~50: preferred
//! velocities, ORCA, integration, two per contact sweep). Handed to rayon one by one, each pass
//! found the second worker asleep (the wake-up cost is in docs/bench/crowd.md). Here a helper
//! waits for the next pass spinning for a bounded [`SPIN`] (yielding, so that an oversubscribed
//! machine gets the core back) and then parks. The leader (the caller) starts each pass at once
//! and waits only for chunks already taken, never for a helper that has not arrived.
//!
//! Each member owns a contiguous share of a pass's chunks of [`CHUNK`] agents and claims them
//! in order, so that the same agents stay in the same core's cache from pass to pass; when its
//! share is done it takes the others' remaining chunks. Each agent's result depends only on
//! the previous pass's data, never on who computed it, so the output is bit-identical for any
//! number of threads.

use std::hint::spin_loop;
use std::marker::PhantomData;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::SeqCst};
use std::sync::{Mutex, OnceLock};
use std::thread::{self, Thread};
use std::time::{Duration, Instant};

/// Calls `work` on every item of `items`, each item once, across the calling thread and up to
/// `threads - 1` tasks spawned on the current rayon pool (never more tasks than `count - 1`,
/// `count` being the number of items). Each member takes the next item until none is left, so a
/// busy core only delays the items it has already taken. Returns when every item is done.
pub(crate) fn claim_each<I>(threads: usize, count: usize, items: I, work: impl Fn(I::Item) + Sync)
where
    I: Iterator + Send,
    I::Item: Send,
{
    let next = Mutex::new(items);
    let member = || loop {
        // `work` cannot panic on checked input; if it did, the others still finish.
        let item = next.lock().unwrap_or_else(|e| e.into_inner()).next();
        match item {
            Some(item) => work(item),
            None => break,
        }
    };
    let helpers = threads.saturating_sub(1).min(count.saturating_sub(1));
    rayon::in_place_scope(|s| {
        for _ in 0..helpers {
            s.spawn(|_| member());
        }
        member();
    });
}

/// Agents per chunk: big enough that claiming one is negligible, small enough that the last
/// chunk of a pass is short.
pub(crate) const CHUNK: usize = 256;

/// How long a waiting member spins (yielding after the first µs) before it parks: longer than
/// the gaps between the passes of a run, far shorter than a time slice.
const SPIN: Duration = Duration::from_micros(100);

type Task<'a> = &'a (dyn Fn(usize, Range<usize>) + Sync);

#[derive(Clone, Copy)]
struct Pass {
    id: u32,
    task: Task<'static>,
    n: usize,
    chunks: usize,
}

struct Helper {
    thread: OnceLock<Thread>,
    parked: AtomicBool,
}

pub(crate) struct Team {
    members: usize,
    pass: Mutex<Option<Pass>>,
    /// Per share, `(pass id << 32) | next chunk`: a claim names its pass, so a helper that
    /// arrives late never takes a chunk of a pass that is over.
    claims: Vec<Padded<AtomicU64>>,
    /// Chunks of the current pass finished.
    done: AtomicUsize,
    stop: AtomicBool,
    /// The calling thread, with helpers only (a lone leader never parks, which keeps wasm,
    /// where threads and clocks are missing, off those paths).
    leader: Option<Thread>,
    leader_parked: AtomicBool,
    helpers: Vec<Helper>,
}

impl Team {
    /// Runs `body` with a team of the calling thread and `pool`'s threads (the calling thread
    /// alone without a pool). `body` runs on the calling thread.
    pub(crate) fn with<R>(pool: Option<&rayon::ThreadPool>, body: impl FnOnce(&Team) -> R) -> R {
        let helpers = pool.map_or(0, |p| p.current_num_threads());
        let team = Team {
            members: 1 + helpers,
            pass: Mutex::new(None),
            claims: (0..=helpers).map(|_| Padded(AtomicU64::new(0))).collect(),
            done: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            leader: pool.map(|_| thread::current()),
            leader_parked: AtomicBool::new(false),
            helpers: (0..helpers)
                .map(|_| Helper {
                    thread: OnceLock::new(),
                    parked: AtomicBool::new(false),
                })
                .collect(),
        };
        let Some(pool) = pool else {
            return body(&team);
        };
        /// Releases the helpers when the body ends, also by a panic.
        struct Release<'a>(&'a Team);
        impl Drop for Release<'_> {
            fn drop(&mut self) {
                self.0.stop.store(true, SeqCst);
                self.0.wake_helpers();
            }
        }
        pool.in_place_scope(|s| {
            let team = &team;
            for m in 1..team.members {
                s.spawn(move |_| team.serve(m));
            }
            let _release = Release(team);
            body(team)
        })
    }

    /// Threads in the team.
    pub(crate) fn members(&self) -> usize {
        self.members
    }

    /// `out[i] = f(member, i)` for every `i`, across the team (`member` as in [`Team::run`]).
    pub(crate) fn map<T: Send>(&self, out: &mut [T], f: impl Fn(usize, usize) -> T + Sync) {
        let n = out.len();
        let rows = Rows::new(out, 1);
        self.run(n, |m, r| {
            // SAFETY: the rows of the task's own chunk.
            for (i, o) in r.clone().zip(unsafe { rows.get(r) }) {
                *o = f(m, i);
            }
        });
    }

    /// Calls `task(member, agents)` for the chunks of `0..n` across the team and returns when
    /// all are done. `member` (below [`Team::members`]) runs one chunk at a time, so per-member
    /// buffers indexed by it are never shared.
    pub(crate) fn run(&self, n: usize, task: impl Fn(usize, Range<usize>) + Sync) {
        let chunks = n.div_ceil(CHUNK);
        if self.members == 1 || chunks <= 1 {
            for c in 0..chunks {
                task(0, c * CHUNK..((c + 1) * CHUNK).min(n));
            }
            return;
        }
        let task: Task<'_> = &task;
        // SAFETY: helpers call `task` only for a chunk they claimed from this pass, and this
        // function returns (or unwinds) only after every chunk of the pass is done.
        let task: Task<'static> = unsafe { std::mem::transmute(task) };
        let pass = {
            let mut slot = self.pass.lock().unwrap_or_else(|e| e.into_inner());
            let id = slot.map_or(1, |p| p.id.wrapping_add(1));
            let pass = Pass {
                id,
                task,
                n,
                chunks,
            };
            *slot = Some(pass);
            pass
        };
        self.done.store(0, SeqCst);
        for (m, claim) in self.claims.iter().enumerate() {
            claim.0.store(
                (pass.id as u64) << 32 | self.share(m, chunks).start as u64,
                SeqCst,
            );
        }
        self.wake_helpers();
        /// Waits for the chunks in flight, also when the leader's task panics: `task` must
        /// outlive the helpers' calls.
        struct Finish<'a>(&'a Team, usize);
        impl Drop for Finish<'_> {
            fn drop(&mut self) {
                let (team, chunks) = (self.0, self.1);
                team.wait(&team.leader_parked, || team.done.load(SeqCst) == chunks);
            }
        }
        let _finish = Finish(self, chunks);
        self.work(0, pass);
    }

    /// A helper's life: take chunks of each new pass until the team is released.
    fn serve(&self, member: usize) {
        let me = &self.helpers[member - 1];
        let _ = me.thread.set(thread::current());
        let mut seen = 0;
        loop {
            // The last share's claim is published last.
            let id = || (self.claims[self.members - 1].0.load(SeqCst) >> 32) as u32;
            let news = || self.stop.load(SeqCst) || id() != seen;
            self.wait(&me.parked, news);
            if self.stop.load(SeqCst) {
                return;
            }
            let pass = *self.pass.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(pass) = pass {
                seen = pass.id;
                self.work(member, pass);
            }
        }
    }

    /// Member `m`'s chunks of a pass of `chunks`.
    fn share(&self, m: usize, chunks: usize) -> Range<usize> {
        m * chunks / self.members..(m + 1) * chunks / self.members
    }

    /// Claims and runs chunks of `pass`, its own share first, until none is left.
    fn work(&self, member: usize, pass: Pass) {
        /// Counts the member's chunks done once it has finished (also if a task panics, so
        /// that the leader is not left waiting).
        struct Done<'a>(&'a Team, Pass, usize);
        impl Drop for Done<'_> {
            fn drop(&mut self) {
                let (team, chunks, mine) = (self.0, self.1.chunks, self.2);
                let last = mine > 0 && team.done.fetch_add(mine, SeqCst) + mine == chunks;
                if last && team.leader_parked.swap(false, SeqCst) {
                    if let Some(t) = &team.leader {
                        t.unpark();
                    }
                }
            }
        }
        let mut done = Done(self, pass, 0);
        for k in 0..self.members {
            let share = (member + k) % self.members;
            let (claim, end) = (&self.claims[share].0, self.share(share, pass.chunks).end);
            loop {
                let v = claim.load(SeqCst);
                let c = v as u32 as usize;
                if (v >> 32) as u32 != pass.id || c >= end {
                    break;
                }
                if claim
                    .compare_exchange_weak(v, v + 1, SeqCst, SeqCst)
                    .is_ok()
                {
                    done.2 += 1; // counted first: a panicking task's chunk is over too
                    (pass.task)(member, c * CHUNK..((c + 1) * CHUNK).min(pass.n));
                }
            }
        }
    }

    fn wake_helpers(&self) {
        for h in &self.helpers {
            if h.parked.swap(false, SeqCst) {
                if let Some(t) = h.thread.get() {
                    t.unpark();
                }
            }
        }
    }

    /// Returns once `ready()`: spins, then yields until [`SPIN`] has passed, then parks with
    /// `parked` set (whoever makes `ready()` true clears it and unparks).
    fn wait(&self, parked: &AtomicBool, ready: impl Fn() -> bool) {
        let start = Instant::now();
        let mut spins = 0;
        while !ready() {
            if spins < 64 {
                spins += 1;
                spin_loop();
            } else if start.elapsed() < SPIN {
                thread::yield_now();
            } else {
                parked.store(true, SeqCst);
                if !ready() {
                    thread::park();
                }
                parked.store(false, SeqCst);
            }
        }
    }
}

/// A member's own `T` on cache lines of its own: two members' buffers side by side would
/// bounce a line between the cores at every write (measured in docs/bench/crowd.md).
#[derive(Default)]
#[repr(align(128))]
pub(crate) struct Padded<T>(pub(crate) T);

/// A slice whose rows the team's members write, each the rows of the chunk it claimed.
pub(crate) struct Rows<'a, T> {
    ptr: *mut T,
    len: usize,
    width: usize,
    _slice: PhantomData<&'a mut [T]>,
}

// SAFETY: `Rows` hands out disjoint parts of a slice it borrows mutably (see `Rows::get`).
unsafe impl<T: Send> Sync for Rows<'_, T> {}

impl<'a, T> Rows<'a, T> {
    /// Rows of `width` items each.
    pub(crate) fn new(slice: &'a mut [T], width: usize) -> Self {
        Rows {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            width,
            _slice: PhantomData,
        }
    }

    /// Rows `r` (panics beyond the slice).
    ///
    /// # Safety
    /// Nothing else may access these rows while the result lives: true of the rows of the
    /// chunk a [`Team::run`] task was given, each chunk being given once.
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn get(&self, r: Range<usize>) -> &mut [T] {
        let (a, b) = (r.start * self.width, r.end * self.width);
        assert!(a <= b && b <= self.len, "rows out of range");
        // SAFETY: in bounds (checked), unaliased (the caller's promise).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(a), b - a) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU32;

    /// Every index of every pass is visited exactly once, with and without helpers, and a
    /// pass sees the writes of the pass before.
    #[test]
    fn each_chunk_once_and_passes_in_order() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        for pool in [None, Some(&pool)] {
            Team::with(pool, |team| {
                let n = 10 * CHUNK + 7;
                let mut a = vec![0u32; n];
                let visits: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
                for pass in 1..=50u32 {
                    let (rows, prev) = (Rows::new(&mut a, 1), pass - 1);
                    team.run(n, |m, r| {
                        assert!(m < team.members());
                        // SAFETY: the task's own chunk.
                        let part = unsafe { rows.get(r.clone()) };
                        for (x, i) in part.iter_mut().zip(r) {
                            assert_eq!(*x, prev);
                            *x = pass;
                            visits[i].fetch_add(1, SeqCst);
                        }
                    });
                }
                assert!(visits.iter().all(|v| v.load(SeqCst) == 50));
            });
        }
    }

    /// A panicking task reaches the caller, whichever member ran it, and nothing hangs.
    #[test]
    fn a_panic_propagates() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        for bad in [0, 9] {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                Team::with(Some(&pool), |team| {
                    team.run(10 * CHUNK, |_, r| assert_ne!(r.start, bad * CHUNK));
                })
            }));
            assert!(r.is_err());
        }
    }
}
