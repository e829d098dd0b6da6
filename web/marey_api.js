// marey_api.js — marey's runtime in JavaScript: a small API over the WebAssembly module
// (marey.js + marey.wasm, built by `make web`). docs/web.md is its manual.
//
//   import { initMarey } from './marey_api.js';
//   const marey = await initMarey(createMarey);        // createMarey: from marey.js
//   const asset = marey.load(bytes, 'Fox.glb');        // throws Error(the loader's message)
//   const world = asset.sample('Run', 1.0);            // Float32Array, 16 per node
//   asset.free();
//
// Matrices are column-major, 16 floats a node in the asset's node order (glTF node i is
// world.subarray(16 * i, 16 * i + 16)), the same numbers as `marey sample` prints. Times
// are seconds, lengths the asset's units. Every object that holds module memory (asset,
// chain, skinner) has free(); the arrays the calls return are copies in JavaScript memory
// unless an `out` array is given.

const SKINNING = { lbs: 0, dqs: 1 };
const RESULT = { 0: 'ok' };

function methodOf(m) {
  if (m === undefined) return 0;
  if (!(m in SKINNING)) throw new Error(`skinning method '${m}': use 'lbs' or 'dqs'`);
  return SKINNING[m];
}

class Marey {
  constructor(module) {
    this._m = module;
    this._loads = 0;
    this.version = module.UTF8ToString(module._marey_web_version());
  }

  _string(s) {
    const m = this._m;
    const n = m.lengthBytesUTF8(s) + 1;
    const p = m._malloc(n);
    m.stringToUTF8(s, p, n);
    return p;
  }

  _copyIn(bytes) {
    const m = this._m;
    const p = m._malloc(Math.max(1, bytes.length));
    if (!p) throw new Error('out of memory');
    m.HEAPU8.set(bytes, p);
    return p;
  }

  // Writes options.files into a fresh folder of the module's file system; returns it, or
  // '' when there are none.
  _writeFiles(files, what) {
    const m = this._m;
    let dir = '';
    if (Object.keys(files).length) {
      if (!m.FS) throw new Error(`${what}: this module has no file system for options.files`);
      dir = `/marey_load_${++this._loads}`;
      for (const [rel, data] of Object.entries(files)) {
        if (rel.split('/').includes('..') || rel.startsWith('/')) throw new Error(`${what}: '${rel}': relative names only`);
        const parts = rel.split('/');
        let d = dir;
        m.FS.mkdirTree ? m.FS.mkdirTree(dir) : null;
        for (const part of parts.slice(0, -1)) {
          d += '/' + part;
          if (!m.FS.analyzePath(d).exists) m.FS.mkdir(d);
        }
        m.FS.writeFile(`${dir}/${rel}`, data instanceof ArrayBuffer ? new Uint8Array(data) : data);
      }
    }
    return dir;
  }

  // Loads glTF (.gltf, .glb), BVH, OBJ, STL or URDF from bytes (Uint8Array or ArrayBuffer);
  // `name` gives the format by its extension (else the first bytes tell) and names the
  // file in messages. options.files: the files a .gltf refers to by relative URI, or a
  // .urdf's visual meshes by relative or package://NAME/ path (under NAME/), as
  // { 'Fox.bin': Uint8Array, 'textures/skin.png': Uint8Array, ... }. A URDF gives its
  // skeleton (one node per link, then the visuals found); marey.loadRobot gives its joints
  // and IK chains.
  load(bytes, name = '<memory>', options = {}) {
    const m = this._m;
    if (bytes instanceof ArrayBuffer) bytes = new Uint8Array(bytes);
    if (!(bytes instanceof Uint8Array)) throw new TypeError('marey.load: bytes must be a Uint8Array or ArrayBuffer');
    const dir = this._writeFiles(options.files || {}, 'marey.load');
    const pData = this._copyIn(bytes);
    const pName = this._string(name);
    const pDir = this._string(dir);
    const h = m._marey_web_load(pData, bytes.length, pName, pDir);
    m._free(pData);
    m._free(pName);
    m._free(pDir);
    if (dir) removeTree(m.FS, dir);
    if (!h) throw new Error(`${name}: out of memory`);
    if (!m._marey_web_asset_get(h)) {
      const msg = m.UTF8ToString(m._marey_web_message(h));
      m._marey_web_free(h);
      throw new Error(msg);
    }
    return new Asset(this, h, name);
  }

