//! The parallel map of the statistics, on rayon's pool. A map inside another map's job
//! shares the pool (work stealing); results never depend on which thread ran an item, so
//! every statistic has the same bits on one core or many.

/// Builds rayon's global pool, once, with threads that take the main thread's floating-point
/// environment ([`crate::same_float_environment`]); a no-op if the pool exists already
/// (built by this, or by a first rayon call elsewhere).
pub fn pool() {
    static POOL: std::sync::Once = std::sync::Once::new();
    POOL.call_once(|| {
        let _ = rayon::ThreadPoolBuilder::new()
            .start_handler(|_| crate::same_float_environment())
            .build_global();
    });
}

/// Threads of the pool (`available_parallelism()` unless `RAYON_NUM_THREADS` says).
pub(crate) fn threads() -> usize {
    pool();
    rayon::current_num_threads()
}

/// Starts the pool's threads now (else they start on the first [`map`]).
pub(crate) fn start() {
    let _ = threads();
}

/// Applies `f` to every item on the pool, keeping order.
pub fn map<T: Sync, R: Send, F: Fn(&T) -> R + Sync>(items: &[T], f: F) -> Vec<R> {
    use rayon::prelude::*;
    pool();
    items.par_iter().map(&f).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn map_keeps_order_nests_and_survives_a_panic() {
        let items: Vec<u64> = (0..1000).collect();
        let sq = super::map(&items, |&i| i * i);
        assert_eq!(sq, items.iter().map(|i| i * i).collect::<Vec<_>>());
        let nested = super::map(&items[..10], |&i| super::map(&items[..5], |&j| i + j));
        assert_eq!(nested[3], vec![3, 4, 5, 6, 7]);
        // a panicking item reaches the caller, and the pool still works afterwards
        let r = std::panic::catch_unwind(|| super::map(&items, |&i| assert!(i != 500)));
        assert!(r.is_err());
        assert_eq!(super::map(&items[..3], |&i| i + 1), vec![1, 2, 3]);
    }
}
