// Headless-browser test of the web build (web/dist, built by web/build.sh). Run: node --test web/tests/
//
// Contract between the page and this test (src/web.rs and web/index.html implement the page side):
// - The app runs on the canvas `#scenewalk_canvas`; `#status` shows "loading..." and then error text.
// - `window.__scenewalk_frames` (number): frames drawn so far. src/web.rs wraps the app in a frame
//   counter that calls `crate::web::report_frame(n)` after every `App::ui`, which sets it and logs
//   `scenewalk: frame N` (through `log::info!`, hence the console) for N = 1, 2, 3 and every 600th.
// - `window.__scenewalk_backend` (string): the wgpu adapter the app runs on, e.g. `Gl / ANGLE (...)`.
// - `window.__scenewalk_error` (string): set (with `#status`) when the app fails to load, start or panics.
// - `?program=P&seed=K`: the first character runs P by itself; `window.__scenewalk_program` (string) is
//   the take's JSON report when it ends (src/app/autorun.rs).
// - `?selftest=1`: the page does not start the app; it calls the wasm export `scenewalk_selftest()`
//   (-> `crate::gpu::selftest::run()`, GPU kernels against their CPU twins on WebGPU, no canvas) and
//   stores its JSON string in `window.__scenewalk_selftest`. Expected shape:
//   `{"backend": "...", "kernels": [{"name": "...", "max_abs_err": 1e-7, "tol": 1e-5, "pass": true}, ...],
//     "all_pass": true}`; an `"error"` field means the self-test could not run.
// - The page background (#2a0f2a) shows only where the app never painted: it is the "error colour".
//
// Two browser runs (Debian's /usr/bin/chromium through playwright-core, no browser download):
// (a) WebGL2: `--disable-gpu` gives no WebGPU adapter, so eframe falls back to WebGL2 (ANGLE on
//     SwiftShader); wait for 3 frames, no page errors or panics, screenshot not blank.
// (b) WebGPU: `--enable-unsafe-webgpu --enable-features=Vulkan --use-angle=swiftshader` gives a
//     SwiftShader WebGPU adapter that computes but cannot present to a canvas in headless Chromium, so
//     this run only checks compute: a plain-JS probe first, then `?selftest=1`.
// (c) WebGL2 with `?program=`: a program runs in the page, on the default scene and on a GLB opened
//     with `?scene=` (see the tests below), and worn by a user's character fetched with `?character=`;
//     the first run also visits again, reading the networks from the page's Cache Storage.
// (d) WebGPU with `?program=`: the app itself on the WebGPU renderer runs the same program (its
//     kernels stay on the CPU twins: SwiftShader reports a CPU device).
// Screenshots, console logs, the self-test and program reports go to web/test-output/ (git-ignored).
//
// Environment: CHROMIUM (default /usr/bin/chromium), SCENEWALK_BROWSER_TIMEOUT_MS (default 90000: software
// rendering is slow), SCENEWALK_WEB_DIST (default web/dist).

