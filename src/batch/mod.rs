//! Batch runs: `verify` over many scenarios and `sweep` over many seeds, on a pool of worker
//! threads (`--jobs N`), split across machines (`--shard I/N`) and put back together
//! (`dentlab merge`); docs/batch.md.
//!
//! What a batch reports does not depend on how it ran: results are collected by index and
//! reported in order, and a sweep's sums are exact ([`exact`]), so the text and the JSON are
//! the same for any number of threads and shards apart from the timing figures (every one of
//! them under a `timing` key in the JSON). A stop flag (Ctrl+C: [`ctrl_c_flag`]) is checked
//! between ticks: the runs in progress stop at a tick boundary, and the report says it is
//! partial and how much was done.

pub mod exact;
pub mod merge;
pub mod sweep;
pub mod verify;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The most worker threads `--jobs` may ask for.
pub const MAX_JOBS: usize = 1024;

/// The exit status of a batch stopped by Ctrl+C (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

/// The version of the result files (`--json`) this build writes and reads.
pub const RESULT_VERSION: u32 = 1;

/// `--jobs`'s default: every core the process may use (`available_parallelism`), at most
/// [`MAX_JOBS`]; 1 where it cannot be told.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()).min(MAX_JOBS)
}

/// Reads `--jobs N`: a whole number in 1..=[`MAX_JOBS`].
///
/// # Errors
/// Not a number, or out of that range.
pub fn parse_jobs(text: &str) -> Result<usize, String> {
    let n: usize = text.trim().parse().map_err(|e| format!("{text:?}: {e}"))?;
    if !(1..=MAX_JOBS).contains(&n) {
        return Err(format!("{n} must be in 1..={MAX_JOBS}"));
    }
    Ok(n)
}

/// The threads a batch runs on: a rayon pool built once per command, or for one job the
/// calling thread alone.
pub struct Workers {
    pool: Option<rayon::ThreadPool>,
}

impl Workers {
    /// `jobs` threads at work (1..=[`MAX_JOBS`]): the calling thread and a pool of
    /// `jobs − 1`; for 1, no pool.
    ///
    /// # Errors
    /// `jobs` out of range, or the threads could not be started.
    pub fn new(jobs: usize) -> Result<Self, String> {
        if !(1..=MAX_JOBS).contains(&jobs) {
            return Err(format!("--jobs {jobs} must be in 1..={MAX_JOBS}"));
        }
        if jobs == 1 {
            return Ok(Self::serial());
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs - 1)
            .thread_name(|i| format!("dentlab-batch-{i}"))
            // The main thread's stack size: a simulation runs the same on either.
            .stack_size(8 << 20)
            .build()
            .map_err(|e| format!("cannot start {} worker threads: {e}", jobs - 1))?;
        Ok(Self { pool: Some(pool) })
    }

    /// The calling thread alone.
    pub fn serial() -> Self {
        Self { pool: None }
    }

    /// How many runs go at once.
    pub fn jobs(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads() + 1)
    }

    /// Runs `work(i)` for every `i` in `0..n`, handed out in index order to the threads as
    /// they come free (the calling thread is one of them), and calls `each(i, result)` in
    /// index order as soon as the results up to `i` are in: on whichever thread finished the
    /// last of them, one call at a time (at most about one result per thread waits).
    pub fn for_each_in_order<R: Send>(
        &self,
        n: usize,
        work: impl Fn(usize) -> R + Sync,
        mut each: impl FnMut(usize, R) + Send,
    ) {
        let Some(pool) = &self.pool else {
            for i in 0..n {
                each(i, work(i));
            }
            return;
        };
        /// The results waiting for the ones before them, and who reports them.
        struct InOrder<R, F> {
            waiting: std::collections::BTreeMap<usize, R>,
            due: usize,
            each: F,
        }
        let next = AtomicUsize::new(0);
        let order = std::sync::Mutex::new(InOrder {
            waiting: std::collections::BTreeMap::new(),
            due: 0,
            each: &mut each,
        });
        let worker = || {
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n {
                    break;
                }
                let r = work(i);
                let mut guard = order.lock().unwrap_or_else(|e| e.into_inner());
                let o = &mut *guard;
                o.waiting.insert(i, r);
                while let Some(r) = o.waiting.remove(&o.due) {
                    (o.each)(o.due, r);
                    o.due += 1;
                }
            }
        };
        pool.in_place_scope(|s| {
            for _ in 0..pool.current_num_threads() {
                s.spawn(|_| worker());
            }
            worker();
        });
    }
}

/// One part of a batch split across machines: the `index`-th (1-based) of `count`. Item `k`
/// (0-based, of the sorted scenario list or of the seed range) belongs to shard
/// `k mod count + 1`, as nextest's `count:` partitions do.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// 1..=`count`.
    pub index: u64,
    /// At least 1.
    pub count: u64,
}

