// The networks' files, fetched in a worker and kept in the page's Cache Storage (imported by
// src/fetch.rs through wasm-bindgen). In the page itself the download starves: the page's one
// thread is busy drawing and analysing the scene, and a body is read in many small tasks between
// them (29 s for 55 MB in headless Chromium, against 0.6 s in an idle page). A worker reads it
// whole and hands it over as one transferred ArrayBuffer.

const CACHE = 'scenewalk-models';

/** `{ buf, cached }`: the copy stored under `key` when there is one, else fetched from `url` and
 * stored, replacing the copies of other versions. A null `key` or no Cache Storage: a plain fetch.
 * Self-contained: it also runs as the worker's source. */
async function load(url, key) {
  let cache = null;
  try {
    if (key !== null) cache = await caches.open(CACHE);
  } catch (_) {
    // An insecure origin or a browser that refuses storage: no cache.
  }
  const hit = cache ? await cache.match(key).catch(() => undefined) : undefined;
  if (hit) return { buf: await hit.arrayBuffer(), cached: true };
  const response = await fetch(url);
  if (!response.ok) throw new Error(`HTTP ${response.status} ${response.statusText}`);
  if (cache) {
    // Stored behind the reply, not before it: a put resolves once the whole body is on disk.
    const keep = response.clone();
    cache
      .delete(url, { ignoreSearch: true })
      .then(() => cache.put(key, keep))
      .catch((e) => console.warn(`scenewalk: ${url} not kept in the cache: ${e}`));
  }
  return { buf: await response.arrayBuffer(), cached: false };
}

function workerMain() {
  self.onmessage = async ({ data: { id, url, key } }) => {
    try {
      const { buf, cached } = await load(url, key);
      self.postMessage({ id, buf, cached }, [buf]);
    } catch (e) {
      self.postMessage({ id, error: String(e?.message ?? e) });
    }
  };
}

let worker;
const pending = new Map();
let nextId = 0;

function startWorker() {
  try {
    const source = new Blob([`const CACHE = ${JSON.stringify(CACHE)};\n${load}\n(${workerMain})();`], { type: 'text/javascript' });
    const w = new Worker(URL.createObjectURL(source));
    w.onmessage = ({ data }) => {
      const p = pending.get(data.id);
      pending.delete(data.id);
      if (data.error !== undefined) p?.reject(new Error(data.error));
      else p?.resolve({ buf: data.buf, cached: data.cached });
    };
    return w;
  } catch (e) {
    console.warn(`scenewalk: no fetch worker (${e}): the networks download in the page`);
    return null;
  }
}

/** Resolves to `{ buf: ArrayBuffer, cached: bool }` for `url` (relative to the page) at `version`;
 * an empty `version`: always downloaded, never stored. */
export function fetchCached(url, version) {
  const abs = new URL(url, document.baseURI).href;
  const key = version === '' ? null : `${abs}?v=${encodeURIComponent(version)}`;
  if (worker === undefined) worker = startWorker();
  if (!worker) return load(abs, key);
  return new Promise((resolve, reject) => {
    const id = nextId++;
    pending.set(id, { resolve, reject });
    worker.postMessage({ id, url: abs, key });
  });
}
