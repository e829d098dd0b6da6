// bench/web/bench.mjs: marey in WebAssembly against native, in one run (by hand, or
// `make web-bench`; never by the tests).
//
//   node bench/web/bench.mjs [--web build-web] [--native build/marey-bench] [--reps 11]
//                            [--vertices 100000] [--json]
//
// 1. The same cases in both: marey-bench's `sample` (clip sampling, ns per joint) and
//    `skin` (LBS and DQS, ns per vertex) built natively (build/marey-bench, its SIMD
//    kernels) and for wasm (build-web/marey-bench.js, the scalar kernels, run by Node),
//    each run here one after the other with the same arguments; every figure is
//    marey-bench's own median of --reps repetitions. ratio = wasm / native.
// 2. Skinning through the JavaScript API (marey.skinner(...).run(), the production
//    module): the skin bench's case (64 rigid joints, 4 influences, float32 weights,
//    positions and normals, --vertices vertices), median of --reps runs, against the
//    native `marey-bench skin --float-weights` figure of the same case from this run.
// 3. With --also DIR, a second web build (one configured with -DCMAKE_C_FLAGS=-msimd128, say)
//    runs the same marey-bench cases in the same run: its figure and its ratio to the first
//    build's are added to each row of part 1.
import { execFileSync } from 'child_process';
import fs from 'fs';
import path from 'path';
import { pathToFileURL } from 'url';

function arg(name, def) {
  const i = process.argv.indexOf(name);
  return i > 0 && i + 1 < process.argv.length ? process.argv[i + 1] : def;
}
const web = arg('--web', 'build-web');
const nativeBench = arg('--native', 'build/marey-bench');
const reps = Number(arg('--reps', '11'));
const vertices = Number(arg('--vertices', '100000'));
const asJson = process.argv.includes('--json');
const also = arg('--also', null);

for (const f of [nativeBench, path.join(web, 'marey-bench.js'), path.join(web, 'marey.js')])
  if (!fs.existsSync(f)) {
    console.error(`bench.mjs: ${f} is missing (make web-bench builds it)`);
    process.exit(1);
  }

function report(cmd, args) {
  const out = execFileSync(cmd, args, { encoding: 'utf8', maxBuffer: 1 << 26, stdio: ['ignore', 'pipe', 'inherit'] });
  return JSON.parse(out.slice(out.indexOf('{')));
}
const run = {
  native: (b, extra = []) => report(nativeBench, [b, '--json', '--reps', String(reps), ...extra]),
  wasm: (b, extra = [], dir = web) => report(process.execPath, [path.join(dir, 'marey-bench.js'), b, '--json', '--reps', String(reps), ...extra]),
};

const rows = [];
const skinArgs = ['--max-vertices', String(vertices)];
for (const [bench, extra] of [['sample', []], ['skin', skinArgs]]) {
  const n = run.native(bench, extra);
  const w = run.wasm(bench, extra);
  const a = also ? run.wasm(bench, extra, also) : null;
  const byName = new Map(n.cases.map((c) => [c.case, c]));
  for (const c of w.cases) {
    const nc = byName.get(c.case);
    if (!nc || /_threads$/.test(c.case) && !/\/1_threads$/.test(c.case)) continue;
    const ac = a ? a.cases.find((x) => x.case === c.case) : null;
    rows.push({ bench, case: c.case, unit: c.unit, wasm: c.value, native: nc.value, ratio: c.value / nc.value,
                native_kernel: nc.kernel || null, also: ac ? ac.value : undefined });
  }
  // The native scalar reference beside wasm's default (scalar) kernel: the compilers alone.
  if (bench === 'skin')
    for (const m of ['lbs', 'dqs']) {
      const name = `${m}/4_influences/${vertices}_vertices/1_threads`;
      const wc = w.cases.find((c) => c.case === name);
      const nr = n.cases.find((c) => c.case === `${m}_scalar_reference/4_influences/100000_vertices/1_threads`);
      if (wc && nr && vertices === 100000)
        rows.push({ bench, case: `${name} vs native scalar reference`, unit: wc.unit, wasm: wc.value, native: nr.value,
                    ratio: wc.value / nr.value, native_kernel: 'scalar' });
    }
}

