#!/usr/bin/env node
// Validates a .glb / .gltf file with the Khronos glTF Validator (npm `gltf-validator`).
//
//   node web/tools/validate-gltf.mjs FILE [--full] [--max-issues N] [--ignore CODE[,CODE...]]
//
// Prints one JSON object on stdout: the report summary (counts, the first messages of each severity,
// the asset info); `--full` prints the whole report instead. External buffers and images of a .gltf
// are loaded relative to the file.
// Exit status: 0 = no errors (warnings, infos and hints are allowed), 1 = numErrors > 0,
// 2 = bad usage, unreadable file, or the validator rejected the input (e.g. neither glTF nor GLB).
// Needs `npm ci` in web/ (scripts/install-deps.sh does it).

import { readFile } from 'node:fs/promises';
import { createRequire } from 'node:module';
import path from 'node:path';

const require = createRequire(import.meta.url);

function usage(msg) {
  if (msg) console.error(`validate-gltf: ${msg}`);
  console.error('usage: node web/tools/validate-gltf.mjs FILE [--full] [--max-issues N] [--ignore CODE,...]');
  process.exit(2);
}

const args = process.argv.slice(2);
let file = null;
let full = false;
let maxIssues = 0;
let ignored = [];
for (let i = 0; i < args.length; i++) {
  const a = args[i];
  if (a === '--full') full = true;
  else if (a === '--max-issues') maxIssues = Number(args[++i]);
  else if (a === '--ignore') ignored = (args[++i] ?? '').split(',').filter(Boolean);
  else if (a === '-h' || a === '--help') usage();
  else if (a.startsWith('--')) usage(`unknown option ${a}`);
  else if (file === null) file = a;
  else usage('only one FILE');
}
if (file === null) usage('missing FILE');
if (!Number.isInteger(maxIssues) || maxIssues < 0) usage('--max-issues wants a non-negative integer');

let validator;
try {
  validator = require('gltf-validator');
} catch (err) {
  console.error(`validate-gltf: cannot load the npm package gltf-validator (run \`npm ci\` in web/): ${err.message}`);
  process.exit(2);
}

let bytes;
try {
  bytes = new Uint8Array(await readFile(file));
} catch (err) {
  console.error(`validate-gltf: cannot read ${file}: ${err.message}`);
  process.exit(2);
}

const dir = path.dirname(path.resolve(file));
const ext = path.extname(file).toLowerCase();
const options = {
  uri: path.basename(file),
  maxIssues,
  writeTimestamp: false,
  externalResourceFunction: async (uri) => new Uint8Array(await readFile(path.resolve(dir, decodeURIComponent(uri)))),
};
if (ext === '.glb') options.format = 'glb';
else if (ext === '.gltf') options.format = 'gltf';
if (ignored.length > 0) options.ignoredIssues = ignored;

let report;
try {
  report = await validator.validateBytes(bytes, options);
} catch (err) {
  console.error(`validate-gltf: the validator rejected ${file}: ${err}`);
  process.exit(2);
}

const issues = report.issues ?? {};
const messages = issues.messages ?? [];
const bySeverity = (s, n = 20) =>
  messages.filter((m) => m.severity === s).slice(0, n).map(({ code, message, pointer, offset }) => ({ code, message, pointer, offset }));

if (full) {
  console.log(JSON.stringify(report, null, 2));
} else {
  const info = report.info ?? {};
  console.log(
    JSON.stringify(
      {
        file,
        validator: `${report.validatorVersion ?? validator.version()}`,
        mimeType: report.mimeType,
        numErrors: issues.numErrors ?? 0,
        numWarnings: issues.numWarnings ?? 0,
        numInfos: issues.numInfos ?? 0,
        numHints: issues.numHints ?? 0,
        truncated: issues.truncated ?? false,
        errors: bySeverity(0),
        warnings: bySeverity(1),
        info: {
          version: info.version,
          generator: info.generator,
          extensionsUsed: info.extensionsUsed,
          animationCount: info.animationCount,
          materialCount: info.materialCount,
          hasSkins: info.hasSkins,
          hasTextures: info.hasTextures,
          drawCallCount: info.drawCallCount,
          totalVertexCount: info.totalVertexCount,
          totalTriangleCount: info.totalTriangleCount,
          maxUVs: info.maxUVs,
          maxInfluences: info.maxInfluences,
          maxAttributes: info.maxAttributes,
        },
      },
      null,
      2,
    ),
  );
}
process.exit((issues.numErrors ?? 0) > 0 ? 1 : 0);