import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { copyFileSync, existsSync, mkdirSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';
import { startServer } from '../serve.mjs';

const webDir = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const dist = process.env.SCENEWALK_WEB_DIST ?? path.join(webDir, 'dist');
const outDir = path.join(webDir, 'test-output');
const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';
const waitMs = Number(process.env.SCENEWALK_BROWSER_TIMEOUT_MS ?? 90_000);
const ERROR_COLOUR = [0x2a, 0x0f, 0x2a];

const COMMON_FLAGS = [
  '--no-sandbox',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
];
const WEBGL_FLAGS = [...COMMON_FLAGS, '--disable-gpu'];
const WEBGPU_FLAGS = [...COMMON_FLAGS, '--enable-unsafe-webgpu', '--enable-features=Vulkan', '--use-angle=swiftshader'];

let server;

before(async () => {
  assert.ok(
    existsSync(path.join(dist, 'index.html')) && existsSync(path.join(dist, 'scenewalk_bg.wasm')),
    `${dist} has no index.html / scenewalk_bg.wasm: build the site first with web/build.sh`,
  );
  assert.ok(existsSync(chromiumPath), `no Chromium at ${chromiumPath}: apt-get install chromium (scripts/install-deps.sh) or set CHROMIUM`);
  mkdirSync(outDir, { recursive: true });
  // Keeps the folder out of git without touching the top-level .gitignore.
  writeFileSync(path.join(outDir, '.gitignore'), '*\n');
  server = await startServer({ root: dist, port: 0 });
});

after(async () => {
  await server?.close();
});

/** Launches Chromium with `flags`, opens a page that records console messages and errors. */
async function openPage(flags) {
  const browser = await chromium.launch({ executablePath: chromiumPath, headless: true, args: flags });
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const log = [];
  const problems = [];
  const opened = Date.now();
  page.on('console', (m) => {
    // Seconds since the page was opened: the logs are the order and the time of the page's work.
    const line = `${((Date.now() - opened) / 1000).toFixed(2)} s console.${m.type()}: ${m.text()}`;
    log.push(line);
    if (/panicked at|RuntimeError|unreachable executed|scenewalk failed|scenewalk panicked/i.test(m.text())) problems.push(line);
    if (m.type() === 'error' && !/GL Driver Message/.test(m.text())) problems.push(line);
  });
  page.on('pageerror', (e) => {
    log.push(`pageerror: ${e.stack ?? e.message}`);
    problems.push(`pageerror: ${e.message}`);
  });
  page.on('response', (r) => {
    if (r.status() >= 400) log.push(`http ${r.status()}: ${r.url()}`);
  });
  page.on('crash', () => {
    log.push('page crashed');
    problems.push('page crashed');
  });
  return { browser, page, log, problems };
}

function tail(lines, n = 40) {
  return lines.slice(-n).join('\n');
}

/** Colour statistics of a decoded PNG: whole image and the central half (x and y from 25 % to 75 %). */
function analyse(png) {
  const { width, height, data } = png;
  const all = new Map();
  const centre = new Map();
  const [x0, x1, y0, y1] = [width / 4, (3 * width) / 4, height / 4, (3 * height) / 4];
  let centreTotal = 0;
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      const i = 4 * (y * width + x);
      const key = (data[i] << 16) | (data[i + 1] << 8) | data[i + 2];
      all.set(key, (all.get(key) ?? 0) + 1);
      if (x >= x0 && x < x1 && y >= y0 && y < y1) {
        centre.set(key, (centre.get(key) ?? 0) + 1);
        centreTotal++;
      }
    }
  }
  const total = width * height;
  const maxOf = (m) => Math.max(...m.values());
  const errorKey = (ERROR_COLOUR[0] << 16) | (ERROR_COLOUR[1] << 8) | ERROR_COLOUR[2];
  return {
    width,
    height,
    distinct: all.size,
    dominantFraction: maxOf(all) / total,
    centreDistinct: centre.size,
    centreDominantFraction: maxOf(centre) / centreTotal,
    errorColourFraction: (all.get(errorKey) ?? 0) / total,
  };
}

