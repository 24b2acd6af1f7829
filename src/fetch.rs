//! Files over HTTP in the browser (wasm32 only): the web app fetches the networks from the site's
//! `models/` folder instead of carrying 49 MB of them inside the wasm. Files come through
//! `web/js/fetch_cached.js`: downloaded in a worker (the page's own thread is busy drawing), the big
//! ones kept in the page's Cache Storage, so that a second visit reads them from disk.

use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::JsFuture;

#[wasm_bindgen(module = "/web/js/fetch_cached.js")]
extern "C" {
    #[wasm_bindgen(js_name = fetchCached)]
    fn fetch_cached(url: &str, version: &str) -> js_sys::Promise;
}

fn js(e: JsValue) -> String {
    e.as_string()
        .or_else(|| e.dyn_ref::<js_sys::Error>().map(|e| String::from(e.message())))
        .unwrap_or_else(|| format!("{e:?}"))
}

/// The body of `url` (relative to the page), downloaded now; the HTTP status or the browser's reason
/// otherwise.
pub async fn bytes(url: &str) -> Result<Vec<u8>, String> {
    Ok(cached_bytes(url, "").await?.0)
}

/// The body of `url` and whether it came from the cache: the copy stored under this `version` (the
/// file's hash, from its card) when there is one, else downloaded and stored in place of the copies
/// of other versions; an empty `version` is never stored.
pub async fn cached_bytes(url: &str, version: &str) -> Result<(Vec<u8>, bool), String> {
    let got = JsFuture::from(fetch_cached(url, version)).await.map_err(js)?;
    let field = |name: &str| js_sys::Reflect::get(&got, &JsValue::from_str(name)).map_err(js);
    let buf = field("buf")?;
    let cached = field("cached")?.as_bool().unwrap_or(false);
    Ok((js_sys::Uint8Array::new(&buf).to_vec(), cached))
}