  // Loads a URDF robot from bytes: { name, links: [names], rootLink, joints: [{ name,
  // type, parent, child (link indices), lower, upper (null without a <limit>) }],
  // chain(base, tip), asset(), free() }. options.files as for load (the visual meshes).
  loadRobot(bytes, name = '<memory>', options = {}) {
    const m = this._m;
    if (bytes instanceof ArrayBuffer) bytes = new Uint8Array(bytes);
    if (!(bytes instanceof Uint8Array)) throw new TypeError('marey.loadRobot: bytes must be a Uint8Array or ArrayBuffer');
    const dir = this._writeFiles(options.files || {}, 'marey.loadRobot');
    const pData = this._copyIn(bytes);
    const pName = this._string(name);
    const pDir = this._string(dir);
    const h = m._marey_web_robot_load(pData, bytes.length, pName, pDir);
    m._free(pData);
    m._free(pName);
    m._free(pDir);
    if (!h) {
      if (dir) removeTree(m.FS, dir);
      throw new Error(`${name}: out of memory`);
    }
    if (!m._marey_web_robot_ok(h)) {
      const msg = m.UTF8ToString(m._marey_web_robot_message(h));
      m._marey_web_robot_free(h);
      if (dir) removeTree(m.FS, dir);
      throw new Error(msg);
    }
    return new Robot(this, h, name, dir);
  }

  // A mesh to skin with your own palette: { positions: Float32Array (3 a vertex),
  // normals: Float32Array or undefined, joints: Uint16Array and weights: Float32Array
  // (`influences` a vertex, weights summing to one), influences, jointCount }.
  skinner(mesh) {
    return new Skinner(this, mesh);
  }
}

function removeTree(FS, path) {
  for (const e of FS.readdir(path)) {
    if (e === '.' || e === '..') continue;
    const p = `${path}/${e}`;
    if (FS.isDir(FS.stat(p).mode)) removeTree(FS, p);
    else FS.unlink(p);
  }
  FS.rmdir(path);
}

class Robot {
  constructor(marey, handle, name, dir) {
    const m = marey._m;
    this._marey = marey;
    this._m = m;
    this._h = handle;
    this._dir = dir; // the page's files stay until free(): asset() reads the meshes
    this.name = name;
    this.robotName = m.UTF8ToString(m._marey_web_robot_name(handle));
    this.links = [];
    for (let i = 0; i < m._marey_web_robot_link_count(handle); i++)
      this.links.push(m.UTF8ToString(m._marey_web_robot_link_name(handle, i)));
    this.rootLink = m._marey_web_robot_root_link(handle);
    this.joints = [];
    for (let i = 0; i < m._marey_web_robot_joint_count(handle); i++) {
      const limit = !!m._marey_web_robot_joint_has_limit(handle, i);
      this.joints.push({
        name: m.UTF8ToString(m._marey_web_robot_joint_name(handle, i)),
        type: m.UTF8ToString(m._marey_web_robot_joint_type(handle, i)),
        parent: m._marey_web_robot_joint_parent(handle, i),
        child: m._marey_web_robot_joint_child(handle, i),
        lower: limit ? m._marey_web_robot_joint_lower(handle, i) : null,
        upper: limit ? m._marey_web_robot_joint_upper(handle, i) : null,
      });
    }
    this._chains = new Set();
  }

  _live() {
    if (!this._h) throw new Error(`${this.name}: the robot was freed`);
  }

  // The robot as an Asset (marey.load of the URDF gives the same): a node per link, then
  // the visuals whose meshes were among options.files.
  asset() {
    this._live();
    const m = this._m;
    const h = m._marey_web_robot_asset(this._h);
    if (!h) throw new Error(`${this.name}: out of memory`);
    if (!m._marey_web_asset_get(h)) {
      const msg = m.UTF8ToString(m._marey_web_message(h));
      m._marey_web_free(h);
      throw new Error(msg);
    }
    return new Asset(this._marey, h, this.name);
  }

  // The IK chain from link `base` (null: the root link) to link `tip`, as `marey ik --urdf
  // ROBOT --base BASE --tip TIP` makes it.
  chain(base, tip) {
    this._live();
    const c = new RobotChain(this, base || '', tip);
    this._chains.add(c);
    return c;
  }

  free() {
    if (!this._h) return;
    for (const c of [...this._chains]) c.free();
    this._m._marey_web_robot_free(this._h);
    this._h = 0;
    if (this._dir) removeTree(this._m.FS, this._dir);
  }
}

