// The JavaScript API (build-web/marey_api.js over marey.wasm) against the native `marey
// sample`: every shared glTF model and BVH file, every clip (the rest pose for a model
// without clips) at several times, node world matrices compared entry by entry; the
// world-space vertices of every primitive too, by LBS and DQS (asset.skin against
// `marey sample --skinning lbs|dqs`); IK (chain.solve reaches a reachable target);
// the Panda's URDF (its links' rest pose as `marey sample` gives it; its joints as the
// file names them; IK and forward kinematics as `marey ik --urdf --json` gives them);
// and broken files, whose Error must carry the loader's message, the same as the native
// tool prints.
//
// Usage: node sample_test.mjs BUILD_WEB MAREY SHARED
//
// Tolerance. Both sides run the same C code, but the native one runs the AVX2+FMA kernels
// (FK builds 8 local matrices at once and fuses multiply-adds) and the wasm one the scalar
// reference without fused multiply-adds, so each float32 product or sum may round
// differently: about one ulp (ε = 2⁻²⁴ relative) per operation. A world matrix at depth d
// is d matrix products, each entry a sum of 4 products, so its error grows like d·few·ε
// relative to the magnitudes summed: for the 3×3 part the largest |entry| of the matrix
// (rotation times scale), for the translation the asset's extent (the largest |world
// translation| over every node and time, which bounds the parts summed). The check is
// |a − b| <= 8 (d + 1) ε · scale; the largest ratio met is printed. Skinned vertices add
// one blend of at most 8 influences (each a matrix-vector product) on top of the joint
// matrices: 8 (d + 9) ε · extent of the vertices.
import { execFileSync, spawnSync } from 'child_process';
import fs from 'fs';
import os from 'os';
import path from 'path';
import { pathToFileURL } from 'url';

const [buildDir, marey, shared] = process.argv.slice(2);
if (!buildDir || !marey || !shared) {
  console.error('usage: node sample_test.mjs BUILD_WEB MAREY SHARED');
  process.exit(2);
}
const { initMarey } = await import(pathToFileURL(path.join(buildDir, 'marey_api.js')).href);
const { default: createMarey } = await import(pathToFileURL(path.join(buildDir, 'marey.js')).href);
const api = await initMarey(createMarey, { wasmBinary: fs.readFileSync(path.join(buildDir, 'marey.wasm')) });

const EPS = 2 ** -24;
let failures = 0;
let checks = 0;
let worst = { ratio: 0, where: '' };
function fail(msg) {
  failures++;
  console.log(`FAIL: ${msg}`);
}

function native(args) {
  const out = execFileSync(marey, ['sample', '--quiet', ...args], { maxBuffer: 1 << 30, encoding: 'utf8' });
  return JSON.parse(out);
}

function depths(asset) {
  const d = asset.nodes.map(() => -1);
  const depth = (i) => (d[i] >= 0 ? d[i] : (d[i] = asset.nodes[i].parent < 0 ? 0 : depth(asset.nodes[i].parent) + 1));
  asset.nodes.forEach((_, i) => depth(i));
  return d;
}

// Times: before the start, 0, four points inside, the end and past it.
function timesOf(duration) {
  const d = duration;
  return [-0.1, 0, 0.25 * d, 0.5 * d, 0.6180339 * d, 0.77 * d, d, d + 0.37];
}

