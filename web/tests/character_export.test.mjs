// A take exported on a user's own rig loads in a real glTF loader and plays. Run: node --test web/tests/
//
// `scenewalk generate --character <a Quaternius humanoid> --out web/test-output/character_take.glb`
// (through `cargo run`, the dev build `cargo test` made) writes the take; headless Chromium then loads
// it with three.js's GLTFLoader (web/node_modules/three, served to the page by request routing) and
// checks what a game engine would: one skinned mesh on the character's own joints (the file's names
// and count), one animation per program step named by the step, and bones that move as the clip plays.
// Without ../shared/data the mannequin's take is checked instead (its 31 canonical joints).
//
// Environment: CHROMIUM (default /usr/bin/chromium).

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const webDir = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const root = path.resolve(webDir, '..');
const outDir = path.join(webDir, 'test-output');
const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';
const three = path.join(webDir, 'node_modules', 'three');
const character = path.resolve(root, '../shared/data/characters/quaternius-modular/women/Witch.glb');
const ORIGIN = 'http://scenewalk.test';

/** The joint names of a GLB's first skin, read from its JSON chunk. */
function skinJoints(file) {
  const bytes = readFileSync(file);
  const length = bytes.readUInt32LE(12);
  const json = JSON.parse(bytes.subarray(20, 20 + length).toString('utf8'));
  return json.skins[0].joints.map((n) => json.nodes[n].name);
}

const PAGE = `<!doctype html><html><head>
<script type="importmap">{"imports": {"three": "${ORIGIN}/three/build/three.module.js",
  "three/addons/": "${ORIGIN}/three/examples/jsm/"}}</script></head><body>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
try {
  const gltf = await new GLTFLoader().loadAsync('${ORIGIN}/take.glb');
  const skinned = [];
  gltf.scene.traverse((o) => { if (o.isSkinnedMesh) skinned.push(o); });
  const bones = skinned[0].skeleton.bones;
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const clip = gltf.animations[0];
  mixer.clipAction(clip).play();
  const at = (t) => {
    mixer.setTime(t);
    gltf.scene.updateMatrixWorld(true);
    return bones.map((b) => new THREE.Vector3().setFromMatrixPosition(b.matrixWorld));
  };
  const start = at(0);
  const later = at(Math.min(1.0, clip.duration));
  const moved = Math.max(...start.map((p, i) => p.distanceTo(later[i])));
  const finite = later.every((p) => Number.isFinite(p.x + p.y + p.z));
  window.__result = JSON.stringify({
    skinned: skinned.length,
    bones: bones.map((b) => b.name),
    animations: gltf.animations.map((a) => ({ name: a.name, duration: a.duration, tracks: a.tracks.length })),
    moved, finite,
  });
} catch (e) {
  window.__result = JSON.stringify({ error: String(e && e.stack || e) });
}
</script></body></html>`;

test('three.js loads the take exported on the character\'s own rig and plays it', { timeout: 600_000 }, async () => {
  mkdirSync(outDir, { recursive: true });
  const out = path.join(outDir, 'character_take.glb');
  const withCharacter = existsSync(character);
  if (!withCharacter) console.log(`note: ${character} is missing; the mannequin's take is checked`);
  const args = ['run', '--quiet', '--bin', 'scenewalk', '--', 'generate', '--program', 'sit; stand', '--out', out];
  if (withCharacter) args.push('--character', character);
  execFileSync('cargo', args, { cwd: root, stdio: 'inherit', timeout: 540_000 });
  const expected = withCharacter ? skinJoints(character) : skinJoints(out);

  const browser = await chromium.launch({ executablePath: chromiumPath, headless: true, args: ['--no-sandbox', '--disable-gpu'] });
  try {
    const page = await browser.newPage();
    const problems = [];
    page.on('pageerror', (e) => problems.push(String(e)));
    await page.route(`${ORIGIN}/**`, async (route) => {
      const url = new URL(route.request().url());
      if (url.pathname === '/') return route.fulfill({ contentType: 'text/html', body: PAGE });
      if (url.pathname === '/take.glb') return route.fulfill({ contentType: 'model/gltf-binary', path: out });
      if (url.pathname.startsWith('/three/')) {
        const file = path.join(three, url.pathname.slice('/three/'.length));
        if (file.startsWith(three) && existsSync(file)) return route.fulfill({ contentType: 'text/javascript', path: file });
      }
      return route.fulfill({ status: 404, body: 'not found' });
    });
    await page.goto(`${ORIGIN}/`);
    await page.waitForFunction(() => window.__result !== undefined, null, { timeout: 60_000 });
    const result = JSON.parse(await page.evaluate(() => window.__result));
    assert.equal(result.error, undefined, result.error);
    assert.deepEqual(problems, []);
    assert.ok(result.skinned >= 1, 'no skinned mesh');
    assert.equal(result.bones.length, expected.length, 'the character\'s joint count');
    // GLTFLoader sanitises node names for the scene graph (it drops '.', ':' and the like).
    const clean = (n) => n.replace(/[\s.:/[\]]/g, '');
    assert.deepEqual([...result.bones].map(clean).sort(), [...expected].map(clean).sort(), 'the character\'s joint names');
    assert.deepEqual(result.animations.map((a) => a.name), ['1 sit', '2 stand']);
    for (const a of result.animations) assert.ok(a.duration > 0.5 && a.tracks > expected.length, JSON.stringify(a));
    assert.ok(result.finite, 'a bone went to NaN');
    assert.ok(result.moved > 0.05, `no bone moved more than 5 cm in the first second (${result.moved})`);
  } finally {
    await browser.close();
  }
});