class RobotChain {
  constructor(robot, base, tip) {
    const m = robot._m;
    this._robot = robot;
    this._m = m;
    const pBase = robot._marey._string(base);
    const pTip = robot._marey._string(tip);
    this._c = m._marey_web_robot_chain_create(robot._h, pBase, pTip);
    m._free(pBase);
    m._free(pTip);
    if (!this._c) throw new Error('out of memory');
    const msg = m.UTF8ToString(m._marey_web_robot_chain_message(this._c));
    if (msg) {
      m._marey_web_robot_chain_free(this._c);
      this._c = 0;
      throw new Error(`${robot.name}: ${msg}`);
    }
    this.parameters = m._marey_web_robot_chain_parameter_count(this._c);
    // The URDF joint of each parameter (its index in robot.joints).
    this.joints = [];
    for (let i = 0; i < this.parameters; i++) this.joints.push(m._marey_web_robot_chain_parameter_joint(this._c, i));
  }

  _values() {
    return new Float64Array(this._m.HEAPU8.buffer, this._m._marey_web_robot_chain_values(this._c), this.parameters);
  }

  _tip() {
    const m = this._m;
    const p = m._malloc(7 * 8);
    m._marey_web_robot_chain_forward(this._c, p);
    const f = Array.from(new Float64Array(m.HEAPU8.buffer, p, 7));
    m._free(p);
    return { position: f.slice(0, 3), rotation: f.slice(3, 7) };
  }

  // The tip's frame for joint values q (one per parameter): { position: [x, y, z] in the
  // base link's frame, rotation: [x, y, z, w] }.
  forward(q) {
    if (!this._c) throw new Error('the chain was freed');
    if (!q || q.length !== this.parameters) throw new Error(`chain.forward: give ${this.parameters} joint values`);
    this._values().set(q);
    return this._tip();
  }

  // Solves for the tip at target [x, y, z] (the base link's frame) or [x, y, z, qx, qy,
  // qz, qw] (with a unit quaternion), from zero joint values clamped into the limits, or
  // from options.seed (one value per parameter), as `marey ik` does. Returns { result:
  // 'ok' | 'not converged' | 'unreachable', positionError, orientationError, iterations,
  // restarts, withinLimits, values: [..], joints: [{ name, value }], tip }.
  solve(target, options = {}) {
    if (!this._c) throw new Error('the chain was freed');
    const m = this._m;
    if (!target || (target.length !== 3 && target.length !== 7) || !Array.from(target).every(Number.isFinite))
      throw new Error('chain.solve: the target is [x, y, z] or [x, y, z, qx, qy, qz, qw] with finite numbers');
    const pose = target.length === 7;
    let q = [0, 0, 0, 1];
    if (pose) {
      const n = Math.hypot(target[3], target[4], target[5], target[6]);
      if (!(n > 1e-12)) throw new Error('chain.solve: the target quaternion is zero');
      q = [target[3] / n, target[4] / n, target[5] / n, target[6] / n];
    }
    if (options.seed) {
      if (options.seed.length !== this.parameters) throw new Error(`chain.solve: options.seed needs ${this.parameters} values`);
      this._values().set(options.seed);
    }
    const r = m._marey_web_robot_chain_solve(this._c, target[0], target[1], target[2], q[0], q[1], q[2], q[3], pose, !options.seed);
    const names = { 0: 'ok', [m._marey_web_result_not_converged()]: 'not converged', [m._marey_web_result_unreachable()]: 'unreachable' };
    if (!(r in names)) throw new Error(`${this._robot.name}: ${m.UTF8ToString(m._marey_web_robot_chain_message(this._c))}`);
    const values = Array.from(this._values());
    return {
      result: names[r],
      positionError: m._marey_web_robot_chain_position_error(this._c),
      orientationError: m._marey_web_robot_chain_orientation_error(this._c),
      iterations: m._marey_web_robot_chain_iterations(this._c),
      restarts: m._marey_web_robot_chain_restarts(this._c),
      withinLimits: !!m._marey_web_robot_chain_within_limits(this._c),
      values,
      joints: values.map((value, i) => ({ name: this._robot.joints[this.joints[i]].name, value })),
      tip: this._tip(),
    };
  }

  free() {
    if (!this._c) return;
    this._m._marey_web_robot_chain_free(this._c);
    this._c = 0;
    this._robot._chains.delete(this);
  }
}