test('WebGL2: the app starts, draws frames and a picture that is not blank', { timeout: waitMs + 90_000 }, async (t) => {
  const t0 = Date.now();
  const { browser, page, log, problems } = await openPage(WEBGL_FLAGS);
  try {
    await page.goto(server.url, { waitUntil: 'load' });
    try {
      await page.waitForFunction(
        () => (window.__scenewalk_frames ?? 0) >= 3 || window.__scenewalk_error !== undefined,
        null,
        { timeout: waitMs, polling: 250 },
      );
    } catch (err) {
      const frames = await page.evaluate(() => window.__scenewalk_frames).catch(() => 'n/a');
      assert.fail(`no 3 frames within ${waitMs} ms (window.__scenewalk_frames = ${frames}); console:\n${tail(log)}`);
    }
    const state = await page.evaluate(() => ({
      frames: window.__scenewalk_frames,
      backend: window.__scenewalk_backend,
      error: window.__scenewalk_error,
      status: document.getElementById('status')?.textContent,
    }));
    t.diagnostic(`frames ${state.frames}, backend ${state.backend}, first frames after ${Date.now() - t0} ms`);
    assert.equal(state.error, undefined, `the app reported an error: ${state.error}\nconsole:\n${tail(log)}`);
    assert.ok(log.some((l) => /scenewalk: frame 3\b/.test(l)), `no "scenewalk: frame 3" log line; console:\n${tail(log)}`);
    assert.match(String(state.backend), /^Gl\b/, `expected the WebGL2 fallback (wgpu Gl backend), got ${state.backend}`);

    // Let a few more frames land (fonts, layout) before the screenshot.
    // (src/web.rs requests repaints for the first 10 frames, so an idle app still gets there.)
    const settle = Math.min(state.frames + 2, 10);
    await page.waitForFunction((n) => window.__scenewalk_frames >= n, settle, { timeout: 5_000 }).catch(() => {});
    const shot = await page.screenshot({ type: 'png' });
    writeFileSync(path.join(outDir, 'webgl2.png'), shot);
    writeFileSync(path.join(outDir, 'webgl2.console.log'), log.join('\n') + '\n');
    const stats = analyse(PNG.sync.read(shot));
    t.diagnostic(`screenshot web/test-output/webgl2.png: ${JSON.stringify(stats)}`);

    assert.deepEqual(problems, [], `page errors / panics:\n${problems.join('\n')}`);
    assert.ok(stats.distinct >= 32, `screenshot has only ${stats.distinct} distinct colours: blank?`);
    assert.ok(stats.dominantFraction < 0.97, `one colour covers ${(100 * stats.dominantFraction).toFixed(1)} % of the screenshot`);
    assert.ok(
      stats.centreDistinct >= 4 && stats.centreDominantFraction < 0.995,
      `the centre of the screenshot is uniform (${stats.centreDistinct} colours, dominant ${(100 * stats.centreDominantFraction).toFixed(1)} %)`,
    );
    assert.ok(
      stats.errorColourFraction < 0.05,
      `${(100 * stats.errorColourFraction).toFixed(1)} % of the screenshot is the page background #2a0f2a: the canvas was not painted`,
    );
    t.diagnostic(`WebGL2 run took ${Date.now() - t0} ms`);
  } finally {
    writeFileSync(path.join(outDir, 'webgl2.console.log'), log.join('\n') + '\n');
    await browser.close();
  }
});

// (c) Programs in the page, through the app's own path (src/app/autorun.rs): `?program=` types one
// for the first character and presses Go once the scene is analysed; the networks load in wasm
// (the built-in interpreter, fetched from the site's models/), the pipeline runs on the CPU twins yielding to the page,
// and the take's JSON report lands in `window.__scenewalk_program`. Once on the default scene, once
// on a GLB given by `?scene=` (opened like a dropped file). Reports go to web/test-output/.
const programWaitMs = Number(process.env.SCENEWALK_PROGRAM_TIMEOUT_MS ?? 300_000);
const FIXTURES = path.join(webDir, 'tests', 'fixtures');

