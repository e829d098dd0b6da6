// Loads a GLB with three.js's GLTFLoader and its MeshoptDecoder (three ships it in
// examples/jsm/libs/meshopt_decoder.module.js) and samples every clip at the given times,
// writing the layout of `marey sample` (nodes by glTF index with their names, world
// matrices, skinned and unskinned world-space vertex positions), so that
// tests/cli/compare_compressed.py compares the two. Run from a folder where `three` is
// installed.
// usage: node three_meshopt.mjs IN.glb T1,T2,... OUT.json
// Sampling follows three's own playback: one AnimationAction per clip, LoopOnce with
// clampWhenFinished, and before each time action.reset(); action.play(); mixer.setTime(t).
import fs from 'fs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

globalThis.self = globalThis; // GLTFLoader looks for createImageBitmap on self

const [input, timeList, output] = process.argv.slice(2);
const bytes = fs.readFileSync(input);
const ab = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const jsonLength = bytes.readUInt32LE(12);
const json = JSON.parse(bytes.subarray(20, 20 + jsonLength).toString('utf8'));
// No images: decoding them needs a DOM, and surfaces do not depend on them.
delete json.images;
delete json.textures;
delete json.samplers;
for (const m of json.materials || []) {
  const pbr = m.pbrMetallicRoughness || {};
  delete pbr.baseColorTexture;
  delete pbr.metallicRoughnessTexture;
  delete m.normalTexture;
  delete m.occlusionTexture;
  delete m.emissiveTexture;
}
const text = Buffer.from(JSON.stringify(json));
const padded = Buffer.concat([text, Buffer.alloc((4 - (text.length % 4)) % 4, 0x20)]);
const rest = bytes.subarray(20 + jsonLength);
const head = Buffer.alloc(20);
head.write('glTF', 0);
head.writeUInt32LE(2, 4);
head.writeUInt32LE(20 + padded.length + rest.length, 8);
head.writeUInt32LE(padded.length, 12);
head.writeUInt32LE(0x4e4f534a, 16);
const glb = Buffer.concat([head, padded, rest]);

const loader = new GLTFLoader();
loader.setMeshoptDecoder(MeshoptDecoder);
const gltf = await new Promise((resolve, reject) =>
  loader.parse(glb.buffer.slice(glb.byteOffset, glb.byteOffset + glb.byteLength), '', resolve, reject));

const times = timeList.split(',').map(Number);
const objects = new Map(); // glTF node index -> the Object3D three made for it
gltf.scene.traverse((o) => {
  const a = gltf.parser.associations.get(o);
  if (a && a.nodes !== undefined && !objects.has(a.nodes)) objects.set(a.nodes, o);
});
const nodes = (json.nodes || []).map((n, i) => ({ index: i, name: n.name ?? null }));
const meshes = [];
gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });

function frame(t) {
  gltf.scene.updateMatrixWorld(true);
  const out = { t, nodes: [], primitives: [] };
  for (const [i, o] of objects) out.nodes.push({ index: i, world: o.matrixWorld.toArray() });
  const v = new THREE.Vector3();
  for (const m of meshes) {
    const pos = m.geometry.attributes.position;
    const p = [];
    for (let k = 0; k < pos.count; k++) {
      v.fromBufferAttribute(pos, k);
      if (m.isSkinnedMesh) m.applyBoneTransform(k, v);
      v.applyMatrix4(m.matrixWorld);
      p.push(v.x, v.y, v.z);
    }
    out.primitives.push({ count: pos.count, skinned: !!m.isSkinnedMesh, positions: p });
  }
  return out;
}

const clips = [];
for (let c = 0; c < gltf.animations.length; c++) {
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(gltf.animations[c]);
  action.setLoop(THREE.LoopOnce);
  action.clampWhenFinished = true;
  const frames = [];
  for (const t of times) {
    action.reset();
    action.play();
    mixer.setTime(Math.max(0, t));
    frames.push(frame(t));
  }
  action.stop();
  mixer.uncacheRoot(gltf.scene);
  clips.push({ clip: { index: c }, frames });
}
fs.writeFileSync(output, JSON.stringify({ oracle: 'three.js ' + THREE.REVISION, nodes, clips }));