class Asset {
  constructor(marey, handle, name) {
    const m = marey._m;
    this._marey = marey;
    this._m = m;
    this._h = handle;
    this.name = name;
    this.format = m.UTF8ToString(m._marey_web_format(handle));
    const str = (p) => (p ? m.UTF8ToString(p) : null);
    const n = m._marey_web_node_count(handle);
    this.nodes = [];
    for (let i = 0; i < n; i++) {
      const mesh = m._marey_web_node_mesh(handle, i);
      const primitives = [];
      for (let k = 0; mesh >= 0 && k < m._marey_web_primitive_count(handle, i); k++)
        primitives.push({
          vertexCount: m._marey_web_primitive_vertex_count(handle, i, k),
          hasNormals: !!m._marey_web_primitive_has_normals(handle, i, k),
        });
      this.nodes.push({
        index: i,
        name: str(m._marey_web_node_name(handle, i)),
        parent: m._marey_web_node_parent(handle, i),
        mesh,
        skin: m._marey_web_node_skin(handle, i),
        inScene: !!m._marey_web_node_in_scene(handle, i),
        primitives,
      });
    }
    this.clips = [];
    for (let i = 0; i < m._marey_web_clip_count(handle); i++)
      this.clips.push({ index: i, name: str(m._marey_web_clip_name(handle, i)), duration: m._marey_web_clip_duration(handle, i) });
    this.warnings = [];
    for (let i = 0; i < m._marey_web_warning_count(handle); i++) this.warnings.push(str(m._marey_web_warning(handle, i)));
    this._world = m._malloc(Math.max(1, n) * 64);
    this._local = 0;
    this._chains = new Set();
    if (!this._world) throw new Error('out of memory');
  }

  _live() {
    if (!this._h) throw new Error(`${this.name}: the asset was freed`);
  }

  _message() {
    return this._m.UTF8ToString(this._m._marey_web_message(this._h));
  }

  // A clip by index, name or clip object; null or -1: the rest pose.
  clipIndex(clip) {
    if (clip === null || clip === undefined || clip === -1) return -1;
    if (typeof clip === 'object') clip = clip.index;
    if (typeof clip === 'number') {
      if (!Number.isInteger(clip) || clip < 0 || clip >= this.clips.length)
        throw new Error(`${this.name}: no clip ${clip} (it has ${this.clips.length})`);
      return clip;
    }
    const c = this.clips.find((x) => x.name === clip);
    if (!c) throw new Error(`${this.name}: no clip '${clip}'; clips: ${this.clips.map((x) => x.name).join(', ') || 'none'}`);
    return c.index;
  }

  // A node by index or name.
  nodeIndex(node) {
    if (typeof node === 'object' && node !== null) node = node.index;
    if (typeof node === 'number') {
      if (!Number.isInteger(node) || node < 0 || node >= this.nodes.length)
        throw new Error(`${this.name}: no node ${node} (it has ${this.nodes.length})`);
      return node;
    }
    const n = this.nodes.find((x) => x.name === node);
    if (!n) throw new Error(`${this.name}: no node '${node}'`);
    return n.index;
  }

  _worldOut(out) {
    const m = this._m;
    const count = this.nodes.length * 16;
    const view = m.HEAPF32.subarray(this._world >> 2, (this._world >> 2) + count);
    if (out) {
      out.set(view);
      return out;
    }
    return view.slice();
  }

  // World matrices of every node at t seconds of `clip` (index, name; null: the rest
  // pose). options.loop: wrap t modulo the duration (default: clamp to [0, duration]);
  // options.out: a Float32Array of 16 × nodes to fill instead of a new one.
  sample(clip, t, options = {}) {
    this._live();
    const m = this._m;
    const r = m._marey_web_sample(this._h, this.clipIndex(clip), t, options.loop ? 1 : 0, this._world);
    if (r !== 0) throw new Error(`${this.name}: ${this._message()}`);
    return this._worldOut(options.out);
  }

  // The local transforms of the pose last sampled or solved: 10 floats a node
  // (translation xyz, rotation quaternion xyzw, scale xyz).
  local() {
    this._live();
    const m = this._m;
    if (!this._local) this._local = m._malloc(Math.max(1, this.nodes.length) * 40);
    m._marey_web_local(this._h, this._local);
    return m.HEAPF32.slice(this._local >> 2, (this._local >> 2) + this.nodes.length * 10);
  }

