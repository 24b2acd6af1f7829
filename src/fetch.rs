//! Files over HTTP in the browser (wasm32 only): the web app fetches the networks from the site's
//! `models/` folder on first use instead of carrying 49 MB of them inside the wasm.

use std::future::Future;

use wasm_bindgen::JsCast as _;
use wasm_bindgen_futures::JsFuture;

/// The body of `url` (relative to the page); the HTTP status or the browser's reason otherwise. The
/// request starts at the call, not at the first poll, so several can be in flight at once.
pub fn bytes(url: &str) -> impl Future<Output = Result<Vec<u8>, String>> + use<> {
    let request =
        web_sys::window().ok_or_else(|| "no window".to_string()).map(|w| JsFuture::from(w.fetch_with_str(url)));
    async move {
        let js = |e: wasm_bindgen::JsValue| e.as_string().unwrap_or_else(|| format!("{e:?}"));
        let response: web_sys::Response = request?.await.map_err(js)?.dyn_into().map_err(js)?;
        if !response.ok() {
            return Err(format!("HTTP {} {}", response.status(), response.status_text()));
        }
        let buffer = JsFuture::from(response.array_buffer().map_err(js)?).await.map_err(js)?;
        Ok(js_sys::Uint8Array::new(&buffer).to_vec())
    }
}