async function runProgram(t, { program, scene, character, base, output, expectScene, revisit = false, flags = WEBGL_FLAGS, backend = 'Gl' }) {
  const t0 = Date.now();
  const { browser, page, log, problems } = await openPage(flags);
  try {
    const query =
      `?program=${encodeURIComponent(program)}&seed=0${scene ? `&scene=${encodeURIComponent(scene)}` : ''}` +
      (character ? `&character=${encodeURIComponent(character)}` : '') +
      (base ? `&base=${base}` : '');
    await page.goto(`${server.url}${query}`, { waitUntil: 'load' });
    try {
      await page.waitForFunction(
        () => window.__scenewalk_program !== undefined || window.__scenewalk_error !== undefined,
        null,
        { timeout: programWaitMs, polling: 500 },
      );
    } catch (err) {
      assert.fail(`no program report within ${programWaitMs} ms; console:\n${tail(log)}`);
    }
    const state = await page.evaluate(() => ({ report: window.__scenewalk_program, error: window.__scenewalk_error }));
    assert.equal(state.error, undefined, `the app reported an error: ${state.error}\nconsole:\n${tail(log)}`);
    writeFileSync(path.join(outDir, `${output}.json`), state.report + '\n');
    const report = JSON.parse(state.report);
    t.diagnostic(`${output} report after ${Date.now() - t0} ms: ${state.report}`);
    assert.equal(report.error, null, `the take failed: ${report.error}`);
    assert.ok(log.some((l) => l.includes(`wgpu adapter ${backend} `)), `the app did not draw on ${backend}:\n${tail(log)}`);
    assert.equal(report.scene, expectScene);
    assert.equal(report.characters.length, 1);
    const c = report.characters[0];
    const steps = program.split(';').length;
    assert.equal(c.error, null, `the character failed: ${c.error}`);
    assert.equal(c.body, character ? path.basename(character, '.glb') : 'mannequin', 'the body it wore');
    assert.equal(c.steps, steps);
    assert.equal(c.reached, steps, `only ${c.reached} of ${steps} steps reached`);
    assert.ok(c.frames > steps * 60, `only ${c.frames} frames`);
    assert.equal(c.any_nan, false, 'NaN in the motion');
    // The order of events, not their seconds: the networks load at page load, before Go; the first
    // motion plays before the take is done.
    assert.ok(report.networks.startsWith('Ready'), `networks: ${report.networks}`);
    assert.ok(report.networks_ready_s !== null, 'the networks were never reported ready');
    assert.ok(report.first_motion_s !== null && report.first_motion_s < report.seconds, 'no motion played before the end');
    assert.ok(
      report.first_motion_made_s !== null && report.first_motion_made_s <= report.first_motion_s,
      `the first motion was shown (${report.first_motion_s} s) before the worker made it (${report.first_motion_made_s} s)`,
    );
    // The motion transformer (9 MB) is fetched only when the networks base asks for it, before Go.
    const motionFetched = log.findIndex((l) => l.includes('models/motion.onnx'));
    assert.equal(motionFetched >= 0, base === 'network', `motion.onnx fetched: ${motionFetched >= 0} (base ${base ?? 'default'})`);
    const go = log.findIndex((l) => l.includes('autorun pressed Go'));
    assert.ok(go >= 0 && (base !== 'network' || motionFetched < go), `motion.onnx loaded at log line ${motionFetched}, Go at ${go}`);
    const frames = await page.evaluate(() => window.__scenewalk_frames);
    assert.ok(frames > 10, `the page drew only ${frames} frames while the program ran: it froze`);
    if (revisit) {
      // A second visit reads every network file from the page's Cache Storage.
      const seen = log.length;
      await page.goto(server.url, { waitUntil: 'load' });
      const fetched = () => log.slice(seen).find((l) => /files fetched \(\d+ of \d+ from the cache\)/.test(l));
      const until = Date.now() + programWaitMs;
      while (!fetched() && Date.now() < until) await new Promise((r) => setTimeout(r, 250));
      const line = fetched();
      assert.ok(line, `no fetch report on the second visit; console:\n${tail(log)}`);
      const [, cached, total] = line.match(/\((\d+) of (\d+) from the cache\)/);
      assert.equal(cached, total, `second visit: ${line}`);
      t.diagnostic(`second visit: ${line}`);
    }
    assert.deepEqual(problems, [], `page errors / panics:\n${problems.join('\n')}`);
  } finally {
    writeFileSync(path.join(outDir, `${output}.console.log`), log.join('\n') + '\n');
    await browser.close();
  }
}

test('WebGL2: a three-step program runs in the page and reaches every step', { timeout: programWaitMs + 60_000 }, async (t) => {
  await runProgram(t, { program: 'sit@sofa_1; lie@bed_1; stand@table_1', output: 'program', expectScene: 'apartment_0', revisit: true });
});

test('WebGL2: the networks base fetches the motion transformer when the take needs it', { timeout: programWaitMs + 60_000 }, async (t) => {
  await runProgram(t, { program: 'sit@sofa_1; stand@table_1', base: 'network', output: 'program_network', expectScene: 'apartment_0' });
});

test('WebGPU: the same program runs on the WebGPU renderer', { timeout: programWaitMs + 60_000 }, async (t) => {
  await runProgram(t, {
    program: 'sit@sofa_1; lie@bed_1; stand@table_1',
    output: 'program_webgpu',
    expectScene: 'apartment_0',
    flags: WEBGPU_FLAGS,
    backend: 'BrowserWebGpu',
  });
});

test('WebGL2: a program runs on a GLB opened in the page', { timeout: programWaitMs + 60_000 }, async (t) => {
  // The fixture is `scenewalk scene export --layout bedroom --seed 3`; the site serves it for the test.
  mkdirSync(path.join(dist, 'test-scenes'), { recursive: true });
  copyFileSync(path.join(FIXTURES, 'bedroom_3.glb'), path.join(dist, 'test-scenes', 'bedroom_3.glb'));
  await runProgram(t, {
    program: 'lie@bed_1; sit@chair_1; reach@shelf_1',
    scene: 'test-scenes/bedroom_3.glb',
    output: 'program_glb',
    expectScene: 'bedroom_3.glb',
  });
});

