//! A team of threads for the short parallel loops of a large force solve.
//!
//! A FIRE step at 10⁵ bubbles runs about 80 loops over the candidate pairs, each a few tens of
//! microseconds to a millisecond long, with serial work between them. Handing such a loop to
//! rayon costs about 35 µs on the 2-core machine of BENCHMARKS.md ("Threads"), mostly waking a
//! worker that went to sleep during the serial work: as much as the loop itself saves at 10⁴
//! bubbles. The team instead keeps its threads spinning for [`SPIN`] after each loop (then
//! they sleep until the next) and splits every loop into one contiguous block per thread, so
//! each thread also finds its block in its own cache from the loop before.
//!
//! The team has as many threads as the rayon pool the caller runs in
//! (`rayon::current_num_threads()`, which is what `--threads` sets), one of them the caller.
//! Loops are split by index only: which thread runs which block never changes a result (the
//! callers combine partial results in index order), so the bits do not depend on the thread
//! count. A loop that starts while another caller's loop holds the team, or from inside a team
//! loop, runs on the caller's thread alone, with the same results. A team, once started, lives
//! as long as the process; its threads sleep whenever no loop has come for [`SPIN`].

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicUsize, Ordering::SeqCst};
use std::sync::{Condvar, Mutex, OnceLock, TryLockError};
use std::time::{Duration, Instant};

/// How long a team thread waits for the next loop before it sleeps.
const SPIN: Duration = Duration::from_millis(2);
/// Spins between two offers of the core to other threads (`yield_now`) while waiting.
const YIELD_EVERY: u32 = 64;

/// A loop body: called once on every thread of the team with the thread's index.
type Job<'a> = dyn Fn(usize) + Sync + 'a;

struct Team {
    threads: usize,
    /// Held by the caller for the whole of a loop.
    busy: Mutex<()>,
    /// Counts the loops started; a thread runs a loop when it sees the count change.
    generation: AtomicUsize,
    /// The current loop: a `*const &Job` pointing into the caller's stack frame, valid until
    /// every thread has finished it.
    job: AtomicPtr<()>,
    /// Threads other than the caller still running the current loop.
    remaining: AtomicUsize,
    panicked: AtomicBool,
    sleepers: AtomicUsize,
    sleep: Mutex<()>,
    wake: Condvar,
}