function compareModel(file, files) {
  const name = path.basename(file);
  let asset;
  try {
    asset = api.load(fs.readFileSync(file), name, { files });
  } catch (e) {
    fail(`${name}: the JS API could not load it: ${e.message}`);
    return;
  }
  const depth = depths(asset);
  const clips = asset.clips.length ? asset.clips.map((c) => c.index) : [null];
  for (const clip of clips) {
    const times = clip === null ? [0] : timesOf(asset.clips[clip].duration);
    const spec = clip === null ? 'none' : String(clip);
    const label = `${name} clip ${clip === null ? 'none' : `${clip} (${asset.clips[clip].name})`}`;
    const ref = {};
    for (const method of ['lbs', 'dqs'])
      ref[method] = native([file, '--clip', spec, '--times', times.map(String).join(','), '--skinning', method]).clips[0].frames;
    // The asset's extent: the largest |world translation| over the nodes and times.
    let extent = 0;
    for (const f of ref.lbs)
      for (const n of f.nodes) if (n) for (let k = 12; k < 15; k++) extent = Math.max(extent, Math.abs(n.world[k]));
    times.forEach((t, fi) => {
      const world = asset.sample(clip, t);
      const frame = ref.lbs[fi];
      if (frame.nodes.length !== asset.nodes.length) {
        fail(`${label} t=${t}: ${asset.nodes.length} nodes, native ${frame.nodes.length}`);
        return;
      }
      frame.nodes.forEach((n, i) => {
        if (!n) return; // outside the default scene: native prints null
        let s3 = 0;
        for (const k of [0, 1, 2, 4, 5, 6, 8, 9, 10]) s3 = Math.max(s3, Math.abs(n.world[k]));
        for (let k = 0; k < 16; k++) {
          const scale = k >= 12 && k < 15 ? Math.max(extent, s3) : Math.max(s3, 1e-30);
          const tol = 8 * (depth[i] + 1) * EPS * scale;
          const diff = Math.abs(world[16 * i + k] - n.world[k]);
          checks++;
          const ratio = diff / (8 * (depth[i] + 1) * EPS * scale);
          if (ratio > worst.ratio) worst = { ratio, where: `${label} t=${t} node ${i} entry ${k}` };
          if (!(diff <= tol)) {
            fail(`${label} t=${t} node ${i} (${asset.nodes[i].name}) entry ${k}: wasm ${world[16 * i + k]}, native ${n.world[k]} (|diff| ${diff.toExponential(2)} > ${tol.toExponential(2)})`);
            return;
          }
        }
      });
      // The posed vertices, both skinning methods, in the pose just sampled.
      for (const method of ['lbs', 'dqs']) {
        for (const p of ref[method][fi].primitives) {
          if (!p.positions) continue;
          const got = asset.skin(p.node, p.primitive, { method, normals: false }).positions;
          let ext = 0;
          for (const v of p.positions) ext = Math.max(ext, Math.abs(v));
          const tol = 8 * (depth[p.node] + 9) * EPS * Math.max(ext, extent);
          let bad = -1;
          for (let k = 0; k < p.positions.length; k++) {
            checks++;
            if (!(Math.abs(got[k] - p.positions[k]) <= tol)) {
              bad = k;
              break;
            }
          }
          if (got.length !== p.positions.length)
            fail(`${label} t=${t} ${method} node ${p.node} primitive ${p.primitive}: ${got.length / 3} vertices, native ${p.count}`);
          else if (bad >= 0)
            fail(`${label} t=${t} ${method} node ${p.node} primitive ${p.primitive} value ${bad}: wasm ${got[bad]}, native ${p.positions[bad]} (tolerance ${tol.toExponential(2)})`);
        }
      }
    });
  }
  asset.free();
  console.log(`ok ${name}: ${clips.length} clip(s)`);
}

// Every glTF model (with the files beside it, for external buffers) and every BVH file.
const models = [];
for (const dir of fs.readdirSync(path.join(shared, 'models')).sort()) {
  const d = path.join(shared, 'models', dir);
  if (!fs.statSync(d).isDirectory()) continue;
  for (const f of fs.readdirSync(d).sort())
    if (/\.(gltf|glb)$/i.test(f)) {
      const files = {};
      for (const g of fs.readdirSync(d)) if (g !== f && fs.statSync(path.join(d, g)).isFile()) files[g] = fs.readFileSync(path.join(d, g));
      models.push([path.join(d, f), files]);
    }
}
for (const f of fs.readdirSync(path.join(shared, 'mocap')).sort())
  if (/\.bvh$/i.test(f)) models.push([path.join(shared, 'mocap', f), {}]);
if (models.length < 10) fail(`only ${models.length} shared models and BVH files found under ${shared}`);
for (const [file, files] of models) compareModel(file, files);

// IK: the Fox's right arm (upper arm to hand) moves the hand to 0.8 of the way from the
// shoulder to where the hand is at t = 0.3 of Run: within the arm's reach.
{
  const fox = api.load(fs.readFileSync(path.join(shared, 'models/Fox/Fox.glb')), 'Fox.glb');
  const root = fox.nodeIndex('b_RightUpperArm_06');
  const endIndex = fox.nodeIndex('b_RightHand_08');
  const w0 = fox.sample('Run', 0.3);
  const target = [0, 1, 2].map((k) => w0[16 * root + 12 + k] + 0.8 * (w0[16 * endIndex + 12 + k] - w0[16 * root + 12 + k]));
  const chain = fox.chain(root, endIndex);
  const r = chain.solve(target);
  const w = r.world;
  const dist = Math.hypot(w[16 * endIndex + 12] - target[0], w[16 * endIndex + 13] - target[1], w[16 * endIndex + 14] - target[2]);
  // 1e-6 asset units: the solver's default position tolerance (marey_ik_options), in double.
  if (r.result !== 'ok' || !(dist < 1e-3) || !(r.error <= 1e-6))
    fail(`IK on Fox ${fox.nodes[root].name}..${fox.nodes[endIndex].name}: ${r.result}, error ${r.error}, end ${dist} from the target (float matrices)`);
  else console.log(`ok IK: ${fox.nodes[root].name}..${fox.nodes[endIndex].name} in ${r.iterations} iterations, error ${r.error.toExponential(2)}`);
  try {
    fox.chain(endIndex, root);
    fail('a chain from a node to its ancestor was accepted');
  } catch (e) {
    if (!/descendant|not .*below|ancestor|root/i.test(e.message)) fail(`the reversed chain's message does not say why: ${e.message}`);
  }
  chain.free();
  fox.free();
}