  // World-space vertices of primitive `primitive` of node `node` in the pose last sampled
  // (or solved): morph targets, then skinning ({method: 'lbs' | 'dqs', influences: K,
  // the first K influences only, 0: all}) or the node's world matrix. Returns
  // { positions, normals } (Float32Array, 3 a vertex; normals null without them).
  skin(node, primitive = 0, options = {}) {
    this._live();
    const m = this._m;
    const i = this.nodeIndex(node);
    const prims = this.nodes[i].primitives;
    if (!Number.isInteger(primitive) || primitive < 0 || primitive >= prims.length)
      throw new Error(`${this.name}: node ${i} has no primitive ${primitive} (it has ${prims.length})`);
    const vc = prims[primitive].vertexCount;
    const wantNormals = options.normals !== false && prims[primitive].hasNormals;
    const bytes = Math.max(1, vc * 12);
    const pPos = m._malloc(bytes);
    const pNrm = wantNormals ? m._malloc(bytes) : 0;
    try {
      const r = m._marey_web_skin_primitive(this._h, i, primitive, methodOf(options.method), options.influences || 0, pPos, pNrm);
      if (r !== 0) throw new Error(`${this.name}: ${this._message()}`);
      return {
        positions: m.HEAPF32.slice(pPos >> 2, (pPos >> 2) + vc * 3),
        normals: pNrm ? m.HEAPF32.slice(pNrm >> 2, (pNrm >> 2) + vc * 3) : null,
      };
    } finally {
      m._free(pPos);
      if (pNrm) m._free(pNrm);
    }
  }

  // An IK chain from node `root` down to node `end` (index or name).
  chain(root, end) {
    this._live();
    const c = new Chain(this, this.nodeIndex(root), this.nodeIndex(end));
    this._chains.add(c);
    return c;
  }

  // Encoded images (PNG, JPEG, ...) as the file holds them, for the page to decode:
  // [{ name, mimeType, uri, bytes: Uint8Array or null }].
  get images() {
    this._live();
    const m = this._m;
    const h = this._h;
    const str = (p) => (p ? m.UTF8ToString(p) : null);
    const out = [];
    for (let i = 0; i < m._marey_web_image_count(h); i++) {
      const p = m._marey_web_image_data(h, i);
      const n = m._marey_web_image_size(h, i);
      out.push({
        name: str(m._marey_web_image_name(h, i)),
        mimeType: str(m._marey_web_image_mime(h, i)),
        uri: str(m._marey_web_image_uri(h, i)),
        bytes: p ? m.HEAPU8.slice(p, p + n) : null,
      });
    }
    return out;
  }

  // The module's handle (for C code of a page linked into the module: marey_web_asset_get).
  get handle() {
    this._live();
    return this._h;
  }

  // Releases the asset and its chains. Calling it twice is harmless.
  free() {
    if (!this._h) return;
    for (const c of this._chains) c.free();
    const m = this._m;
    m._free(this._world);
    if (this._local) m._free(this._local);
    m._marey_web_free(this._h);
    this._h = 0;
  }
}

class Chain {
  constructor(asset, root, end) {
    const m = asset._m;
    this._asset = asset;
    this._m = m;
    this._c = m._marey_web_chain_create(asset._h, root, end);
    if (!this._c) throw new Error('out of memory');
    const msg = m.UTF8ToString(m._marey_web_chain_message(this._c));
    if (msg) {
      m._marey_web_chain_free(this._c);
      this._c = 0;
      throw new Error(`${asset.name}: ${msg}`);
    }
    this.root = root;
    this.end = end;
    this.parameters = m._marey_web_chain_parameter_count(this._c);
  }

  // Moves the end node's origin to `target` ([x, y, z], world space) from the pose last
  // sampled (asset.sample), changing the chain's joints; the asset's pose becomes the
  // solved one (asset.skin and asset.local see it). Returns { result: 'ok' | 'not
  // converged' | 'unreachable', error (distance left, asset units), iterations, world
  // (the world matrices, as asset.sample returns them) }. options.out as for sample.
  solve(target, options = {}) {
    if (!this._c) throw new Error('the chain was freed');
    const a = this._asset;
    a._live();
    const m = this._m;
    if (!target || target.length !== 3 || ![0, 1, 2].every((k) => Number.isFinite(target[k])))
      throw new Error('chain.solve: the target is [x, y, z] with finite numbers');
    const r = m._marey_web_chain_solve(this._c, target[0], target[1], target[2], a._world);
    const names = { 0: 'ok', [m._marey_web_result_not_converged()]: 'not converged', [m._marey_web_result_unreachable()]: 'unreachable' };
    if (!(r in names)) throw new Error(`${a.name}: ${m.UTF8ToString(m._marey_web_chain_message(this._c))}`);
    return {
      result: names[r],
      error: m._marey_web_chain_error(this._c),
      iterations: m._marey_web_chain_iterations(this._c),
      world: a._worldOut(options.out),
    };
  }

