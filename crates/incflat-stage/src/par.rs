//! Independent jobs on several threads, with results that do not depend on
//! the thread count: the only place in the workspace that spawns threads
//! (`tests/tests/tidy.rs` checks).
//!
//! [`map`] runs `f` on every item and returns the results in item order.
//! Each result is computed by one call of `f` on one item, whichever thread
//! runs it, so as long as `f` is a pure function of its item (no shared
//! accumulator, no global state) the output is byte-identical for 1, 2 or
//! any number of threads. Use it for coarse jobs (a picture, a file), not
//! inside a numerical kernel, where splitting a sum would change its
//! round-off.
//!
//! The thread count is [`threads`]: `INCFLAT_THREADS` when set (1 runs
//! everything on the calling thread), else the machine's available
//! parallelism, at most [`MAX_DEFAULT_THREADS`].

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The default thread count's ceiling (jobs are few and coarse).
pub const MAX_DEFAULT_THREADS: usize = 8;

/// Threads [`map`] uses: `INCFLAT_THREADS` (a positive integer) when set and
/// valid, else `std::thread::available_parallelism()` capped at
/// [`MAX_DEFAULT_THREADS`].
pub fn threads() -> usize {
    if let Some(t) = std::env::var("INCFLAT_THREADS")
        .ok()
        .and_then(|s| s.trim().parse::<usize>().ok())
        .filter(|&t| t > 0)
    {
        return t;
    }
    std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(MAX_DEFAULT_THREADS)
}

/// `items.iter().map(f).collect()`, on up to [`threads`] threads (the calling
/// one included); results in item order. A panic in `f` propagates.
pub fn map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    map_with(threads(), items, f)
}

/// [`map`] on at most `threads` threads (tests compare thread counts).
pub fn map_with<T: Sync, R: Send>(threads: usize, items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let workers = threads.min(items.len());
    if workers <= 1 {
        return items.iter().map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, R)>> = Mutex::new(Vec::with_capacity(items.len()));
    let work = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        let Some(item) = items.get(i) else { break };
        let r = f(item);
        done.lock().unwrap_or_else(|e| e.into_inner()).push((i, r));
    };
    std::thread::scope(|s| {
        for _ in 1..workers {
            s.spawn(work);
        }
        work();
    });
    let mut done = done.into_inner().unwrap_or_else(|e| e.into_inner());
    done.sort_unstable_by_key(|&(i, _)| i);
    done.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Results come back in item order whatever the thread count, and every
    /// item is run exactly once.
    #[test]
    fn order_and_count_do_not_depend_on_threads() {
        let items: Vec<u64> = (0..1000).collect();
        let calls = AtomicUsize::new(0);
        let f = |&x: &u64| {
            calls.fetch_add(1, Ordering::Relaxed);
            x.wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(17)
        };
        let one = map_with(1, &items, f);
        for t in [2, 3, 8, 2000] {
            assert_eq!(map_with(t, &items, f), one, "{t} threads");
        }
        assert_eq!(calls.load(Ordering::Relaxed), 5 * items.len());
        assert_eq!(map_with(4, &[] as &[u64], f), Vec::<u64>::new());
    }
}