// asset.local(): the local transforms of the pose last sampled, against the t, r, s that
// `marey sample` prints (the same sampling code; slerp and lerp may round differently
// without fused multiply-adds: a few ulps of each value, 16 eps of max(|v|, 1) allowed).
{
  const file = path.join(shared, 'models/CesiumMan/CesiumMan.glb');
  const man = api.load(fs.readFileSync(file), 'CesiumMan.glb');
  man.sample(0, 0.7);
  const local = man.local();
  const ref = native([file, '--clip', '0', '--times', '0.7', '--no-positions']).clips[0].frames[0].nodes;
  let bad = 0;
  ref.forEach((n, i) => {
    if (!n) return;
    const want = [...n.t, ...n.r, ...n.s];
    want.forEach((v, k) => {
      checks++;
      if (!(Math.abs(local[10 * i + k] - v) <= 16 * EPS * Math.max(Math.abs(v), 1))) bad++;
    });
  });
  if (bad) fail(`CesiumMan local(): ${bad} values differ from marey sample's t, r, s`);
  else console.log('ok local(): CesiumMan at 0.7 s');
  man.free();
}

// marey.skinner: two joints, the identity and a quarter turn about z, by LBS and DQS
// against the closed forms. A vertex bound to the turn alone turns exactly (cos and sin of
// 90 degrees in float: 1 ulp); one half and half between the two ends, by LBS, at the
// midpoint of its two images (shorter: the candy-wrapper loss), by DQS at 45 degrees with
// its length kept (Kavan et al. 2008). A joint index outside the palette is refused.
{
  const c = Math.SQRT1_2;
  const skinner = api.skinner({
    positions: new Float32Array([1, 0, 0, 1, 0, 0]),
    normals: new Float32Array([1, 0, 0, 1, 0, 0]),
    joints: new Uint16Array([1, 0, 0, 1]),
    weights: new Float32Array([1, 0, 0.5, 0.5]),
    influences: 2,
    jointCount: 2,
  });
  const mats = new Float32Array(32);
  mats.set([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], 0);
  mats.set([0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], 16);
  const close = (got, want, tol) => want.every((v, k) => Math.abs(got[k] - v) <= tol);
  const lbs = skinner.run('lbs', mats);
  // 4 eps: one product and one sum of two products per coordinate in float.
  if (!close(lbs.positions, [0, 1, 0, 0.5, 0.5, 0], 4 * EPS)) fail(`skinner LBS: ${Array.from(lbs.positions)}`);
  if (!close(lbs.normals, [0, 1, 0, c, c, 0], 4 * EPS)) fail(`skinner LBS normals: ${Array.from(lbs.normals)}`);
  const dqs = skinner.run('dqs');
  // 16 eps: the dual quaternions are made from the matrices (a polar decomposition and a
  // square root) before the blend.
  if (!close(dqs.positions, [0, 1, 0, c, c, 0], 16 * EPS)) fail(`skinner DQS: ${Array.from(dqs.positions)}`);
  if (!close(dqs.normals, [0, 1, 0, c, c, 0], 16 * EPS)) fail(`skinner DQS normals: ${Array.from(dqs.normals)}`);
  skinner.free();
  try {
    api.skinner({ positions: new Float32Array(3), joints: new Uint16Array([2]), weights: new Float32Array([1]), influences: 1, jointCount: 2 }).free();
    fail('a skinner with joint index 2 of a 2-joint palette was accepted');
  } catch (e) {
    console.log(`ok skinner: LBS and DQS closed forms; a bad joint index: ${e.message}`);
  }
}

