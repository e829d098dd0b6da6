// The viewer page's script (web/index.html): loads a file into the WebAssembly module
// (marey.js, made by `make web`), decodes its images with the browser, and drives the C side
// of the viewer (web/viewer_web.c), which draws with marey's renderer through WebGL 2.
//
// Readiness, for tests and scripts: once the first frame the query asks for is drawn, the
// title is "marey: ready"; a file that cannot be loaded shows the loader's message on the
// page and makes the title "marey: error: MESSAGE". With ?bench=1 the page then plays for
// BENCH_SECONDS and reports the frame rate in #status and as "marey: bench: N fps".
'use strict';

(function () {
  const BENCH_SECONDS = 4;
  const STYLES = ['shaded', 'ink', 'wire', 'unlit'];
  const SKINNINGS = ['lbs', 'dqs', 'gpu'];
  // The main file of a choice is the first kind here: a .urdf before the meshes it names.
  const MAIN_FORMATS = ['.urdf', '.glb', '.gltf', '.bvh', '.obj', '.stl'];

  const $ = (id) => document.getElementById(id);
  const canvas = $('canvas');
  const query = new URLSearchParams(location.search);

  let M = null;        // the module
  let viewer = 0;      // marey_webview *
  let asset = 0;       // marey_web_asset *
  let loads = 0;       // a folder of the module's file system per load
  let name = 'marey';  // the shown file's name, for the saved PNG
  const state = {
    t: 0, duration: 0, playing: true, style: 0, skinning: 0, clip: 0, skeleton: false,
    dirty: true, last: 0, chrono: false,
  };

  function title(s) { document.title = 'marey: ' + s; }

  function showError(message) {
    $('message').textContent = message;
    $('message').hidden = false;
    $('hint').hidden = true;
    title('error: ' + message);
  }

  // A C string argument: written on the module's stack-free heap, released after the call.
  function withString(s, fn) {
    const n = M.lengthBytesUTF8(s) + 1;
    const p = M._malloc(n);
    M.stringToUTF8(s, p, n);
    try { return fn(p); } finally { M._free(p); }
  }

  function check(rc, what) {
    if (rc !== 0) throw new Error(what + ': ' + M.UTF8ToString(M._marey_webview_message(viewer)));
  }

  // ---- the canvas --------------------------------------------------------------------------
  function canvasSize() {
    const r = window.devicePixelRatio || 1;
    return [Math.max(16, Math.round(canvas.clientWidth * r)), Math.max(16, Math.round(canvas.clientHeight * r))];
  }

  function resize() {
    if (!viewer) return;
    const [w, h] = canvasSize();
    if (canvas.width === w && canvas.height === h) return;
    canvas.width = w;
    canvas.height = h;
    check(M._marey_webview_resize(viewer, w, h), 'resize');
    state.dirty = true;
  }

  // ---- loading -----------------------------------------------------------------------------
  // files: [{name, bytes}], written together into a fresh folder of the module's file system
  // so that a .gltf finds its buffers and images by their relative uris; the main file is
  // loaded from its bytes under its own name, so the loader's messages name it as the user
  // knows it.
  async function load(files, mainName) {
    $('message').hidden = true;
    $('hint').hidden = true;
    title('loading');
    const dir = '/load' + (++loads);
    M.FS.mkdirTree(dir);
    for (const f of files) {
      const path = dir + '/' + f.name;
      M.FS.mkdirTree(path.slice(0, path.lastIndexOf('/')));
      M.FS.writeFile(path, f.bytes);
    }
    const main = files.find((f) => f.name === mainName).bytes;
    const data = M._malloc(main.length || 1);
    M.HEAPU8.set(main, data);
    const next = withString(mainName, (n) => withString(dir, (d) => M._marey_web_load(data, main.length, n, d)));
    M._free(data);
    if (!next || !M._marey_webview_loaded(next)) {
      const message = next ? M.UTF8ToString(M._marey_web_message(next)) : 'out of memory';
      if (next) M._marey_web_free(next);
      throw new Error(message);
    }
    if (asset) M._marey_web_free(asset);
    asset = next;
    for (let i = 0, n = M._marey_web_warning_count(asset); i < n; i++)
      console.warn('marey: ' + mainName + ': ' + M.UTF8ToString(M._marey_web_warning(asset, i)));
    name = mainName.replace(/^.*\//, '').replace(/\.[^.]*$/, '');
    fillClips();
    state.clip = pickClip(query.get('clip'));
    $('clip').value = String(state.clip);
    check(M._marey_webview_show(viewer, asset, state.clip, state.skinning), 'show');
    await decodeImages();
    state.duration = M._marey_webview_duration(viewer);
    $('time').max = String(state.duration || 1);
    state.t = Math.min(state.t, state.duration);
    state.dirty = true;
  }

  function fillClips() {
    const sel = $('clip');
    sel.textContent = '';
    const n = M._marey_web_clip_count(asset);
    for (let i = 0; i < n; i++) {
      const o = document.createElement('option');
      o.value = String(i);
      o.textContent = M.UTF8ToString(M._marey_web_clip_name(asset, i)) || 'clip ' + i;
      sel.appendChild(o);
    }
    if (!n) {
      const o = document.createElement('option');
      o.value = '0';
      o.textContent = 'rest pose';
      sel.appendChild(o);
    }
    sel.disabled = n < 2;
  }

  // The query's clip: a name, else an index; the first clip otherwise.
  function pickClip(spec) {
    const n = M._marey_web_clip_count(asset);
    if (spec == null || spec === '') return 0;
    for (let i = 0; i < n; i++) if (M.UTF8ToString(M._marey_web_clip_name(asset, i)) === spec) return i;
    const k = Number(spec);
    if (Number.isInteger(k) && k >= 0 && k < n) return k;
    throw new Error('clip "' + spec + '": the file has no such clip');
  }

  // Every image of the asset through the browser's decoder, to RGBA8 with no colour
  // management (the values as stored, as marey's own decoder gives them: the renderer
  // decodes sRGB colour textures itself), handed to the viewer before the first frame.
  async function decodeImages() {
    const n = M._marey_web_image_count(asset);
    for (let i = 0; i < n; i++) {
      const size = M._marey_web_image_size(asset, i);
      const data = M._marey_web_image_data(asset, i);
      if (!data || !size) continue;
      const mime = M.UTF8ToString(M._marey_web_image_mime(asset, i)) || '';
      let bitmap;
      try {
        const blob = new Blob([M.HEAPU8.slice(data, data + size)], mime ? { type: mime } : {});
        bitmap = await createImageBitmap(blob, { premultiplyAlpha: 'none', colorSpaceConversion: 'none' });
      } catch (e) {
        console.warn('marey: image ' + i + ' (' + mime + ') could not be decoded: ' + e + '; drawn without it');
        continue;
      }
      const w = bitmap.width, h = bitmap.height;
      const c = new OffscreenCanvas(w, h);
      const g = c.getContext('2d');
      g.drawImage(bitmap, 0, 0);
      bitmap.close();
      const rgba = g.getImageData(0, 0, w, h).data;
      const p = M._malloc(rgba.length);
      M.HEAPU8.set(rgba, p);
      const rc = M._marey_webview_image_set(viewer, i, w, h, p);
      M._free(p);
      check(rc, 'image ' + i);
    }
  }

  // A file named in the query, relative to the page; a .gltf's buffers and images too.
  async function fetchModel(url) {
    const get = async (u) => {
      const r = await fetch(u);
      if (!r.ok) throw new Error(u + ': ' + r.status + ' ' + r.statusText);
      return new Uint8Array(await r.arrayBuffer());
    };
    const base = url.replace(/[^/]*$/, '');
    const main = url.slice(base.length);
    if (!main) throw new Error('model=' + url + ': not a file');
    const files = [{ name: main, bytes: await get(url) }];
    if (/\.gltf$/i.test(main)) {
      let json = null;
      try { json = JSON.parse(new TextDecoder().decode(files[0].bytes)); } catch (e) { json = null; }
      // a malformed file is left for the loader to report; so is a missing buffer, which it
      // names; a missing image is drawn without, with the loader's warning, as natively
      const local = (u) => !/^(\/|[a-z]+:)|(^|\/)\.\.(\/|$)/i.test(u);
      const seen = new Set();
      for (const k of ['buffers', 'images'])
        for (const x of (json && json[k]) || []) {
          if (!x || typeof x.uri !== 'string' || /^data:/.test(x.uri)) continue;
          const u = decodeURIComponent(x.uri);
          if (!local(u) || seen.has(u)) continue;
          seen.add(u);
          try {
            files.push({ name: u, bytes: await get(base + u) });
          } catch (e) {
            console.warn('marey: ' + e.message);
          }
        }
    }
    return [files, main];
  }

  async function openFiles(list) {
    const files = [];
    for (const f of list) files.push({ name: f.name, bytes: new Uint8Array(await f.arrayBuffer()) });
    const rank = (f) => {
      const i = MAIN_FORMATS.findIndex((x) => f.name.toLowerCase().endsWith(x));
      return i < 0 ? MAIN_FORMATS.length : i;
    };
    const main = files.slice().sort((a, b) => rank(a) - rank(b))[0];
    if (!main || rank(main) === MAIN_FORMATS.length)
      throw new Error('none of ' + files.map((f) => f.name).join(', ') + ' is a glTF, GLB, BVH, OBJ, STL or URDF file');
    await load(files, main.name);
    state.t = 0;
    state.playing = true;
    ready();
  }

  // ---- drawing -----------------------------------------------------------------------------
  function draw(chrono) {
    check(M._marey_webview_draw(viewer, state.t, state.style, state.skeleton ? 1 : 0, chrono ? 1 : 0), 'draw');
    $('time').value = String(state.t);
    $('clock').textContent = state.t.toFixed(2) + ' / ' + state.duration.toFixed(2) + ' s';
    $('play').textContent = state.playing ? 'Pause' : 'Play';
  }

  let benchStart = -1, benchFrames = 0;
  function frame(now) {
    requestAnimationFrame(frame);
    if (!asset) return;
    const dt = state.last ? (now - state.last) / 1000 : 0;
    state.last = now;
    resize();
    if (state.playing && state.duration > 0) {
      state.t += dt;
      if (state.t > state.duration) state.t %= state.duration;
      state.dirty = true;
    }
    if (!state.dirty) return;
    state.dirty = false;
    try {
      draw(false);
    } catch (e) {
      state.playing = false;
      showError(e.message);
      return;
    }
    if (benchStart >= 0) bench(now);
  }

  function bench(now) {
    if (benchStart === 0) benchStart = now;
    else benchFrames++;
    const s = (now - benchStart) / 1000;
    if (s >= BENCH_SECONDS) {
      const fps = benchFrames / s;
      $('status').textContent = 'bench: ' + fps.toFixed(1) + ' fps over ' + s.toFixed(1) + ' s (' + benchFrames + ' frames)';
      title('bench: ' + fps.toFixed(1) + ' fps');
      benchStart = -1;
    }
  }

  function ready() {
    state.dirty = true;
    draw(false);
    state.dirty = false;
    title('ready');
    if (query.get('bench') === '1') {
      state.playing = true;
      benchStart = 0;
      benchFrames = 0;
    }
  }

  function saveChrono() {
    if (!asset) return;
    draw(true);
    canvas.toBlob((blob) => {
      const a = document.createElement('a');
      a.href = URL.createObjectURL(blob);
      a.download = name + '-chrono.png';
      document.body.appendChild(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 1000);
      state.dirty = true;
    }, 'image/png');
  }

  // ---- input -------------------------------------------------------------------------------
  function wire() {
    $('play').onclick = () => { state.playing = !state.playing; state.last = 0; state.dirty = true; };
    $('time').oninput = () => { state.t = Number($('time').value); state.dirty = true; };
    $('style').onchange = () => { state.style = Number($('style').value); state.dirty = true; };
    $('skeleton').onchange = () => { state.skeleton = $('skeleton').checked; state.dirty = true; };
    const reopen = async () => {
      try {
        check(M._marey_webview_select(viewer, state.clip, state.skinning), 'select');
        await decodeImages();
        state.duration = M._marey_webview_duration(viewer);
        $('time').max = String(state.duration || 1);
        state.t = Math.min(state.t, state.duration);
        state.dirty = true;
      } catch (e) { showError(e.message); }
    };
    $('clip').onchange = () => { state.clip = Number($('clip').value); state.t = 0; reopen(); };
    $('skinning').onchange = () => { state.skinning = Number($('skinning').value); reopen(); };
    $('chrono').onclick = saveChrono;
    $('file').onchange = (ev) => {
      const list = Array.from(ev.target.files || []);
      ev.target.value = '';
      if (list.length) openFiles(list).catch((e) => showError(e.message));
    };
    let drag = null;
    canvas.onpointerdown = (ev) => { drag = [ev.clientX, ev.clientY]; canvas.setPointerCapture(ev.pointerId); };
    canvas.onpointermove = (ev) => {
      if (!drag || !viewer) return;
      const r = window.devicePixelRatio || 1;
      M._marey_webview_orbit(viewer, (ev.clientX - drag[0]) * r, (ev.clientY - drag[1]) * r);
      drag = [ev.clientX, ev.clientY];
      state.dirty = true;
    };
    canvas.onpointerup = canvas.onpointercancel = () => { drag = null; };
    canvas.onwheel = (ev) => {
      ev.preventDefault();
      if (viewer) M._marey_webview_zoom(viewer, -ev.deltaY / 100);
      state.dirty = true;
    };
    canvas.ondblclick = () => { if (viewer) M._marey_webview_frame(viewer); state.dirty = true; };
    window.onkeydown = (ev) => {
      if (ev.key === ' ' && ev.target.tagName !== 'INPUT' && ev.target.tagName !== 'SELECT') {
        ev.preventDefault();
        $('play').onclick();
      }
    };
    const view = $('view');
    view.ondragover = (ev) => { ev.preventDefault(); $('drop').hidden = false; };
    view.ondragleave = () => { $('drop').hidden = true; };
    view.ondrop = (ev) => {
      ev.preventDefault();
      $('drop').hidden = true;
      const list = Array.from((ev.dataTransfer && ev.dataTransfer.files) || []);
      if (list.length) openFiles(list).catch((e) => showError(e.message));
    };
  }

  // The query's settings; a bad value is an error, as a bad option is for `marey`.
  function readQuery() {
    const style = query.get('style');
    if (style != null) {
      state.style = STYLES.indexOf(style);
      if (state.style < 0) throw new Error('style "' + style + '": one of ' + STYLES.join(', '));
    }
    const skinning = query.get('skinning');
    if (skinning != null) {
      state.skinning = SKINNINGS.indexOf(skinning);
      if (state.skinning < 0) throw new Error('skinning "' + skinning + '": one of ' + SKINNINGS.join(', '));
    }
    state.skeleton = query.get('skeleton') === '1';
    const t = query.get('t');
    if (t != null) {
      state.t = Number(t);
      if (!(state.t >= 0)) throw new Error('t "' + t + '": a time in seconds, 0 or more');
      state.playing = false; // a page opened at a time shows that frame
    }
    $('style').value = String(state.style);
    $('skinning').value = String(state.skinning);
    $('skeleton').checked = state.skeleton;
  }

  async function start() {
    if (typeof createMarey !== 'function') throw new Error('marey.js did not load');
    M = await createMarey({ canvas: canvas, print: (s) => console.log(s), printErr: (s) => console.warn(s) });
    wire();
    readQuery();
    const [w, h] = canvasSize();
    canvas.width = w;
    canvas.height = h;
    viewer = withString('#canvas', (p) => M._marey_webview_create(p, w, h));
    if (!viewer || !M._marey_webview_ok(viewer))
      throw new Error(viewer ? M.UTF8ToString(M._marey_webview_message(viewer)) : 'out of memory');
    $('status').textContent = M.UTF8ToString(M._marey_webview_renderer(viewer));
    const model = query.get('model');
    if (model) {
      const [files, main] = await fetchModel(model);
      await load(files, main);
      ready();
    } else {
      $('hint').hidden = false;
      title('no file');
    }
    requestAnimationFrame(frame);
  }

  start().catch((e) => showError(e && e.message ? e.message : String(e)));
})();