impl Team {
    fn start(threads: usize) -> &'static Team {
        let team: &'static Team = Box::leak(Box::new(Team {
            threads,
            busy: Mutex::new(()),
            generation: AtomicUsize::new(0),
            job: AtomicPtr::new(std::ptr::null_mut()),
            remaining: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            sleepers: AtomicUsize::new(0),
            sleep: Mutex::new(()),
            wake: Condvar::new(),
        }));
        for index in 1..threads {
            std::thread::Builder::new()
                .name(format!("mwfoam-team-{index}"))
                .spawn(move || team.serve(index))
                .expect("a team thread");
        }
        team
    }

    /// A team thread: run every loop once, spin between loops for [`SPIN`], then sleep.
    fn serve(&self, index: usize) {
        let mut seen = 0;
        loop {
            let mut since = Instant::now();
            let mut spins = 0u32;
            while self.generation.load(SeqCst) == seen {
                spins = spins.wrapping_add(1);
                if !spins.is_multiple_of(YIELD_EVERY) {
                    std::hint::spin_loop();
                    continue;
                }
                // Give the core away if anything else wants it.
                std::thread::yield_now();
                if since.elapsed() > SPIN {
                    let mut guard = self.sleep.lock().unwrap_or_else(|e| e.into_inner());
                    self.sleepers.fetch_add(1, SeqCst);
                    while self.generation.load(SeqCst) == seen {
                        guard = self.wake.wait(guard).unwrap_or_else(|e| e.into_inner());
                    }
                    self.sleepers.fetch_sub(1, SeqCst);
                    since = Instant::now();
                }
            }
            seen = self.generation.load(SeqCst);
            // SAFETY: `run` stored a pointer to a live `&Job` before advancing the generation
            // and keeps it alive until `remaining` reaches 0, which this thread's decrement
            // below is needed for.
            let job: &Job = unsafe { *(self.job.load(SeqCst) as *const &Job<'static>) };
            if catch_unwind(AssertUnwindSafe(|| job(index))).is_err() {
                self.panicked.store(true, SeqCst);
            }
            self.remaining.fetch_sub(1, SeqCst);
        }
    }

    /// `job(t)` on every thread t of the team, the caller's being t = 0; returns when all
    /// have finished. Runs every `job(t)` on the caller when the team is busy.
    fn run(&self, job: &Job<'_>) {
        // A poisoned lock only says an earlier loop panicked; the team itself is sound.
        let _busy = match self.busy.try_lock() {
            Ok(guard) => guard,
            Err(TryLockError::Poisoned(poisoned)) => poisoned.into_inner(),
            Err(TryLockError::WouldBlock) => {
                (0..self.threads).for_each(job);
                return;
            }
        };
        // SAFETY: the reference is only used until every thread has finished this loop,
        // which this function waits for before it returns.
        let job: &'static Job<'static> =
            unsafe { std::mem::transmute::<&Job<'_>, &'static Job<'static>>(job) };
        let slot: &&Job<'static> = &job;
        self.job
            .store(slot as *const &Job<'static> as *mut (), SeqCst);
        self.remaining.store(self.threads - 1, SeqCst);
        self.generation.fetch_add(1, SeqCst);
        if self.sleepers.load(SeqCst) > 0 {
            let _guard = self.sleep.lock().unwrap_or_else(|e| e.into_inner());
            self.wake.notify_all();
        }
        let mine = catch_unwind(AssertUnwindSafe(|| job(0)));
        let mut spins = 0u32;
        while self.remaining.load(SeqCst) > 0 {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(YIELD_EVERY) {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        if let Err(payload) = mine {
            resume_unwind(payload);
        }
        if self.panicked.swap(false, SeqCst) {
            panic!("a loop panicked on a team thread");
        }
    }
}

/// The team for the caller's thread count, or `None` on one thread.
fn current() -> Option<&'static Team> {
    static TEAMS: OnceLock<Mutex<Vec<&'static Team>>> = OnceLock::new();
    let threads = rayon::current_num_threads();
    if threads < 2 {
        return None;
    }
    let mut teams = TEAMS
        .get_or_init(|| Mutex::new(Vec::new()))
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(team) = teams.iter().find(|t| t.threads == threads) {
        return Some(*team);
    }
    let team = Team::start(threads);
    teams.push(team);
    Some(team)
}

/// A pointer that may cross threads: each thread touches only its own disjoint part.
struct Shared<T>(*mut T);
impl<T> Clone for Shared<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Shared<T> {}
impl<T> Shared<T> {
    /// Element `k` (a method, so that closures capture the whole `Shared`, which is `Sync`).
    fn at(self, k: usize) -> *mut T {
        self.0.wrapping_add(k)
    }
}
// SAFETY: used only to hand disjoint sub-slices of one `&mut [T]` to different threads.
unsafe impl<T: Send> Send for Shared<T> {}
unsafe impl<T: Send> Sync for Shared<T> {}

/// `f(k)` for k in 0..n, the range split into one contiguous block per team thread.
pub(crate) fn for_range(n: usize, f: impl Fn(usize) + Sync) {
    for_range_blocks(n, |block| block.for_each(&f));
}

/// `f(k, &mut data[k])` for every element, in one contiguous block per team thread.
pub(crate) fn for_each_mut<T: Send>(data: &mut [T], f: impl Fn(usize, &mut T) + Sync) {
    let base = Shared(data.as_mut_ptr());
    let n = data.len();
    for_range_blocks(n, |range| {
        // SAFETY: the blocks of `for_range_blocks` are disjoint and inside 0..n.
        let block = unsafe { std::slice::from_raw_parts_mut(base.at(range.start), range.len()) };
        for (k, x) in range.zip(block) {
            f(k, x);
        }
    });
}

/// `f(block)` on one contiguous block of 0..n per team thread.
fn for_range_blocks(n: usize, f: impl Fn(std::ops::Range<usize>) + Sync) {
    match current() {
        None => f(0..n),
        Some(team) => {
            let t = team.threads;
            team.run(&|index| f(index * n / t..(index + 1) * n / t));
        }
    }
}

/// `[f(0, chunk 0), f(1, chunk 1), …]` over the consecutive chunks of `chunk` elements of
/// `data` (the last may be shorter), in chunk order.
pub(crate) fn map_chunks_mut<T: Send, R: Send>(
    data: &mut [T],
    chunk: usize,
    f: impl Fn(usize, &mut [T]) -> R + Sync,
) -> Vec<R> {
    let n = data.len();
    let chunks = n.div_ceil(chunk);
    let mut out: Vec<Option<R>> = (0..chunks).map(|_| None).collect();
    let base = Shared(data.as_mut_ptr());
    let slots = Shared(out.as_mut_ptr());
    for_range(chunks, |k| {
        let start = k * chunk;
        let len = chunk.min(n - start);
        // SAFETY: chunk k and slot k belong to task k alone.
        unsafe {
            let part = std::slice::from_raw_parts_mut(base.at(start), len);
            *slots.at(k) = Some(f(k, part));
        }
    });
    out.into_iter()
        .map(|r| r.expect("every chunk ran"))
        .collect()
}

/// `[f(0), f(1), …, f(n − 1)]`, in order.
pub(crate) fn collect<R: Send>(n: usize, f: impl Fn(usize) -> R + Sync) -> Vec<R> {
    let mut out = Vec::new();
    fill(&mut out, n, f);
    out
}

/// Make `v` hold `[f(0), …, f(n − 1)]`, keeping its allocation.
pub(crate) fn fill<R: Send>(v: &mut Vec<R>, n: usize, f: impl Fn(usize) -> R + Sync) {
    v.clear();
    v.reserve(n);
    for_each_mut(&mut v.spare_capacity_mut()[..n], |k, slot| {
        slot.write(f(k));
    });
    // SAFETY: every one of the first n elements was written just above.
    unsafe { v.set_len(n) };
}

/// `f(k, &mut a[k], &mut b[k])` for every k, in one contiguous block per team thread.
pub(crate) fn for_each_mut_pair<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut A, &mut B) + Sync,
) {
    assert_eq!(a.len(), b.len());
    let (pa, pb) = (Shared(a.as_mut_ptr()), Shared(b.as_mut_ptr()));
    for_range_blocks(a.len(), |range| {
        // SAFETY: the blocks of `for_range_blocks` are disjoint and inside 0..len.
        let (ba, bb) = unsafe {
            (
                std::slice::from_raw_parts_mut(pa.at(range.start), range.len()),
                std::slice::from_raw_parts_mut(pb.at(range.start), range.len()),
            )
        };
        for ((k, x), y) in range.zip(ba).zip(bb) {
            f(k, x, y);
        }
    });
}

/// `of` of every element of `parts[0]`, then of `parts[1]`, …: the parts concatenated.
pub(crate) fn concat_map<T: Sync, U: Send>(
    parts: &[Vec<T>],
    of: impl Fn(&T) -> U + Sync,
) -> Vec<U> {
    let mut starts = Vec::with_capacity(parts.len() + 1);
    starts.push(0);
    for p in parts {
        starts.push(starts.last().copied().unwrap_or(0) + p.len());
    }
    let total = starts[parts.len()];
    let mut out: Vec<U> = Vec::with_capacity(total);
    let base = Shared(out.spare_capacity_mut().as_mut_ptr());
    for_range(parts.len(), |k| {
        for (o, x) in parts[k].iter().enumerate() {
            // SAFETY: part k writes only [starts[k], starts[k + 1]), inside the capacity.
            unsafe { (*base.at(starts[k] + o)).write(of(x)) };
        }
    });
    // SAFETY: the parts wrote all of 0..total.
    unsafe { out.set_len(total) };
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(f)
    }

    #[test]
    fn every_element_is_visited_once_on_any_thread_count() {
        for threads in [1, 2, 3] {
            for n in [0, 1, 2, 7, 1000] {
                let mut v = vec![0usize; n];
                on_threads(threads, || for_each_mut(&mut v, |k, x| *x += k + 1));
                assert_eq!(v, (1..=n).collect::<Vec<_>>(), "{threads} threads, n = {n}");
            }
        }
    }

    #[test]
    fn chunk_results_come_in_chunk_order() {
        let data: Vec<u64> = (0..10_007).collect();
        for threads in [1, 2, 3] {
            let mut d = data.clone();
            let sums = on_threads(threads, || {
                map_chunks_mut(&mut d, 1000, |k, c| (k, c.iter().sum::<u64>()))
            });
            let expected: Vec<(usize, u64)> = data
                .chunks(1000)
                .enumerate()
                .map(|(k, c)| (k, c.iter().sum()))
                .collect();
            assert_eq!(sums, expected);
            assert_eq!(
                on_threads(threads, || collect(5, |k| 10 * k)),
                [0, 10, 20, 30, 40]
            );
            let parts = vec![vec![1, 2], vec![], vec![3, 4, 5]];
            assert_eq!(
                on_threads(threads, || concat_map(&parts, |x| 2 * x)),
                [2, 4, 6, 8, 10]
            );
            let (mut a, mut b) = (vec![0; 9], vec![0; 9]);
            on_threads(threads, || {
                for_each_mut_pair(&mut a, &mut b, |k, x, y| (*x, *y) = (k, 2 * k))
            });
            assert_eq!((a[8], b[8]), (8, 16));
        }
    }

    #[test]
    fn a_loop_inside_a_loop_runs_on_its_caller() {
        let total = AtomicUsize::new(0);
        on_threads(2, || {
            for_range(4, |_| {
                for_range(3, |_| {
                    total.fetch_add(1, SeqCst);
                })
            })
        });
        assert_eq!(total.load(SeqCst), 12);
    }

    #[test]
    fn a_panic_on_a_team_thread_reaches_the_caller() {
        let result = std::panic::catch_unwind(|| {
            on_threads(2, || {
                for_range(2, |k| {
                    if k == 1 {
                        panic!("task 1");
                    }
                })
            })
        });
        assert!(result.is_err());
        // The team still works afterwards.
        let mut v = vec![0; 10];
        on_threads(2, || for_each_mut(&mut v, |k, x| *x = k));
        assert_eq!(v, (0..10).collect::<Vec<_>>());
    }

    /// The cost of one loop over 230 000 values (the candidates of a 10⁵-bubble
    /// foam) on this thread, on rayon and on the team, with a serial gap after each loop
    /// (the time for which the other threads have nothing to do), and that all three leave the
    /// same values. BENCHMARKS.md, "Threads":
    /// `cargo test --release --lib team::tests::loop_cost -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn loop_cost() {
        use rayon::prelude::*;
        let start = vec![1.0f64; 230_000];
        let (mut one, mut pool, mut team) = (start.clone(), start.clone(), start);
        let step = |x: &mut f64| *x = *x * 1.000_000_1 + 1e-9;
        on_threads(2, || {
            for gap in [0u64, 20, 100] {
                let time = |name: &str, run: &mut dyn FnMut()| {
                    let reps = 5000;
                    let t = Instant::now();
                    for _ in 0..reps {
                        run();
                        let g = Instant::now();
                        while g.elapsed() < Duration::from_micros(gap) {
                            std::hint::spin_loop();
                        }
                    }
                    let per = t.elapsed().as_secs_f64() / reps as f64 * 1e6 - gap as f64;
                    println!("gap {gap:3} µs, {name}: {per:.1} µs per loop");
                };
                time("one thread", &mut || one.iter_mut().for_each(step));
                time("rayon     ", &mut || {
                    pool.par_iter_mut().with_min_len(8192).for_each(step)
                });
                time("team      ", &mut || {
                    for_each_mut(&mut team, |_, x| step(x))
                });
            }
        });
        // The three did the same work: every element stepped as often, to the same bits.
        assert!(one == pool && one == team);
    }
}