// URDF: the Panda (../shared/robots/panda_arm.urdf, whose meshes are not beside it, so
// both sides leave the visuals empty): the rest pose of its links as `marey sample`
// gives it, its joints as the file names them (read here with a regular expression), and
// marey.loadRobot's chains against `marey ik --urdf FILE --tip panda_link8 --json`.
{
  const file = path.join(shared, 'robots/panda_arm.urdf');
  if (!fs.existsSync(file)) fail(`${file} is absent`);
  else {
    compareModel(file, {});
    const text = fs.readFileSync(file, 'utf8');
    const robot = api.loadRobot(fs.readFileSync(file), 'panda_arm.urdf');
    // The robot's joints have a type; a <transmission>'s <joint name> refers to one.
    const want = [...text.matchAll(/<joint\s+name="([^"]+)"\s+type=/g)].map((m) => m[1]);
    const got = robot.joints.map((j) => j.name);
    if (JSON.stringify(got) !== JSON.stringify(want)) fail(`panda_arm.urdf joints: ${got} (the file: ${want})`);
    const links = [...text.matchAll(/<link\s+name="([^"]+)"/g)].map((m) => m[1]);
    if (JSON.stringify(robot.links) !== JSON.stringify(links)) fail(`panda_arm.urdf links: ${robot.links} (the file: ${links})`);
    const chain = robot.chain(null, 'panda_link8');
    // A position target and a pose target (tip pointing down).
    for (const target of [[0.4, 0.2, 0.5], [0.3, -0.3, 0.6, 1, 0, 0, 0]]) {
      const ref = JSON.parse(execFileSync(marey, ['ik', '--urdf', file, '--tip', 'panda_link8', '--target',
        target.join(','), '--json'], { encoding: 'utf8' }));
      const r = chain.solve(target);
      const label = `panda_arm.urdf IK to ${target}`;
      const result = { ok: 'converged', 'not converged': 'not converged', unreachable: 'unreachable' }[r.result];
      if (result !== ref.result) fail(`${label}: ${r.result}, native ${ref.result}`);
      if (JSON.stringify(r.joints.map((j) => j.name)) !== JSON.stringify(ref.joints.map((j) => j.name)))
        fail(`${label}: joints ${r.joints.map((j) => j.name)}, native ${ref.joints.map((j) => j.name)}`);
      // The same double-precision solver on both sides (the native build may fuse
      // multiply-adds, wasm does not): the solutions agree to well within the solver's
      // 1e-6 tolerance; 1e-6 radians is allowed.
      let dq = 0;
      r.joints.forEach((j, i) => (dq = Math.max(dq, Math.abs(j.value - ref.joints[i].value))));
      if (!(dq <= 1e-6)) fail(`${label}: joint values differ from native by ${dq}`);
      // Forward kinematics of the native solution: the tip it prints (9 significant digits).
      const f = chain.forward(ref.joints.map((j) => j.value));
      let dt = 0;
      for (let k = 0; k < 3; k++) dt = Math.max(dt, Math.abs(f.position[k] - ref.tip.position[k]));
      for (let k = 0; k < 4; k++) dt = Math.max(dt, Math.abs(f.rotation[k] - ref.tip.rotation[k]));
      if (!(dt <= 1e-8)) fail(`${label}: forward kinematics of the native joints differs by ${dt} from the native tip`);
      checks += r.joints.length + 7;
      console.log(`ok ${label}: ${r.result} in ${r.iterations} iterations (native ${ref.iterations}), joints within ${dq.toExponential(1)}, tip within ${dt.toExponential(1)}`);
    }
    let msg = '';
    try {
      robot.chain(null, 'no_such_link');
    } catch (e) {
      msg = e.message;
    }
    if (!/no_such_link/.test(msg)) fail(`a chain to an unknown link: '${msg}'`);
    robot.free();
  }
}

// Broken files: the Error carries the loader's message, the one `marey sample` prints.
{
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'marey-web-'));
  const fox = fs.readFileSync(path.join(shared, 'models/Fox/Fox.glb'));
  const walk = fs.readFileSync(path.join(shared, 'mocap/pybvh_test1.bvh'), 'utf8');
  const cases = [
    ['truncated.glb', fox.subarray(0, 1000)],
    ['broken.gltf', Buffer.from('{"asset": {"version": "2.0"}, "nodes": [{"children": [7]}]}')],
    ['broken.bvh', Buffer.from(walk.replace(/OFFSET/, 'OFSET'))],
    ['robot.urdf', Buffer.from('<robot name="r"><link name="a"/></robt>')],
    ['notes.txt', Buffer.from('not a model')],
  ];
  for (const [n, bytes] of cases) {
    let msg = null;
    try {
      api.load(new Uint8Array(bytes), n).free();
    } catch (e) {
      msg = e.message;
    }
    if (msg === null) {
      fail(`${n}: loaded, expected an error`);
      continue;
    }
    if (!msg.startsWith(n)) fail(`${n}: the message does not name the file: ${msg}`);
    if (!n.endsWith('.txt')) {
      fs.writeFileSync(path.join(tmp, n), bytes);
      const r = spawnSync(marey, ['sample', n], { cwd: tmp, encoding: 'utf8' });
      if (r.status !== 1 || !r.stderr.includes(msg))
        fail(`${n}: wasm says "${msg}", native (exit ${r.status}) says "${r.stderr.trim()}"`);
    }
    console.log(`ok ${n}: ${msg}`);
  }
  fs.rmSync(tmp, { recursive: true });
}

console.log(`${checks} values compared; largest |diff| / (8 (d+1) eps scale): ${worst.ratio.toFixed(3)} at ${worst.where}`);
if (failures) {
  console.log(`${failures} failure(s)`);
  process.exit(1);
}
