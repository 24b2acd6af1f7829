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

/// Lets the browser run its event loop (draw a frame, take input) before the future goes on, once
/// [`SLICE_MS`] of work have passed since the thread was last given back: the pipeline's own awaits
/// resolve at once on the CPU twins, so a job would otherwise hold the page until it ends, and a
/// yield at every stage costs a frame each (0.3-0.5 s on a software-composited page). Natively the
/// worker has its own thread and this returns at once.
pub async fn yield_now() {
    #[cfg(target_arch = "wasm32")]
    {
        thread_local! {
            static LAST: std::cell::Cell<Option<web_time::Instant>> = const { std::cell::Cell::new(None) };
        }
        if LAST.get().is_some_and(|t| t.elapsed().as_millis() < SLICE_MS) {
            return;
        }
        let promise = js_sys::Promise::new(&mut |resolve, _| {
            if let Some(w) = web_sys::window() {
                let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, 0);
            }
        });
        let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
        LAST.set(Some(web_time::Instant::now()));
    }
}

/// Milliseconds of work between two yields of [`yield_now`]: the web's long-task threshold.
#[cfg(target_arch = "wasm32")]
const SLICE_MS: u128 = 50;
