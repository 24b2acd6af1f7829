//! Files the web app hands to the user (wasm32 only): an exported take saved through the browser's
//! download (`web/js/download.js`).

use wasm_bindgen::prelude::*;

#[wasm_bindgen(module = "/web/js/download.js")]
extern "C" {
    #[wasm_bindgen(js_name = download)]
    fn js_download(name: &str, bytes: &[u8], mime: &str);
}

/// Offers `bytes` to the user as the file `name` of type `mime`.
pub fn save(name: &str, bytes: &[u8], mime: &str) {
    js_download(name, bytes, mime);
}
