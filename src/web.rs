//! The browser entry point (wasm32 only).
//!
//! `web/index.html` loads the `wasm-bindgen --target web` output; its `init()` runs [`wasm_start`],
//! which installs the panic hook and the logger and starts the eframe app on the canvas
//! `scenewalk_canvas`. Query parameters of the page:
//! - `?backend=webgl` / `?backend=webgpu`: force one wgpu backend (default: WebGPU when the browser
//!   gives an adapter, else WebGL2: eframe's own detection);
//! - `?log=debug` (or `trace`, `warn`, ...): the log level (default `info`);
//! - `?program=sit@sofa_1;lie@bed_1&seed=K` (URL-encoded): the first character runs this program by
//!   itself once the scene is ready ([`crate::app::autorun`]);
//! - `?scene=URL`: open this glTF/GLB (relative to the page) at start, as if it were dropped;
//! - `?character=URL`: the first character wears this rigged humanoid (a `?program=` waits for it);
//! - `?base=network` (or `full`, `refined`, `synthesized`, `matching`): where the walking comes from
//!   (the Program panel's choice; default `full`);
//! - `?selftest=1`: index.html sets `window.__scenewalk_autostart = false`, the app is NOT started and
//!   the page calls [`scenewalk_selftest`] instead (GPU kernel parity checks on WebGPU, no canvas);
//! - `?matchbench=1`: likewise, the page calls [`scenewalk_matching_bench`] (the matching search's
//!   cost in wasm) and puts its JSON into `window.__scenewalk_matchbench`.
//!
//! What the page exposes for tests and humans (the contract of `web/tests/browser.test.mjs`):
//! - `window.__scenewalk_frames`: number of frames the app has drawn (set by [`report_frame`], which
//!   the frame-counting wrapper around the app calls every frame), and a log line
//!   `scenewalk: frame N` for the first frames;
//! - `window.__scenewalk_backend`: the wgpu adapter the app runs on, e.g. `"Gl / ANGLE ..."`;
//! - `window.__scenewalk_error`: set (with `#status`) when the app fails to start or panics;
//! - `window.__scenewalk_program`: the JSON report of a `?program=` take when it has ended (set by
//!   `crate::app::autorun`).

use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

/// The canvas the app draws into (see `web/index.html`).
pub const CANVAS_ID: &str = "scenewalk_canvas";
/// The status line of the page (loading / error text).
pub const STATUS_ID: &str = "status";

/// Runs once when the wasm module is initialised.
#[wasm_bindgen(start)]
pub fn wasm_start() {
    install_panic_hook();
    let level = match query_param("log").as_deref() {
        Some("trace") => log::LevelFilter::Trace,
        Some("debug") => log::LevelFilter::Debug,
        Some("warn") => log::LevelFilter::Warn,
        Some("error") => log::LevelFilter::Error,
        _ => log::LevelFilter::Info,
    };
    // Fails only when a logger is already installed: keep that one.
    let _ = eframe::WebLogger::init(level);

    let autostart = get_global("__scenewalk_autostart").is_none_or(|v| v.as_bool() != Some(false));
    if !autostart {
        log::info!("scenewalk: autostart disabled (selftest mode), not starting the app");
        return;
    }
    wasm_bindgen_futures::spawn_local(async {
        match start_app().await {
            Ok(()) => {
                log::info!("scenewalk: app started");
                set_status("", "running");
            }
            Err(err) => report_error(&format!("scenewalk failed to start: {err}")),
        }
    });
}

