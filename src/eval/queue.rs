//! The one work queue of the library: items handed out one at a time to scoped threads
//! ([`drain`]), over slices ([`par_each`], [`par_zip`]: the lockstep batch's phases, the
//! targets of a video) and over job indices (`eval`'s CPU runs,
//! [`run_parallel`](crate::eval::runner::run_parallel)).

/// `f` on every item over `threads` scoped threads, the caller's among them (1 thread, or
/// 1 item: on the caller's thread alone).
///
/// The items are handed out one at a time from a shared queue, not in fixed runs: with the
/// decoder thread beside them on as many cores, one thread of a fixed split shared its core
/// and the others waited for it at the end of every frame (64 targets at 1280×720,
/// `track --targets --jobs 2`: 1,917 target updates/s split in runs, against 1,664 on one
/// thread). Which thread runs an item does not change what `f` computes. A panic in `f`
/// reaches the caller once the scope ends; the other threads finish the queue first.
pub fn par_each<T: Send>(items: &mut [T], threads: usize, f: impl Fn(&mut T) + Sync) {
    if threads <= 1 || items.len() <= 1 {
        items.iter_mut().for_each(f);
        return;
    }
    let n = threads.min(items.len());
    drain(items.iter_mut(), n, f);
}

/// [`par_each`] over two slices of the same length, pair by pair.
pub fn par_zip<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    threads: usize,
    f: impl Fn(&mut A, &mut B) + Sync,
) {
    debug_assert_eq!(a.len(), b.len());
    if threads <= 1 || a.len() <= 1 {
        a.iter_mut().zip(b.iter_mut()).for_each(|(x, y)| f(x, y));
        return;
    }
    let n = threads.min(a.len());
    drain(a.iter_mut().zip(b.iter_mut()), n, |(x, y)| f(x, y));
}

/// `f` on every item of `queue`, taken one at a time by `threads` threads (`threads − 1`
/// spawned, the caller's the last), each item exactly once.
pub fn drain<I: Iterator + Send>(queue: I, threads: usize, f: impl Fn(I::Item) + Sync) {
    let queue = std::sync::Mutex::new(queue);
    let work = || {
        loop {
            // the lock is held only to take the next item, not while `f` runs
            let next = queue.lock().unwrap_or_else(|e| e.into_inner()).next();
            match next {
                Some(item) => f(item),
                None => break,
            }
        }
    };
    std::thread::scope(|sc| {
        for _ in 1..threads {
            sc.spawn(work);
        }
        work();
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pool_visits_every_item_once_whatever_the_threads() {
        for threads in [1, 2, 3, 8] {
            let mut v: Vec<u32> = (0..7).collect();
            par_each(&mut v, threads, |x| *x *= 10);
            assert_eq!(v, (0..7).map(|x| x * 10).collect::<Vec<_>>(), "{threads}");
            let mut w = vec![0usize; 7];
            par_zip(&mut v, &mut w, threads, |x, y| *y = *x as usize + 1);
            assert_eq!(w, (0..7).map(|x| x * 10 + 1).collect::<Vec<_>>());
        }
    }
}
