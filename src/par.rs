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

/// Lets the browser run its event loop (draw a frame, take input) before the future goes on: the
/// pipeline's own awaits resolve at once on the CPU twins, so a job would otherwise hold the page
/// until it ends. Natively the worker has its own thread and this returns at once.
pub async fn yield_now() {
    #[cfg(target_arch = "wasm32")]
    {
        let promise = js_sys::Promise::new(&mut |resolve, _| {
            if let Some(w) = web_sys::window() {
                let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, 0);
            }
        });
        let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
    }
}
