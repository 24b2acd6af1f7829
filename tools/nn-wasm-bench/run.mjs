// Replays golden vectors and times every model in models/ and tests/fixtures/nn/ on the built-in
// interpreter in wasm32 under node. Called by run.sh after the build; prints one line per model.
import fs from "node:fs";
import path from "node:path";
import { createRequire } from "node:module";

// argv: pkg dir, repo root, ms per model, then any extra model directories.
const [pkgDir, root, itersArg, ...extraDirs] = process.argv.slice(2);
const require = createRequire(import.meta.url);
const { Bench } = require(path.resolve(pkgDir, "nn_wasm_bench.js"));
const budgetMs = Number(itersArg || 2000);

function time(b) {
  // Run for about budgetMs (at least 5 runs), report the mean and the best.
  const times = [];
  const t0 = performance.now();
  while (times.length < 5 || performance.now() - t0 < budgetMs) {
    const s = performance.now();
    b.run();
    times.push(performance.now() - s);
    if (times.length >= 10000) break;
  }
  const mean = times.reduce((a, c) => a + c, 0) / times.length;
  return `mean ${mean.toFixed(3)} ms, best ${Math.min(...times).toFixed(3)} ms over ${times.length} runs`;
}

for (const dir of ["models", "tests/fixtures/nn", ...extraDirs]) {
  const full = path.resolve(root, dir);
  if (!fs.existsSync(full)) continue;
  for (const f of fs.readdirSync(full).sort()) {
    if (!f.endsWith(".golden.json")) continue;
    const name = f.slice(0, -".golden.json".length);
    const cardPath = path.join(full, `${name}.json`);
    if (!fs.existsSync(cardPath)) continue;
    const cardText = fs.readFileSync(cardPath, "utf8");
    const goldenText = fs.readFileSync(path.join(full, f), "utf8");
    // The tolerance a file with compressed weights states, as tests/nn.rs reads it.
    const tol = JSON.parse(goldenText).tolerance ?? 1e-4;
    const onnx = fs.readFileSync(path.join(full, JSON.parse(cardText).file || `${name}.onnx`));
    let b;
    try {
      b = new Bench(onnx, cardText, goldenText);
    } catch (e) {
      console.log(`${dir}/${name}: LOAD FAILED ${e}`);
      process.exitCode = 1;
      continue;
    }
    const err = b.golden_error();
    const ok = err <= tol ? "ok" : "FAIL";
    if (ok !== "ok") process.exitCode = 1;
    console.log(`${dir}/${name} b${b.batch()}: golden ${ok} (err ${err.toExponential(2)}), ${time(b)}`);
  }
}