// Skinning through the JavaScript API, and the native figure of the same case.
const { initMarey } = await import(pathToFileURL(path.resolve(web, 'marey_api.js')).href);
const { default: createMarey } = await import(pathToFileURL(path.resolve(web, 'marey.js')).href);
const marey = await initMarey(createMarey, { wasmBinary: fs.readFileSync(path.join(web, 'marey.wasm')) });
let seed = 7n;
function frand() {
  seed = (seed * 6364136223846793005n + 1442695040888963407n) & 0xffffffffffffffffn;
  return Number((seed >> 40n) & 0xffffffn) / 16777216;
}
const NJ = 64;
const C = 4;
const V = vertices;
const positions = new Float32Array(3 * V).map(() => frand() * 2 - 1);
const normals = new Float32Array(3 * V).map(() => frand() * 2 - 1);
const joints = new Uint16Array(V * C);
const weights = new Float32Array(V * C);
for (let v = 0; v < V; v++) {
  const base = Math.floor(frand() * (NJ - 8));
  let sum = 0;
  for (let k = 0; k < C; k++) {
    joints[v * C + k] = base + k;
    sum += weights[v * C + k] = frand() + 0.05;
  }
  for (let k = 0; k < C; k++) weights[v * C + k] /= sum;
}
// A rigid palette: rotations about random axes and translations, column-major.
const mats = new Float32Array(16 * NJ);
for (let j = 0; j < NJ; j++) {
  let [x, y, z, w] = [frand() - 0.5, frand() - 0.5, frand() - 0.5, 1];
  const l = Math.hypot(x, y, z, w);
  [x, y, z, w] = [x / l, y / l, z / l, w / l];
  const m = [1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w), 0,
             2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w), 0,
             2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y), 0,
             frand(), frand(), frand(), 1];
  mats.set(m, 16 * j);
}
const skinner = marey.skinner({ positions, normals, joints, weights, influences: C, jointCount: NJ });
const nativeFloat = run.native('skin', [...skinArgs, '--float-weights']);
for (const method of ['lbs', 'dqs']) {
  const times = [];
  skinner.run(method, mats);
  for (let r = 0; r < reps; r++) {
    const t0 = performance.now();
    skinner.run(method, mats);
    times.push(performance.now() - t0);
  }
  times.sort((a, b) => a - b);
  const ns = (times[times.length >> 1] * 1e6) / V;
  const name = `${method}/${C}_influences/${V}_vertices/1_threads`;
  const nc = nativeFloat.cases.find((c) => c.case === name);
  rows.push({ bench: 'js-api skinner', case: `${name} (float32 weights)`, unit: 'ns/vertex', wasm: ns,
              native: nc ? nc.value : NaN, ratio: nc ? ns / nc.value : NaN, native_kernel: nc ? nc.kernel : null });
}
skinner.free();

if (asJson) {
  console.log(JSON.stringify({ reps, vertices, rows }, null, 1));
} else {
  console.log(`wasm (Node ${process.version}, scalar kernels) against native (${nativeBench}) in this run; medians of ${reps}`);
  if (also) console.log(`"also": ${also}, its ratio to ${web} (< 1: faster)`);
  console.log(`${'case'.padEnd(66)} ${'native'.padStart(9)} ${'wasm'.padStart(9)}  ratio  unit       native kernel${also ? '   also  ratio' : ''}`);
  for (const r of rows)
    console.log(`${(r.bench + ' ' + r.case).padEnd(66)} ${r.native.toFixed(3).padStart(9)} ${r.wasm.toFixed(3).padStart(9)} ${r.ratio.toFixed(2).padStart(6)}  ${r.unit.padEnd(10)} ${(r.native_kernel || '').padEnd(12)}` +
      (r.also !== undefined ? ` ${r.also.toFixed(3).padStart(9)} ${(r.also / r.wasm).toFixed(2).padStart(5)}` : ''));
}