  free() {
    if (!this._c) return;
    this._m._marey_web_chain_free(this._c);
    this._c = 0;
    this._asset._chains.delete(this);
  }
}

const BUF = { positions: 0, normals: 1, joints: 2, weights: 3, matrices: 4, outPositions: 5, outNormals: 6 };

class Skinner {
  constructor(marey, mesh) {
    const m = marey._m;
    this._m = m;
    const C = mesh.influences;
    const V = mesh.positions ? mesh.positions.length / 3 : 0;
    if (!Number.isInteger(V) || V < 1) throw new Error('skinner: positions holds 3 floats a vertex, at least one vertex');
    if (!Number.isInteger(C) || C < 1) throw new Error('skinner: influences must be a positive integer');
    if (!mesh.joints || mesh.joints.length !== V * C || !mesh.weights || mesh.weights.length !== V * C)
      throw new Error(`skinner: joints and weights hold influences (${C}) values a vertex (${V * C} each)`);
    if (mesh.normals && mesh.normals.length !== V * 3) throw new Error('skinner: normals holds 3 floats a vertex');
    this.vertexCount = V;
    this.jointCount = mesh.jointCount;
    this._s = m._marey_web_skinner_create(V, C, mesh.jointCount, mesh.normals ? 1 : 0);
    if (!this._s) throw new Error(`skinner: cannot make a mesh of ${V} vertices, ${C} influences, ${mesh.jointCount} joints (out of memory, or a count out of range)`);
    this._view(BUF.positions, Float32Array, V * 3).set(mesh.positions);
    if (mesh.normals) this._view(BUF.normals, Float32Array, V * 3).set(mesh.normals);
    this._view(BUF.joints, Uint16Array, V * C).set(mesh.joints);
    this._view(BUF.weights, Float32Array, V * C).set(mesh.weights);
    if (m._marey_web_skinner_check(this._s) !== 0) {
      const msg = m.UTF8ToString(m._marey_web_skinner_message(this._s));
      this.free();
      throw new Error(`skinner: ${msg}`);
    }
    this.hasNormals = !!mesh.normals;
  }

  _view(which, Type, count) {
    const m = this._m;
    const p = m._marey_web_skinner_buffer(this._s, which);
    const heap = Type === Float32Array ? m.HEAPF32 : m.HEAPU16;
    const shift = Type === Float32Array ? 2 : 1;
    return heap.subarray(p >> shift, (p >> shift) + count);
  }

  // The skinning matrices' storage in the module (jointCount × 16 floats, column-major):
  // write M_j = jointWorld_j · inverseBind_j here, or pass them to run(). A view: take it
  // again after anything that may grow the module's memory (a load).
  get matrices() {
    return this._view(BUF.matrices, Float32Array, this.jointCount * 16);
  }

  // Skins every vertex ('lbs' or 'dqs'), with `matrices` (Float32Array, 16 a joint) when
  // given, else the ones already in place. Returns views of the results
  // { positions, normals } in the module's memory, valid until the next run or free.
  run(method = 'lbs', matrices) {
    if (!this._s) throw new Error('the skinner was freed');
    if (matrices) {
      if (matrices.length !== this.jointCount * 16) throw new Error(`skinner.run: ${this.jointCount * 16} matrix floats expected`);
      this.matrices.set(matrices);
    }
    this._m._marey_web_skinner_run(this._s, methodOf(method));
    const V = this.vertexCount;
    return {
      positions: this._view(BUF.outPositions, Float32Array, V * 3),
      normals: this.hasNormals ? this._view(BUF.outNormals, Float32Array, V * 3) : null,
    };
  }

  free() {
    if (!this._s) return;
    this._m._marey_web_skinner_free(this._s);
    this._s = 0;
  }
}

// Instantiates the module and returns the API. `factory` is createMarey from marey.js
// (in a page: <script src="marey.js">, then globalThis.createMarey); moduleOptions go to
// it (in Node, { wasmBinary: fs.readFileSync('build-web/marey.wasm') }).
export async function initMarey(factory = globalThis.createMarey, moduleOptions = {}) {
  if (typeof factory !== 'function') throw new Error('initMarey: pass createMarey (from marey.js)');
  const module = await factory(moduleOptions);
  return new Marey(module);
}

export { Marey, Asset, Chain, Skinner, RESULT };