impl Shard {
    /// The whole batch (`1/1`).
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Reads `I/N` (`--shard`): 1 ≤ I ≤ N.
    ///
    /// # Errors
    /// Not of that form, or I or N out of range.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("{text:?}: expected I/N, e.g. 2/5 (the 2nd of 5 shards)"))?;
        let i: u64 = i.trim().parse().map_err(|e| format!("{text:?}: shard index {i:?}: {e}"))?;
        let n: u64 = n.trim().parse().map_err(|e| format!("{text:?}: shard count {n:?}: {e}"))?;
        Self::new(i, n).map_err(|e| format!("{text:?}: {e}"))
    }

    /// The `index`-th of `count` shards.
    ///
    /// # Errors
    /// `count` is 0, or `index` is not in 1..=`count`.
    pub fn new(index: u64, count: u64) -> Result<Self, String> {
        if count == 0 {
            return Err("the shard count must be at least 1".into());
        }
        if !(1..=count).contains(&index) {
            return Err(format!("the shard index must be in 1..={count}, not {index}"));
        }
        Ok(Self { index, count })
    }

    /// Whether this is the whole batch.
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }

    /// Whether item `k` (0-based) is this shard's.
    pub fn holds(&self, k: u64) -> bool {
        k % self.count == self.index - 1
    }

    /// How many of the items `0..total` are this shard's.
    pub fn len_of(&self, total: u64) -> u64 {
        // Items index − 1, index − 1 + count, …: ⌈(total − (index − 1)) / count⌉.
        let first = self.index - 1;
        if total <= first { 0 } else { (total - first).div_ceil(self.count) }
    }

    /// This shard's items of `0..total`, in order.
    pub fn items(&self, total: u64) -> impl Iterator<Item = u64> + use<> {
        let step = usize::try_from(self.count).unwrap_or(usize::MAX);
        (self.index - 1..total).step_by(step)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The stop flag that Ctrl+C sets, for the batch commands: the handler is installed on the
/// first call. A second Ctrl+C ends the process at once (exit [`EXIT_INTERRUPTED`]). Where no
/// handler can be installed the flag is never set, and Ctrl+C ends the process as usual.
pub fn ctrl_c_flag() -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        let installed = ctrlc::set_handler(|| {
            if STOP.swap(true, Ordering::SeqCst) {
                std::process::exit(i32::from(EXIT_INTERRUPTED));
            }
            eprintln!(
                "\nstopping: the runs in progress end at their next tick; Ctrl+C again to quit now"
            );
        });
        if let Err(e) = installed {
            eprintln!("warning: Ctrl+C will not give a partial report: {e}");
        }
    });
    &STOP
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_take_every_nth_item_from_their_index() {
        // 7 items in 3 shards: 1/3 gets 0, 3, 6; 2/3 gets 1, 4; 3/3 gets 2, 5.
        let s = |i| Shard::new(i, 3).unwrap();
        assert_eq!(s(1).items(7).collect::<Vec<_>>(), [0, 3, 6]);
        assert_eq!(s(2).items(7).collect::<Vec<_>>(), [1, 4]);
        assert_eq!(s(3).items(7).collect::<Vec<_>>(), [2, 5]);
        assert_eq!([s(1).len_of(7), s(2).len_of(7), s(3).len_of(7)], [3, 2, 2]);
        assert!(s(2).holds(4) && !s(2).holds(5));
        // More shards than items: the last ones are empty.
        assert_eq!(s(3).len_of(2), 0);
        assert_eq!(s(3).items(2).count(), 0);
        assert_eq!(Shard::WHOLE.items(4).collect::<Vec<_>>(), [0, 1, 2, 3]);
    }

    #[test]
    fn shard_text_is_checked() {
        assert_eq!(Shard::parse("2/5"), Ok(Shard { index: 2, count: 5 }));
        assert_eq!(Shard::parse("1/1"), Ok(Shard::WHOLE));
        assert!(Shard::parse("0/3").unwrap_err().contains("must be in 1..=3, not 0"));
        assert!(Shard::parse("4/3").unwrap_err().contains("must be in 1..=3, not 4"));
        assert!(Shard::parse("1/0").unwrap_err().contains("at least 1"));
        assert!(Shard::parse("2").unwrap_err().contains("expected I/N"));
        assert!(Shard::parse("a/3").unwrap_err().contains("shard index"));
        assert!(Shard::parse("1/-3").unwrap_err().contains("shard count"));
    }

    #[test]
    fn jobs_are_checked() {
        assert_eq!(parse_jobs("8"), Ok(8));
        assert_eq!(parse_jobs("1024"), Ok(1024));
        assert!(parse_jobs("0").unwrap_err().contains("1..=1024"));
        assert!(parse_jobs("1025").unwrap_err().contains("1..=1024"));
        assert!(parse_jobs("x").is_err());
        assert!((1..=MAX_JOBS).contains(&default_jobs()));
    }

    #[test]
    fn results_come_back_in_index_order_whatever_the_threads() {
        for jobs in [1, 2, 8] {
            let w = Workers::new(jobs).unwrap();
            assert_eq!(w.jobs(), jobs);
            let mut got = Vec::new();
            // Later items finish first: the order is the index's all the same.
            w.for_each_in_order(
                20,
                |i| {
                    std::thread::sleep(std::time::Duration::from_micros((20 - i as u64) * 50));
                    i * 10
                },
                |i, r| got.push((i, r)),
            );
            let want: Vec<(usize, usize)> = (0..20).map(|i| (i, i * 10)).collect();
            assert_eq!(got, want, "jobs {jobs}");
        }
        assert!(Workers::new(0).is_err());
        assert!(Workers::new(1025).is_err());
    }

    #[test]
    fn every_thread_of_the_pool_works_at_once() {
        // 2 × jobs items of 50 ms each (sleeping: no core needed): all `jobs` threads are in
        // `work` together at some point.
        for jobs in [2, 8] {
            let w = Workers::new(jobs).unwrap();
            let (now, most) = (AtomicUsize::new(0), AtomicUsize::new(0));
            w.for_each_in_order(
                2 * jobs,
                |_| {
                    let n = now.fetch_add(1, Ordering::SeqCst) + 1;
                    most.fetch_max(n, Ordering::SeqCst);
                    std::thread::sleep(std::time::Duration::from_millis(50));
                    now.fetch_sub(1, Ordering::SeqCst);
                },
                |_, ()| {},
            );
            assert_eq!(most.load(Ordering::SeqCst), jobs);
        }
    }
}
