//! Image rows on every core, for the references' renderers.

use std::sync::atomic::{AtomicU32, Ordering};

/// `row(j)` for every j in 0..`height`, in order, computed on `threads` threads (0: one per
/// available core): each worker takes the next row not yet taken, and `progress(rows_done)`
/// is called after every finished row, from the thread that finished it. Each row is the same
/// call whichever thread runs it, so the result does not depend on the thread count.
pub fn parallel_rows<T: Send>(
    height: u32,
    threads: usize,
    row: impl Fn(u32) -> T + Sync,
    progress: &(dyn Fn(u32) + Sync),
) -> Vec<T> {
    let threads = match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
    .clamp(1, (height as usize).max(1));
    let next_row = AtomicU32::new(0);
    let done = AtomicU32::new(0);
    let work = || {
        let mut rows: Vec<(u32, T)> = Vec::new();
        loop {
            let j = next_row.fetch_add(1, Ordering::Relaxed);
            if j >= height {
                return rows;
            }
            rows.push((j, row(j)));
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
        }
    };
    let mut rows: Vec<(u32, T)> = std::thread::scope(|s| {
        let workers: Vec<_> = (1..threads).map(|_| s.spawn(work)).collect();
        let mut rows = work();
        for w in workers {
            rows.extend(w.join().expect("a reference worker thread panicked"));
        }
        rows
    });
    rows.sort_by_key(|(j, _)| *j);
    rows.into_iter().map(|(_, r)| r).collect()
}
