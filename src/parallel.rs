//! One parallel map over indices, for the dataset, the evaluation, ensemble training and the
//! sweep.
//!
//! At most `threads` workers take indices in increasing order from a shared counter, each
//! with its own state (a solver, a simulator, a buffer) made by `init` on first use, and
//! send their results to the calling thread, which hands them on in index order. So the
//! outputs do not depend on the number of threads, and a consumer that writes as results
//! arrive (the dataset's partial file) always holds a prefix. Between items every worker
//! checks the `stop` flag; what was finished before it is kept.
//!
//! Plain `std::thread::scope` rather than rayon: rayon's `par_iter().map_with()` gives
//! neither a stop flag nor in-order delivery while running, and would be a new dependency
//! for what fits on one page.

use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// `work(state, i)` for every `i` in `items`, on at most `threads` workers (0 counts as 1),
/// each with one state made by `init` in the worker. The results are handed to `sink` on
/// the calling thread in index order, each as soon as it and every result before it are in.
///
/// Workers take no new item once `stop` is raised or `sink` has failed; the results after
/// the first missing index are then dropped. Returns how many results `sink` took (the
/// prefix `items.start..items.start + n`), or `sink`'s first error.
pub fn for_each_ordered<S, T: Send, E>(
    items: Range<usize>,
    threads: usize,
    stop: &AtomicBool,
    init: impl Fn() -> S + Sync,
    work: impl Fn(&mut S, usize) -> T + Sync,
    sink: impl FnMut(usize, T) -> Result<(), E>,
) -> Result<usize, E> {
    run(items, threads, stop, init, work, |_| {}, sink)
}

/// `work(state, i)` for `i` in `0..n` on at most `threads` workers (0 counts as 1), one state
/// from `init` per worker; the results in index order. `progress` is called on the calling
/// thread with the number of items finished so far (in any order) after each one.
///
/// All `n` results, unless `stop` was raised: then the results before the first item that
/// did not run (fewer than `n`).
pub fn map_with<S, T: Send>(
    n: usize,
    threads: usize,
    stop: &AtomicBool,
    init: impl Fn() -> S + Sync,
    work: impl Fn(&mut S, usize) -> T + Sync,
    progress: impl FnMut(usize),
) -> Vec<T> {
    let mut results = Vec::with_capacity(n);
    let sunk = run(0..n, threads, stop, init, work, progress, |_, value| {
        results.push(value);
        Ok::<(), std::convert::Infallible>(())
    });
    let Ok(_) = sunk;
    results
}