test('WebGL2: a program runs on a user\'s rigged character fetched by the page', { timeout: programWaitMs + 60_000 }, async (t) => {
  // A CC0 Quaternius humanoid from ../shared/data, served beside the site for the test.
  const file = path.resolve(webDir, '../../shared/data/characters/quaternius-modular/women/Witch.glb');
  if (!existsSync(file)) {
    t.skip(`${file} is missing`);
    return;
  }
  mkdirSync(path.join(dist, 'test-characters'), { recursive: true });
  copyFileSync(file, path.join(dist, 'test-characters', 'Witch.glb'));
  await runProgram(t, {
    program: 'sit; lie; stand',
    character: 'test-characters/Witch.glb',
    output: 'program_character',
    expectScene: 'apartment_0',
  });
});

/** A plain-JS WebGPU compute probe (no wasm): y = x * x + 1 on 256 floats, read back. */
async function webgpuProbe() {
  if (!('gpu' in navigator)) {
    return { ok: false, reason: `navigator.gpu is undefined (WebGPU not exposed; isSecureContext = ${isSecureContext})` };
  }
  const adapter = await navigator.gpu.requestAdapter();
  if (!adapter) return { ok: false, reason: 'navigator.gpu.requestAdapter() returned null: no WebGPU adapter' };
  const info = adapter.info
    ? { vendor: adapter.info.vendor, architecture: adapter.info.architecture, device: adapter.info.device, description: adapter.info.description }
    : {};
  const device = await adapter.requestDevice();
  const n = 256;
  const input = Float32Array.from({ length: n }, (_, i) => i * 0.25);
  const src = device.createBuffer({ size: n * 4, usage: GPUBufferUsage.STORAGE, mappedAtCreation: true });
  new Float32Array(src.getMappedRange()).set(input);
  src.unmap();
  const dst = device.createBuffer({ size: n * 4, usage: GPUBufferUsage.STORAGE | GPUBufferUsage.COPY_SRC });
  const readback = device.createBuffer({ size: n * 4, usage: GPUBufferUsage.MAP_READ | GPUBufferUsage.COPY_DST });
  const module = device.createShaderModule({
    code: `@group(0) @binding(0) var<storage, read> a: array<f32>;
           @group(0) @binding(1) var<storage, read_write> b: array<f32>;
           @compute @workgroup_size(64) fn main(@builtin(global_invocation_id) id: vec3<u32>) {
             b[id.x] = a[id.x] * a[id.x] + 1.0;
           }`,
  });
  const pipeline = device.createComputePipeline({ layout: 'auto', compute: { module, entryPoint: 'main' } });
  const bindGroup = device.createBindGroup({
    layout: pipeline.getBindGroupLayout(0),
    entries: [
      { binding: 0, resource: { buffer: src } },
      { binding: 1, resource: { buffer: dst } },
    ],
  });
  const encoder = device.createCommandEncoder();
  const pass = encoder.beginComputePass();
  pass.setPipeline(pipeline);
  pass.setBindGroup(0, bindGroup);
  pass.dispatchWorkgroups(n / 64);
  pass.end();
  encoder.copyBufferToBuffer(dst, 0, readback, 0, n * 4);
  device.queue.submit([encoder.finish()]);
  await readback.mapAsync(GPUMapMode.READ);
  const out = new Float32Array(readback.getMappedRange().slice(0));
  let maxErr = 0;
  for (let i = 0; i < n; i++) maxErr = Math.max(maxErr, Math.abs(out[i] - (input[i] * input[i] + 1)));
  device.destroy();
  return { ok: maxErr === 0, maxErr, info };
}