async fn start_app() -> Result<(), String> {
    let document = web_sys::window().and_then(|w| w.document()).ok_or("no window.document")?;
    let canvas = document
        .get_element_by_id(CANVAS_ID)
        .ok_or_else(|| format!("no element with id `{CANVAS_ID}` in the page"))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| format!("`#{CANVAS_ID}` is not a <canvas>"))?;

    let web_options = web_options();
    eframe::WebRunner::new()
        .start(
            canvas,
            web_options,
            Box::new(|cc| {
                if let Some(rs) = cc.wgpu_render_state.as_ref() {
                    let info = rs.adapter.get_info();
                    let desc = format!("{:?} / {} / {}", info.backend, info.name, info.driver);
                    log::info!("scenewalk: wgpu adapter {desc}");
                    set_global("__scenewalk_backend", &JsValue::from_str(&desc));
                }
                let mut app = crate::app::SceneWalkApp::new(cc);
                if let Some(program) = query_text("program") {
                    let seed = query_param("seed").and_then(|s| s.parse().ok()).unwrap_or(0);
                    log::info!("scenewalk: will run the program '{program}' (seed {seed})");
                    app.set_autorun(program, seed, query_param("scene").is_some());
                }
                if let Some(name) = query_param("base") {
                    match crate::synth::program::MotionBase::from_name(&name) {
                        Some(base) => app.set_base(base),
                        None => log::warn!("scenewalk: unknown ?base={name}: the default base runs"),
                    }
                }
                if let Some(url) = query_text("character") {
                    let deliver = app.open_character_later();
                    wasm_bindgen_futures::spawn_local(async move {
                        let name = url.rsplit('/').next().unwrap_or(&url).trim_end_matches(".glb").to_owned();
                        deliver(name, crate::fetch::bytes(&url).await);
                    });
                }
                if let Some(url) = query_text("scene") {
                    let ctx = cc.egui_ctx.clone();
                    wasm_bindgen_futures::spawn_local(async move {
                        let name = url.rsplit('/').next().unwrap_or(&url).to_owned();
                        let bytes = crate::fetch::bytes(&url).await;
                        crate::app::SceneWalkApp::open_bytes(name, bytes, None, &ctx);
                    });
                }
                Ok(Box::new(FrameReporter { inner: app, frames: 0 }))
            }),
        )
        .await
        .map_err(|e| js_to_string(&e))
}

/// eframe's wgpu renderer: WebGPU first, WebGL2 as the fallback (eframe's default detection asks the
/// browser for a WebGPU adapter and falls back to WebGL2 when there is none), unless `?backend=`
/// forces one.
fn web_options() -> eframe::WebOptions {
    let mut options = eframe::WebOptions::default();
    if let egui_wgpu::WgpuSetup::CreateNew(create_new) = &mut options.wgpu_options.wgpu_setup {
        let forced = match query_param("backend").as_deref() {
            Some("webgl" | "webgl2" | "gl") => Some(wgpu::Backends::GL),
            Some("webgpu") => Some(wgpu::Backends::BROWSER_WEBGPU),
            _ => None,
        };
        if let Some(backends) = forced {
            log::info!("scenewalk: backend forced to {backends:?}");
            create_new.instance_descriptor.backends = backends;
        } else {
            create_new.instance_descriptor.backends = wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL;
        }
    }
    options
}

/// Wraps the app to count frames for the browser test ([`report_frame`]); forwards every method.
struct FrameReporter<A> {
    inner: A,
    frames: u64,
}

impl<A: eframe::App> eframe::App for FrameReporter<A> {
    fn logic(&mut self, ctx: &egui::Context, frame: &mut eframe::Frame) {
        self.inner.logic(ctx, frame);
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.inner.ui(ui, frame);
        self.frames += 1;
        report_frame(self.frames);
    }

    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        self.inner.as_any_mut()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.inner.save(storage);
    }

    fn on_exit(&mut self) {
        self.inner.on_exit();
    }

    fn auto_save_interval(&self) -> std::time::Duration {
        self.inner.auto_save_interval()
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        self.inner.clear_color(visuals)
    }

    fn persist_egui_memory(&self) -> bool {
        self.inner.persist_egui_memory()
    }

    fn raw_input_hook(&mut self, ctx: &egui::Context, raw_input: &mut egui::RawInput) {
        self.inner.raw_input_hook(ctx, raw_input);
    }
}

/// Tells the page (and its tests) that `n` frames have been drawn: sets `window.__scenewalk_frames`
/// and logs `scenewalk: frame N` for the first few frames and every 600th.
pub fn report_frame(n: u64) {
    set_global("__scenewalk_frames", &JsValue::from_f64(n as f64));
    if n <= 3 || n.is_multiple_of(600) {
        log::info!("scenewalk: frame {n}");
    }
}

/// Runs the GPU kernel parity checks on WebGPU without a canvas and returns their JSON report.
///
/// The report is `crate::gpu::selftest::run()`'s: `{"backend": ..., "kernels": [{"name", "max_abs_err",
/// "tol", "pass"}...], "all_pass": bool}`; `web/tests/browser.test.mjs` requires every kernel to pass.
#[wasm_bindgen]
pub async fn scenewalk_selftest() -> String {
    log::info!("scenewalk: selftest starting");
    let report = crate::gpu::selftest::run().await;
    log::info!("scenewalk: selftest finished: {report}");
    report
}