/// [`map_with`] (no per-worker state) run on a thread of its own, so that the items can
/// report progress while they work: `work(i, report)` may call `report(p)` any number of
/// times, and each `(i, p)` reaches `on_report` on the calling thread as it comes. For a
/// caller whose progress display is not `Send` (a bar, the workbench's sink) over long items
/// (an ensemble's members, a sweep's configurations). The results in index order.
pub fn map_reporting<T: Send, P: Send>(
    n: usize,
    threads: usize,
    stop: &AtomicBool,
    work: impl Fn(usize, &mut dyn FnMut(P)) -> T + Sync + Send,
    mut on_report: impl FnMut(usize, P),
) -> Vec<T> {
    let (sender, receiver) = mpsc::channel::<(usize, P)>();
    std::thread::scope(|scope| {
        let worker = scope.spawn(move || {
            map_with(
                n,
                threads,
                stop,
                || (),
                |_, i| {
                    let mut report = |p: P| {
                        let _ = sender.send((i, p));
                    };
                    work(i, &mut report)
                },
                |_| {},
            )
        });
        // Ends when the worker is done and has dropped the sender.
        for (i, p) in receiver {
            on_report(i, p);
        }
        worker
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}

/// Raises the flag when dropped: the workers stop after their current item also when the
/// calling thread unwinds out of the collecting loop (a panicking sink), instead of working
/// through every remaining item before the scope can end.
struct RaiseOnDrop<'a>(&'a AtomicBool);

impl Drop for RaiseOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

fn run<S, T: Send, E>(
    items: Range<usize>,
    threads: usize,
    stop: &AtomicBool,
    init: impl Fn() -> S + Sync,
    work: impl Fn(&mut S, usize) -> T + Sync,
    mut received: impl FnMut(usize),
    mut sink: impl FnMut(usize, T) -> Result<(), E>,
) -> Result<usize, E> {
    let workers = threads.max(1).min(items.len());
    let next = AtomicUsize::new(items.start);
    let done = AtomicBool::new(false);
    let (sender, receiver) = mpsc::channel::<(usize, T)>();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            let sender = sender.clone();
            let (next, done, init, work) = (&next, &done, &init, &work);
            let end = items.end;
            scope.spawn(move || {
                // Made on the first item: a worker that finds nothing left costs nothing.
                let mut state = None;
                loop {
                    if stop.load(Ordering::Relaxed) || done.load(Ordering::Relaxed) {
                        return;
                    }
                    let index = next.fetch_add(1, Ordering::Relaxed);
                    if index >= end {
                        return;
                    }
                    let value = work(state.get_or_insert_with(init), index);
                    if sender.send((index, value)).is_err() {
                        return;
                    }
                }
            });
        }
        // The loop below ends when the last worker has dropped its sender.
        drop(sender);
        let _stop_workers = RaiseOnDrop(&done);
        let mut pending = BTreeMap::new();
        let mut expected = items.start;
        let mut count = 0;
        for (index, value) in receiver {
            count += 1;
            received(count);
            pending.insert(index, value);
            while let Some(value) = pending.remove(&expected) {
                sink(expected, value)?;
                expected += 1;
            }
        }
        Ok(expected - items.start)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;
    use std::time::Duration;

    /// A deterministic, uneven amount of work per index, so that items finish out of order.
    fn busy(i: usize) -> u64 {
        let mut x = i as u64 + 1;
        for _ in 0..(i % 7) * 2000 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
        }
        x
    }

    #[test]
    fn results_come_in_index_order_and_do_not_depend_on_the_threads() {
        let never = AtomicBool::new(false);
        let one = map_with(200, 1, &never, || (), |_, i| (i, busy(i)), |_| {});
        assert_eq!(one.len(), 200);
        assert!(one.iter().enumerate().all(|(k, &(i, _))| k == i));
        for threads in [2, 4, 300] {
            let many = map_with(200, threads, &never, || (), |_, i| (i, busy(i)), |_| {});
            assert_eq!(many, one, "{threads} threads");
        }
        assert!(map_with(0, 4, &never, || (), |_, i| i, |_| {}).is_empty());
        // 0 threads is one.
        assert_eq!(map_with(3, 0, &never, || (), |_, i| i, |_| {}), [0, 1, 2]);
    }

    #[test]
    fn the_sink_sees_every_index_once_in_order_from_the_range_start() {
        let never = AtomicBool::new(false);
        for threads in [1, 4] {
            let mut seen = Vec::new();
            let n = for_each_ordered(
                10..60,
                threads,
                &never,
                || (),
                |_, i| busy(i),
                |i, v| {
                    seen.push((i, v));
                    Ok::<(), ()>(())
                },
            );
            assert_eq!(n, Ok(50));
            let want: Vec<(usize, u64)> = (10..60).map(|i| (i, busy(i))).collect();
            assert_eq!(seen, want, "{threads} threads");
        }
    }

    #[test]
    fn at_most_threads_workers_run_each_with_one_state() {
        let never = AtomicBool::new(false);
        let running = AtomicUsize::new(0);
        let most = AtomicUsize::new(0);
        let states = AtomicUsize::new(0);
        let out = map_with(
            40,
            3,
            &never,
            || states.fetch_add(1, Ordering::SeqCst),
            |state, i| {
                let now = running.fetch_add(1, Ordering::SeqCst) + 1;
                most.fetch_max(now, Ordering::SeqCst);
                std::thread::sleep(Duration::from_millis(2));
                running.fetch_sub(1, Ordering::SeqCst);
                (*state, i)
            },
            |_| {},
        );
        assert_eq!(out.len(), 40);
        assert!(most.load(Ordering::SeqCst) <= 3, "{most:?} at once");
        assert!(states.load(Ordering::SeqCst) <= 3);
        // The per-worker state is the worker's own: at most 3 distinct ones were used.
        let mut used: Vec<usize> = out.iter().map(|&(s, _)| s).collect();
        used.sort_unstable();
        used.dedup();
        assert!(used.len() <= 3);
    }

    #[test]
    fn the_stop_flag_is_honoured_between_items_and_the_prefix_kept() {
        // One worker: the item that raises the flag is the last one.
        let stop = AtomicBool::new(false);
        let raise_at = |i: usize| {
            if i == 10 {
                stop.store(true, Ordering::SeqCst);
            }
            std::thread::sleep(Duration::from_micros(200));
            i
        };
        let out = map_with(1000, 1, &stop, || (), |_, i| raise_at(i), |_| {});
        assert_eq!(out, (0..=10).collect::<Vec<_>>());
        // Several: each finishes the item it holds; the results are still a prefix.
        stop.store(false, Ordering::SeqCst);
        let started = AtomicUsize::new(0);
        let out = map_with(
            1000,
            4,
            &stop,
            || (),
            |_, i| {
                started.fetch_add(1, Ordering::SeqCst);
                raise_at(i)
            },
            |_| {},
        );
        assert!(started.load(Ordering::SeqCst) < 1000, "{started:?} started");
        assert!(out.len() >= 10 && out.len() < 1000, "{} results", out.len());
        assert!(out.iter().enumerate().all(|(k, &i)| k == i));
        // Raised before the start: nothing runs, no state is made.
        let states = AtomicUsize::new(0);
        let none = map_with(
            5,
            2,
            &stop,
            || states.fetch_add(1, Ordering::SeqCst),
            |_, i| i,
            |_| {},
        );
        assert!(none.is_empty());
        assert_eq!(states.load(Ordering::SeqCst), 0);
    }

    #[test]
    fn a_failing_sink_stops_the_workers_and_returns_its_error() {
        let never = AtomicBool::new(false);
        let started = AtomicUsize::new(0);
        let mut sunk = Vec::new();
        let r = for_each_ordered(
            0..10_000,
            2,
            &never,
            || (),
            |_, i| {
                started.fetch_add(1, Ordering::SeqCst);
                std::thread::sleep(Duration::from_micros(200));
                i
            },
            |i, _| {
                if i == 5 {
                    return Err(format!("item {i}"));
                }
                sunk.push(i);
                Ok(())
            },
        );
        assert_eq!(r, Err("item 5".to_string()));
        assert_eq!(sunk, [0, 1, 2, 3, 4]);
        assert!(started.load(Ordering::SeqCst) < 10_000);
    }

    #[test]
    fn progress_counts_finished_items() {
        let never = AtomicBool::new(false);
        let seen = Mutex::new(Vec::new());
        let out = map_with(
            25,
            4,
            &never,
            || (),
            |_, i| busy(i),
            |done| seen.lock().unwrap().push(done),
        );
        assert_eq!(out.len(), 25);
        assert_eq!(seen.into_inner().unwrap(), (1..=25).collect::<Vec<_>>());
    }
}