test('the matching search runs in wasm and reports its cost', { timeout: waitMs + 60_000 }, async (t) => {
  const { browser, page, log, problems } = await openPage(WEBGL_FLAGS);
  try {
    await page.goto(new URL('?matchbench=1', server.url).href, { waitUntil: 'load' });
    try {
      await page.waitForFunction(
        () => window.__scenewalk_matchbench !== undefined || window.__scenewalk_error !== undefined,
        null,
        { timeout: waitMs, polling: 250 },
      );
    } catch {
      assert.fail(`the matching bench did not finish within ${waitMs} ms; console:\n${tail(log)}`);
    }
    const { json, error } = await page.evaluate(() => ({ json: window.__scenewalk_matchbench, error: window.__scenewalk_error }));
    writeFileSync(path.join(outDir, 'matching-bench.json'), `${json ?? ''}\n`);
    assert.equal(error, undefined, `the page reported an error: ${error}\nconsole:\n${tail(log)}`);
    const report = JSON.parse(json);
    assert.equal(report.error, undefined, `the bench could not run: ${report.error}`);
    // Figures, not limits: the test only checks that the search ran and walked.
    assert.ok(report.searches >= 20 && Number.isFinite(report.search_ms) && report.search_ms > 0, json);
    assert.ok(report.walks >= 3 && report.frames > 100 && Number.isFinite(report.walk_frame_us), json);
    assert.deepEqual(problems, [], `page errors / panics:\n${problems.join('\n')}`);
    t.diagnostic(`matching in wasm (web/test-output/matching-bench.json): ${json}`);
  } finally {
    writeFileSync(path.join(outDir, 'matchbench.console.log'), log.join('\n') + '\n');
    await browser.close();
  }
});

test('WebGPU: compute works in the browser and every GPU kernel matches its CPU twin', { timeout: 2 * waitMs + 60_000 }, async (t) => {
  const t0 = Date.now();
  const { browser, page, log, problems } = await openPage(WEBGPU_FLAGS);
  try {
    // 1. Plain JS, same origin (127.0.0.1 is a secure context), no wasm: is WebGPU compute there at all?
    await page.goto(new URL('__blank', server.url).href);
    const probe = await page.evaluate(webgpuProbe);
    t.diagnostic(`plain-JS WebGPU probe: ${JSON.stringify(probe)}`);
    assert.ok(
      probe.ok,
      `WebGPU compute does not work in this headless Chromium (flags ${WEBGPU_FLAGS.join(' ')}): ` +
        `${probe.reason ?? `max error ${probe.maxErr}`}. The GPU kernel self-test cannot run here.`,
    );

    // 2. The wasm self-test.
    await page.goto(new URL('?selftest=1', server.url).href, { waitUntil: 'load' });
    try {
      await page.waitForFunction(
        () => window.__scenewalk_selftest !== undefined || window.__scenewalk_error !== undefined,
        null,
        { timeout: 2 * waitMs, polling: 250 },
      );
    } catch {
      assert.fail(`the self-test did not finish within ${2 * waitMs} ms; console:\n${tail(log)}`);
    }
    const { json, error } = await page.evaluate(() => ({ json: window.__scenewalk_selftest, error: window.__scenewalk_error }));
    writeFileSync(path.join(outDir, 'selftest.json'), `${json ?? ''}\n`);
    assert.equal(error, undefined, `the page reported an error: ${error}\nconsole:\n${tail(log)}`);
    let report;
    try {
      report = JSON.parse(json);
    } catch (err) {
      assert.fail(`scenewalk_selftest() did not return JSON (${err.message}): ${json}`);
    }
    t.diagnostic(`selftest report (web/test-output/selftest.json): ${JSON.stringify(report)}`);
    assert.equal(report.error, undefined, `the self-test could not run: ${report.error}`);
    const kernels = Array.isArray(report.kernels)
      ? report.kernels
      : Object.entries(report.kernels ?? {}).map(([name, k]) => ({ name, ...k }));
    assert.ok(kernels.length > 0, `the self-test report names no kernels: ${json}`);
    const failed = kernels.filter((k) => k.pass !== true);
    assert.deepEqual(
      failed.map((k) => k.name),
      [],
      `kernels that failed on WebGPU:\n${failed.map((k) => JSON.stringify(k)).join('\n')}`,
    );
    assert.notEqual(report.all_pass, false, 'report.all_pass is false');
    assert.deepEqual(problems, [], `page errors / panics:\n${problems.join('\n')}`);
    t.diagnostic(`WebGPU run took ${Date.now() - t0} ms (${kernels.length} kernels passed)`);
  } finally {
    writeFileSync(path.join(outDir, 'webgpu.console.log'), log.join('\n') + '\n');
    await browser.close();
  }
});
