//! Data parallelism that degrades to a plain loop where threads are unavailable (wasm32).

/// `f(i)` for `i in 0..n`, in order; rayon natively, serial on the web.
pub fn map_range<R: Send>(n: usize, f: impl Fn(usize) -> R + Sync + Send) -> Vec<R> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        use rayon::prelude::*;
        (0..n).into_par_iter().map(f).collect()
    }
    #[cfg(target_arch = "wasm32")]
    {
        (0..n).map(f).collect()
    }
}

/// `f(item)` for every item, in order; rayon natively, serial on the web.
pub fn map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
    map_range(items.len(), |i| f(&items[i]))
}
