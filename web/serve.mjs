#!/usr/bin/env node
// A tiny static file server for the web build (web/dist), bound to 127.0.0.1 only.
//
//   node web/serve.mjs [--root web/dist] [--port 8080]     (--port 0 picks a free port)
//
// Prints `scenewalk: serving <root> at http://127.0.0.1:<port>/` once listening. 127.0.0.1 counts as a
// secure context, so WebGPU is allowed there. Also importable: `startServer({ root, port })`.
// `/__blank` answers an empty HTML page (same origin, for probes that must not load the app).

import { createServer } from 'node:http';
import { createReadStream, promises as fs } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));

export const MIME_TYPES = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.wasm': 'application/wasm',
  '.json': 'application/json; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.png': 'image/png',
  '.jpg': 'image/jpeg',
  '.svg': 'image/svg+xml',
  '.ico': 'image/x-icon',
  '.glb': 'model/gltf-binary',
  '.gltf': 'model/gltf+json',
  '.bin': 'application/octet-stream',
  '.onnx': 'application/octet-stream',
  '.bvh': 'text/plain; charset=utf-8',
  '.txt': 'text/plain; charset=utf-8',
};

/**
 * Serves `root` on 127.0.0.1:`port` (0 = a free port).
 * @returns {Promise<{server: import('node:http').Server, url: string, port: number, close: () => Promise<void>}>}
 */
export async function startServer({ root = path.join(here, 'dist'), port = 0, quiet = true } = {}) {
  const rootAbs = path.resolve(root);
  await fs.access(path.join(rootAbs, 'index.html')).catch(() => {
    throw new Error(`${rootAbs}/index.html not found: build the site first (web/build.sh)`);
  });

  const server = createServer(async (req, res) => {
    const send = (code, body, type = 'text/plain; charset=utf-8') => {
      res.writeHead(code, { 'Content-Type': type, 'Cache-Control': 'no-store' });
      res.end(body);
    };
    try {
      if (req.method !== 'GET' && req.method !== 'HEAD') return send(405, 'method not allowed\n');
      const url = new URL(req.url ?? '/', 'http://127.0.0.1');
      if (url.pathname === '/__blank') {
        return send(200, '<!DOCTYPE html><link rel="icon" href="data:,"><title>blank</title>', MIME_TYPES['.html']);
      }
      if (url.pathname === '/favicon.ico') return send(204, '');
      let rel = decodeURIComponent(url.pathname);
      if (rel.endsWith('/')) rel += 'index.html';
      const file = path.resolve(rootAbs, '.' + path.posix.normalize('/' + rel));
      if (file !== rootAbs && !file.startsWith(rootAbs + path.sep)) return send(403, 'forbidden\n');
      const stat = await fs.stat(file).catch(() => null);
      if (!stat || !stat.isFile()) return send(404, `not found: ${rel}\n`);
      res.writeHead(200, {
        'Content-Type': MIME_TYPES[path.extname(file).toLowerCase()] ?? 'application/octet-stream',
        'Content-Length': stat.size,
        'Cache-Control': 'no-store',
      });
      if (req.method === 'HEAD') return res.end();
      createReadStream(file).pipe(res);
      if (!quiet) console.log(`${req.method} ${url.pathname} 200`);
    } catch (err) {
      send(500, `error: ${err}\n`);
    }
  });

  await new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(port, '127.0.0.1', resolve);
  });
  const actual = server.address().port;
  return {
    server,
    port: actual,
    url: `http://127.0.0.1:${actual}/`,
    close: () => new Promise((resolve) => server.close(() => resolve())),
  };
}

function parseArgs(argv) {
  const out = { root: path.join(here, 'dist'), port: 8080, quiet: false };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--root') out.root = argv[++i];
    else if (a === '--port') out.port = Number(argv[++i]);
    else if (a === '--quiet') out.quiet = true;
    else if (a === '-h' || a === '--help') {
      console.log('usage: node web/serve.mjs [--root DIR] [--port N] [--quiet]');
      process.exit(0);
    } else {
      console.error(`unknown argument: ${a}`);
      process.exit(2);
    }
  }
  if (!Number.isInteger(out.port) || out.port < 0 || out.port > 65535) {
    console.error(`bad --port: ${out.port}`);
    process.exit(2);
  }
  return out;
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = parseArgs(process.argv.slice(2));
  startServer(args).then(
    ({ url }) => console.log(`scenewalk: serving ${path.resolve(args.root)} at ${url}`),
    (err) => {
      console.error(`scenewalk serve: ${err.message}`);
      process.exit(1);
    },
  );
}