/// The matching base's cost in wasm, the two figures `benches/matching.rs` measures natively (criterion
/// does not run in a browser): one search over every walking frame of `models/matching.bin`, and one
/// walked frame per character (whole walks of [`COST_ROUTE`] over the frames they make). JSON:
/// `{"search_ms", "searches", "walk_frame_us", "frames", "walks"}`, or `{"error"}`.
#[wasm_bindgen]
pub async fn scenewalk_matching_bench() -> String {
    match matching_bench().await {
        Ok(report) => report.to_string(),
        Err(error) => serde_json::json!({ "error": error }).to_string(),
    }
}

async fn matching_bench() -> Result<serde_json::Value, String> {
    use crate::body::{Pose, Skeleton};
    use crate::motion::matching::MatchingDb;
    use crate::synth::matching::{COST_ROUTE, Locomotion, Walker};
    use crate::synth::networks::MATCHING_FILE;
    use web_time::Instant;

    let bytes = crate::fetch::bytes(&format!("models/{MATCHING_FILE}")).await?;
    let skel = Skeleton::canonical();
    let db = MatchingDb::from_bytes(skel, &bytes, MATCHING_FILE).map_err(|e| e.to_string())?;
    let loco = Locomotion::new(&db, None);
    let start = Pose::rest(skel);
    let walker = || Walker::new(&db, skel, &loco, &start, &start, 0.0).ok_or("the database has no walking frames");
    let mut w = walker()?;
    let (t0, mut searches) = (Instant::now(), 0u32);
    while searches < 20 || t0.elapsed().as_secs_f64() < 2.0 {
        w.search_once(&COST_ROUTE);
        searches += 1;
    }
    let search_ms = t0.elapsed().as_secs_f64() * 1e3 / f64::from(searches);
    let (t1, mut walks, mut frames) = (Instant::now(), 0u32, 0usize);
    while walks < 3 || t1.elapsed().as_secs_f64() < 3.0 {
        frames += walker()?.walk(&COST_ROUTE, None).0.poses.len();
        walks += 1;
    }
    let walk_frame_us = t1.elapsed().as_secs_f64() * 1e6 / frames.max(1) as f64;
    Ok(serde_json::json!({
        "search_ms": search_ms,
        "searches": searches,
        "walk_frame_us": walk_frame_us,
        "frames": frames,
        "walks": walks,
    }))
}

fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        console_error_panic_hook::hook(info);
        report_error(&format!("scenewalk panicked: {info}"));
    }));
}

/// Puts an error into `#status` and `window.__scenewalk_error` (and the console).
fn report_error(message: &str) {
    log::error!("{message}");
    set_global("__scenewalk_error", &JsValue::from_str(message));
    set_status(message, "error");
}

/// Sets the text and state (`running` hides it, `error`) of the page's `#status` line.
fn set_status(text: &str, state: &str) {
    let Some(el) = web_sys::window().and_then(|w| w.document()).and_then(|d| d.get_element_by_id(STATUS_ID)) else {
        return;
    };
    // `textContent` through Reflect: web-sys' `Node` feature is not needed for one property.
    let _ = js_sys::Reflect::set(&el, &"textContent".into(), &JsValue::from_str(text));
    let _ = el.set_attribute("data-state", state);
}

fn set_global(name: &str, value: &JsValue) {
    let _ = js_sys::Reflect::set(&js_sys::global(), &JsValue::from_str(name), value);
}

fn get_global(name: &str) -> Option<JsValue> {
    js_sys::Reflect::get(&js_sys::global(), &JsValue::from_str(name)).ok().filter(|v| !v.is_undefined())
}

/// [`query_param`], percent- and `+`-decoded (a program or a URL).
fn query_text(name: &str) -> Option<String> {
    let raw = query_param(name)?;
    let decoded = js_sys::decode_uri_component(&raw.replace('+', " ")).ok().and_then(|v| v.as_string());
    Some(decoded.unwrap_or(raw))
}

/// The value of `name` in the page's query string (`?a=1&b=x`); no percent-decoding.
fn query_param(name: &str) -> Option<String> {
    let location = get_global("location")?;
    let search = js_sys::Reflect::get(&location, &"search".into()).ok()?.as_string()?;
    search.trim_start_matches('?').split('&').find_map(|pair| {
        let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
        (k == name).then(|| v.to_owned())
    })
}

fn js_to_string(value: &JsValue) -> String {
    if let Some(s) = value.as_string() {
        return s;
    }
    if let Some(err) = value.dyn_ref::<js_sys::Error>() {
        return String::from(err.message());
    }
    format!("{value:?}")
}
