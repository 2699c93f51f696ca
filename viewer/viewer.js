// worldsmith's offline viewer for one environment pack (viewer/PACKING.md).
// A classic script on purpose: a page opened from file:// may neither fetch()
// local files nor import local ES modules, so three.js and the pack's files
// arrive as classic scripts (data/<key>.js calling worldsmith_file) and
// three's modules are imported from blob: URLs. Over http (worldsmith view)
// the pack's own files are fetched instead.
(function () {
  'use strict';

  const stats = { instances: 0, species: {}, triangles: {}, lod: [], lodTiles: {}, drawCalls: 0,
    frameMs: 0, markers: 0, errors: [], timings: {} };
  const api = window.worldsmith = { ready: false, stats, view: {} };
  const $ = id => document.getElementById(id);
  const status = text => { $('status').textContent = text; };

  function report(err) {
    const msg = String(err && err.message || err);
    if (err && err.stack) console.log(err.stack);
    stats.errors.push(msg);
    console.error('worldsmith viewer: ' + msg);
    status('error: ' + msg);
  }
  window.addEventListener('error', e => report(e.message));
  window.addEventListener('unhandledrejection', e => report(e.reason));

  let pack = null;
  window.worldsmith_pack = (manifest, qa) => { pack = { manifest, qa }; };

  // ---- files -------------------------------------------------------------
  const waiting = new Map();
  window.worldsmith_file = (key, b64) => {
    const w = waiting.get(key);
    if (w) { waiting.delete(key); w(b64); }
  };
  function decodeBase64(b64) {
    if (Uint8Array.fromBase64) return Uint8Array.fromBase64(b64);
    const s = atob(b64), a = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
    return a;
  }
  function wrapped(key) {
    return new Promise((resolve, reject) => {
      waiting.set(key, resolve);
      const s = document.createElement('script');
      s.src = 'data/' + key.split('/').map(encodeURIComponent).join('/') + '.js';
      s.onload = () => {
        s.remove();
        if (waiting.delete(key)) reject(new Error(`viewer/data/${key}.js did not call worldsmith_file`));
      };
      s.onerror = () => {
        s.remove(); waiting.delete(key);
        reject(new Error(`cannot read viewer/data/${key}.js; open the pack with "worldsmith view DIR"`));
      };
      document.head.appendChild(s);
    }).then(decodeBase64);
  }
  const overHttp = /^https?:$/.test(location.protocol);
  async function packFile(path) {
    if (!overHttp) return wrapped(path);
    const r = await fetch('../' + path);
    if (!r.ok) throw new Error(`${path}: HTTP ${r.status}`);
    return new Uint8Array(await r.arrayBuffer());
  }
  const exact = a => a.buffer.slice(a.byteOffset, a.byteOffset + a.byteLength);

  // three.js: ES modules rewritten to import each other by blob: URL.
  const MODULES = ['three.core.js', 'three.module.js', 'BufferGeometryUtils.js', 'SkeletonUtils.js',
    'GLTFLoader.js', 'DRACOLoader.js', 'OrbitControls.js'];
  async function loadThree() {
    const decoder = { 'lib/draco_wasm_wrapper.js': wrapped('lib/draco_wasm_wrapper.js'), 'lib/draco_decoder.wasm': wrapped('lib/draco_decoder.wasm') };
    const sources = await Promise.all(MODULES.map(n => wrapped('lib/' + n)));
    stats.timings.libsRead = ms();
    const urls = {}, text = new TextDecoder();
    MODULES.forEach((name, i) => {
      const src = text.decode(sources[i]).replace(/(\bfrom\s*|\bimport\s*)(['"])([^'"\n]+)\2/g, (m, kw, q, spec) => {
        const url = urls[spec === 'three' ? 'three.module.js' : spec.split('/').pop()];
        return url ? kw + q + url + q : m;
      }).replace(/\bimport\.meta\.url\b/g, JSON.stringify(location.href)); // a blob: URL is no base

      urls[name] = URL.createObjectURL(new Blob([src], { type: 'text/javascript' }));
    });
    const [THREE, G, D, O] = await Promise.all(
      ['three.module.js', 'GLTFLoader.js', 'DRACOLoader.js', 'OrbitControls.js'].map(n => import(urls[n])));
    const draco = new D.DRACOLoader();
    // The decoder comes from the wrappers, not from a URL (no fetch on file://).
    draco.setDecoderPath({ js: 'lib/draco_wasm_wrapper.js', wasm: 'lib/draco_decoder.wasm' });
    draco._loadLibrary = (key, type) => decoder[key].then(b => type === 'arraybuffer' ? exact(b) : text.decode(b));
    // One decoder worker per spare core (each compiles its own wasm): on two
    // cores one worker reaches the first frame ~1 s sooner than four.
    draco.setWorkerLimit(Math.max(1, Math.min(4, (navigator.hardwareConcurrency || 2) - 1)));
    draco.preload();
    const gltf = new G.GLTFLoader();
    gltf.setDRACOLoader(draco);
    return { THREE, gltf, OrbitControls: O.OrbitControls };
  }

  // ---- main --------------------------------------------------------------
  let T, scene, renderer, persp, ortho, orbit, topControls, terrainGroup, roadsGroup, waterGroup, instGroup, markerGroup;
  let M, W, H, hmin, hmax, lods = [], frozenLod = null, mode = 'orbit';
  const lodError = {};           // lod -> error_bound_m
  const tiles = new Map();       // "i,j" -> { levels: [Object3D per LOD], box }
  const terrainMaterials = [];
  const ov = {};                 // overlay uniforms, shared by every terrain material

  async function main() {
    if (!pack) throw new Error('viewer/pack.js is missing or did not call worldsmith_pack');
    M = pack.manifest;
    document.title = `${M.world} — worldsmith viewer`;
    $('title').textContent = `${M.world} (${M.size[0]}×${M.size[1]} samples, ${M.spacing_m} m)`;
    W = (M.size[0] - 1) * M.spacing_m; H = (M.size[1] - 1) * M.spacing_m;
    [hmin, hmax] = M.height_range_m || [0, 100];
    const hash = parseHash();
    if (hash.ui === '0') document.body.classList.add('noui');

    // Read the coarsest LOD while three.js loads; it is drawn first, alone.
    const terrain = (M.meshes && M.meshes.terrain || []).slice().sort((a, b) => b.lod - a.lod);
    lods = terrain.map(t => t.lod).sort((a, b) => a - b);
    const reads = new Map();
    const read = path => {
      if (!reads.has(path)) reads.set(path, packFile(path).then(b => { stats.timings[path + ' read'] = ms(); return b; }));
      return reads.get(path);
    };
    if (terrain.length) read(terrain[0].path).catch(() => {});
    status('loading three.js…');
    const lib = await loadThree();
    T = lib.THREE;
    stats.timings.three = ms();
    setupScene(lib);
    applyHash(hash);

    for (const t of terrain) $('lod').add(new Option(`LOD ${t.lod} only (±${t.error_bound_m} m)`, t.lod));
    if (hash.lod !== undefined) { frozenLod = +hash.lod; $('lod').value = hash.lod; }
    for (const t of terrain) lodError[t.lod] = t.error_bound_m;

    // Coarsest LOD first and drawn at once; then everything else.
    const jobs = [];
    const load = (path, what, add) => {
      const p = read(path).then(parse).then(g => { stats.timings[path + ' parsed'] = ms(); add(g, path); requestRender(); })
        .catch(e => report(`${path} (${what}): ${e.message || e}`));
      jobs.push(p);
      return p;
    };
    if (terrain.length) {
      await load(terrain[0].path, 'terrain LOD ' + terrain[0].lod, (g, p) => addTerrain(g, p, terrain[0].lod));
      await nextFrame();
      stats.timings.firstFrame = ms();
      hideSplash(); // the preview stood in until the first 3D frame
    }
    if (M.meshes && M.meshes.roads) load(M.meshes.roads, 'roads', (g, p) => addPlain(g, p, roadsGroup));
    if (M.meshes && M.meshes.bridges) load(M.meshes.bridges, 'bridges', (g, p) => addPlain(g, p, roadsGroup));
    for (const p of waterPaths()) load(p, 'water', (g, p) => addPlain(g, p, waterGroup));
    const inst = M.scatter && M.scatter.files && M.scatter.files.glb;
    if (inst) load(inst, 'instances', addInstances);
    for (const t of terrain.slice(1)) load(t.path, 'terrain LOD ' + t.lod, (g, p) => addTerrain(g, p, t.lod));
    setupOverlays(hash.overlay);
    setupMarkers();
    await Promise.all(jobs);
    hideSplash();

    if (hash.x !== undefined && hash.camera !== 'top') applyHash(hash); // now with the terrain's height
    await nextFrame();
    stats.timings.ready = ms();
    api.ready = true;
    status(stats.errors.length ? `${stats.errors.length} error(s): ${stats.errors[0]}`
      : `ready in ${(stats.timings.ready / 1000).toFixed(2)} s`);
  }
  const ms = () => Math.round(performance.now()); // since navigation started
  const hideSplash = () => { if ($('splash')) $('splash').remove(); };
  const splash = document.querySelector('#splash img');
  if (splash) {
    if (splash.complete) stats.timings.preview = ms();
    else splash.addEventListener('load', () => { stats.timings.preview = ms(); });
  }

  let loader = null;
  function parse(bytes) {
    return new Promise((resolve, reject) => loader.parse(exact(bytes), '', resolve,
      e => reject(new Error(e && (e.message || e.error && (e.error.message || e.error)) || String(e)))));
  }

  function waterPaths() {
    const w = M.meshes && M.meshes.water;
    if (!w) return [];
    return (Array.isArray(w) ? w : [w]).map(x => typeof x === 'string' ? x : x.path).filter(Boolean);
  }

  function triangles(obj) {
    let n = 0;
    obj.traverse(o => {
      if (o.isMesh) n += (o.geometry.index ? o.geometry.index.count : o.geometry.attributes.position.count) / 3;
    });
    return n;
  }

  function addTerrain(g, path, lod) {
    g.scene.updateMatrixWorld(true);
    stats.triangles[path] = triangles(g.scene);
    g.scene.traverse(o => {
      if (!o.isMesh) return;
      let n = o, m = null;
      while (n && !(m = /Tile_x(\d+)_y(\d+)/.exec(n.name))) n = n.parent;
      const key = m ? `${m[1]},${m[2]}` : o.uuid;
      if (!tiles.has(key)) tiles.set(key, { levels: [], box: new T.Box3() });
      const tile = tiles.get(key);
      (tile.levels[lod] = tile.levels[lod] || []).push(o);
      tile.box.union(new T.Box3().setFromObject(o));
      o.userData.terrain = true;
      patchTerrainMaterial(o.material);
    });
    terrainGroup.add(g.scene);
  }

  function addPlain(g, path, group) {
    stats.triangles[path] = triangles(g.scene);
    group.add(g.scene);
  }

  // Each species' InstancedMesh is split into square chunks of the world, so
  // that chunks too far to see (their instance's bounding radius under 1.5
  // pixels) are not drawn; "all instances" in the panel draws every one.
  const chunks = [];
  let cullAll = true;
  function addInstances(g, path) {
    g.scene.updateMatrixWorld(true);
    const meshes = [];
    g.scene.traverse(o => { if (o.isMesh) meshes.push(o); });
    let base = 0;
    for (const o of meshes) {
      const idx = o.geometry.index;
      base += (idx ? idx.count : o.geometry.attributes.position.count) / 3;
      let n = o;
      while (n.parent && n.parent !== g.scene && !n.name) n = n.parent;
      const name = (n.userData && n.userData.species) || n.name || o.name;
      const count = o.isInstancedMesh ? o.count : 1;
      stats.species[name] = (stats.species[name] || 0) + count;
      stats.instances += count;
      if (o.isInstancedMesh) chunk(o, name); else instGroup.add(o);
    }
    stats.triangles[path] = base;
  }
  function chunk(mesh, name) {
    const cell = 256, nx = Math.max(1, Math.ceil(W / cell));
    const m = new T.Matrix4(), p = new T.Vector3(), buckets = new Map();
    let scale = 0;
    for (let i = 0; i < mesh.count; i++) {
      mesh.getMatrixAt(i, m);
      scale = Math.max(scale, m.getMaxScaleOnAxis());
      p.setFromMatrixPosition(m).applyMatrix4(mesh.matrixWorld);
      const key = Math.min(nx - 1, Math.max(0, Math.floor(p.x / cell))) + nx * Math.max(0, Math.floor(-p.z / cell));
      if (!buckets.has(key)) buckets.set(key, []);
      buckets.get(key).push(i);
    }
    mesh.geometry.computeBoundingSphere();
    const radius = mesh.geometry.boundingSphere.radius * scale * mesh.matrixWorld.getMaxScaleOnAxis();
    for (const ids of buckets.values()) {
      const im = new T.InstancedMesh(mesh.geometry, mesh.material, ids.length);
      ids.forEach((id, k) => { mesh.getMatrixAt(id, m); im.setMatrixAt(k, m); });
      im.name = name;
      im.matrixAutoUpdate = false;
      im.matrix.copy(mesh.matrixWorld);
      im.updateMatrixWorld(true);
      im.computeBoundingSphere();
      im.computeBoundingBox();
      im.userData = { radius, box: im.boundingBox.clone().applyMatrix4(im.matrixWorld) };
      chunks.push(im);
      instGroup.add(im);
    }
  }
  function cullInstances(cam) {
    const px = renderer.domElement.clientHeight || innerHeight;
    let drawn = 0;
    for (const c of chunks) {
      const mpp = cam.isOrthographicCamera ? (cam.top - cam.bottom) / cam.zoom / px
        : Math.max(1e-3, c.userData.box.distanceToPoint(cam.position)) * 2 * Math.tan(T.MathUtils.degToRad(cam.fov / 2)) / px;
      c.visible = !cullAll || c.userData.radius >= 1.5 * mpp;
      if (c.visible) drawn += c.count;
    }
    stats.instancesDrawn = drawn;
  }

  // ---- scene, cameras, controls -------------------------------------------
  let rafPending = false;
  const frameWaiters = [];
  function requestRender() {
    if (!rafPending && renderer) { rafPending = true; requestAnimationFrame(frame); }
  }
  const nextFrame = () => new Promise(r => { frameWaiters.push(r); requestRender(); });

  function setupScene(l) {
    loader = l.gltf;
    const canvas = $('view');
    // Software GL (SwiftShader, llvmpipe) draws without multisampling at one
    // pixel per CSS pixel: a frame costs a fraction of the time.
    const gpu = glRenderer(), soft = /swiftshader|llvmpipe|software/i.test(gpu);
    renderer = new T.WebGLRenderer({ canvas, antialias: !soft });
    renderer.setPixelRatio(soft ? 1 : Math.min(window.devicePixelRatio || 1, 2));
    api.view.gl = { renderer: gpu, software: soft };
    renderer.setSize(innerWidth, innerHeight, false);
    Object.assign(ov, { ovMap: { value: null }, ovOn: { value: 0 }, ovRamp: { value: 0 },
      ovOpacity: { value: +$('opacity').value }, ovRange: { value: new T.Vector2(0, 1) } });
    scene = new T.Scene();
    scene.background = new T.Color(0x9bb8d3);
    scene.add(new T.HemisphereLight(0xe8eeff, 0x5a5040, 1.3));
    const sun = new T.DirectionalLight(0xfff4e0, 2.2);
    sun.position.set(-1, 1.6, -1); // from the north-west, like the preview's hillshade
    scene.add(sun);
    [terrainGroup, roadsGroup, waterGroup, instGroup, markerGroup] =
      ['terrain', 'roads', 'water', 'instances', 'markers'].map(name => scene.add(Object.assign(new T.Group(), { name })).getObjectByName(name));
    const diag = Math.hypot(W, H, hmax - hmin);
    persp = new T.PerspectiveCamera(50, innerWidth / innerHeight, 0.5, diag * 6);
    ortho = new T.OrthographicCamera(-1, 1, 1, -1, 1, (hmax - hmin) + 4000);
    ortho.up.set(0, 0, -1); // north up on screen
    orbit = new l.OrbitControls(persp, canvas);
    orbit.maxPolarAngle = Math.PI * 0.495;
    orbit.addEventListener('change', requestRender);
    topControls = new l.OrbitControls(ortho, canvas);
    topControls.enableRotate = false;
    topControls.addEventListener('change', requestRender);
    frameTop();
    addEventListener('resize', () => {
      renderer.setSize(innerWidth, innerHeight, false);
      persp.aspect = innerWidth / innerHeight; persp.updateProjectionMatrix();
      frameTop(true);
      requestRender();
    });
    setupFly(canvas);
    setupUi();
  }

  function glRenderer() {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (!gl) return '';
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    const name = String(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
    const lose = gl.getExtension('WEBGL_lose_context');
    if (lose) lose.loseContext();
    return name;
  }

  function frameTop(keepView) {
    const a = innerWidth / innerHeight;
    let hw = W / 2, hh = H / 2;
    if (hw / hh > a) hh = hw / a; else hw = hh * a;
    Object.assign(ortho, { left: -hw, right: hw, top: hh, bottom: -hh });
    ortho.updateProjectionMatrix();
    if (keepView) return;
    ortho.zoom = 1;
    ortho.position.set(W / 2, hmax + 1000, -H / 2);
    topControls.target.set(W / 2, 0, -H / 2);
    ortho.lookAt(topControls.target);
    topControls.update();
  }

  function setMode(m) {
    if (m === mode) return;
    if (mode === 'fly' && m === 'orbit') {
      const dir = persp.getWorldDirection(new T.Vector3());
      orbit.target.copy(persp.position).addScaledVector(dir, Math.max(50, persp.position.y - groundHeight(persp.position.x, persp.position.z)));
    }
    if (m === 'fly') fly.fromCamera();
    mode = m;
    orbit.enabled = m === 'orbit';
    topControls.enabled = m === 'top';
    if (m === 'orbit') orbit.update();
    for (const b of document.querySelectorAll('[data-camera]')) b.classList.toggle('on', b.dataset.camera === m);
    requestRender();
  }
  const camera = () => mode === 'top' ? ortho : persp;

  let downRay = null;
  function groundHeight(x, z) {
    downRay = downRay || new T.Raycaster();
    downRay.set(new T.Vector3(x, hmax + 100, z), new T.Vector3(0, -1, 0));
    const drawn = [];
    terrainGroup.traverseVisible(o => { if (o.isMesh) drawn.push(o); });
    const hit = downRay.intersectObjects(drawn, false)[0];
    return hit ? hit.point.y : (hmin + hmax) / 2;
  }

  // Fly camera: drag to look, WASD to move, Q/E down/up.
  const fly = { keys: new Set(), yaw: 0, pitch: 0, last: 0,
    fromCamera() {
      const e = new T.Euler().setFromQuaternion(persp.quaternion, 'YXZ');
      fly.yaw = e.y; fly.pitch = e.x;
    } };
  function setupFly(canvas) {
    let drag = null;
    canvas.addEventListener('pointerdown', e => { if (mode === 'fly') drag = { x: e.clientX, y: e.clientY }; });
    addEventListener('pointerup', () => { drag = null; });
    addEventListener('pointermove', e => {
      if (!drag || mode !== 'fly') return;
      fly.yaw -= (e.clientX - drag.x) * 0.004;
      fly.pitch = Math.max(-1.5, Math.min(1.5, fly.pitch - (e.clientY - drag.y) * 0.004));
      drag = { x: e.clientX, y: e.clientY };
      requestRender();
    });
    addEventListener('keydown', e => {
      if (mode !== 'fly' || e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
      fly.keys.add(e.code); fly.shift = e.shiftKey; fly.last = 0; requestRender();
    });
    addEventListener('keyup', e => { fly.keys.delete(e.code); fly.shift = e.shiftKey; });
    addEventListener('blur', () => fly.keys.clear());
  }
  function flyStep(now) {
    persp.quaternion.setFromEuler(new T.Euler(fly.pitch, fly.yaw, 0, 'YXZ'));
    if (!fly.keys.size) return false;
    const dt = fly.last ? Math.min(0.25, (now - fly.last) / 1000) : 1 / 60;
    fly.last = now;
    const above = Math.max(5, persp.position.y - groundHeight(persp.position.x, persp.position.z));
    const v = Math.min(2000, above * 1.5 + 10) * (fly.shift ? 4 : 1) * dt;
    const fwd = persp.getWorldDirection(new T.Vector3());
    const right = new T.Vector3().crossVectors(fwd, new T.Vector3(0, 1, 0)).normalize();
    const k = fly.keys, d = new T.Vector3();
    if (k.has('KeyW') || k.has('ArrowUp')) d.add(fwd);
    if (k.has('KeyS') || k.has('ArrowDown')) d.sub(fwd);
    if (k.has('KeyD') || k.has('ArrowRight')) d.add(right);
    if (k.has('KeyA') || k.has('ArrowLeft')) d.sub(right);
    if (k.has('KeyE')) d.y += 1;
    if (k.has('KeyQ')) d.y -= 1;
    persp.position.addScaledVector(d, v);
    return true;
  }

  // ---- frame ---------------------------------------------------------------
  function frame(now) {
    rafPending = false;
    let again = false;
    if (mode === 'fly') again = flyStep(now);
    const cam = camera();
    cam.updateMatrixWorld();
    selectLods(cam);
    cullInstances(cam);
    const t = performance.now();
    renderer.render(scene, cam);
    stats.drawCalls = renderer.info.render.calls;
    stats.renderedTriangles = renderer.info.render.triangles;
    updateHud(cam);
    // The next animation frame starts once this one is through: frame time,
    // and "drawn" for whoever waits on it.
    const waiters = frameWaiters.splice(0);
    requestAnimationFrame(() => {
      stats.frameMs = +(performance.now() - t).toFixed(1);
      for (const r of waiters) r();
    });
    if (again) requestRender();
  }

  // Per tile: the coarsest LOD whose error stays under 2 px at the tile's
  // nearest point, or the frozen one; the nearest loaded level stands in.
  function selectLods(cam) {
    const frustum = new T.Frustum().setFromProjectionMatrix(
      new T.Matrix4().multiplyMatrices(cam.projectionMatrix, cam.matrixWorldInverse));
    const px = renderer.domElement.clientHeight || innerHeight;
    const counts = {};
    for (const tile of tiles.values()) {
      let want = frozenLod;
      if (want === null) {
        const mpp = cam.isOrthographicCamera ? (cam.top - cam.bottom) / cam.zoom / px
          : Math.max(1e-3, tile.box.distanceToPoint(cam.position)) * 2 * Math.tan(T.MathUtils.degToRad(cam.fov / 2)) / px;
        want = lods[0];
        for (const l of lods) if (lodError[l] <= 2 * mpp) want = l;
      }
      let best = null;
      for (let l = 0; l < tile.levels.length; l++)
        if (tile.levels[l] && (best === null || Math.abs(l - want) < Math.abs(best - want))) best = l;
      tile.levels.forEach((objs, l) => objs && objs.forEach(o => { o.visible = l === best; }));
      if (best !== null && frustum.intersectsBox(tile.box)) counts[best] = (counts[best] || 0) + 1;
    }
    stats.lodTiles = counts;
    stats.lod = Object.keys(counts).map(Number).sort((a, b) => a - b);
  }

  // ---- HUD: compass, scale bar, minimap, stats ------------------------------
  function target() { return mode === 'top' ? topControls.target : mode === 'orbit' ? orbit.target
    : persp.position.clone().addScaledVector(persp.getWorldDirection(new T.Vector3()), 100); }

  // Where a glTF-axes point is drawn now, in CSS pixels (for scripts and tests).
  api.screenOf = p => toScreen(new T.Vector3().fromArray(p), camera());
  function toScreen(v, cam) {
    const p = v.clone().project(cam);
    return { x: (p.x + 1) / 2 * innerWidth, y: (1 - p.y) / 2 * innerHeight };
  }

  function updateHud(cam) {
    const tg = target().clone();
    // North arrow: the screen direction of world north (glTF -Z) at the target.
    const a = toScreen(tg, cam), b = toScreen(tg.clone().add(new T.Vector3(0, 0, -10)), cam);
    const angle = Math.atan2(b.x - a.x, a.y - b.y) * 180 / Math.PI;
    $('needle').setAttribute('transform', `rotate(${angle.toFixed(1)})`);
    // Scale bar: metres per pixel at the target.
    const mpp = cam.isOrthographicCamera ? (cam.top - cam.bottom) / cam.zoom / innerHeight
      : cam.position.distanceTo(tg) * 2 * Math.tan(T.MathUtils.degToRad(cam.fov / 2)) / innerHeight;
    const raw = mpp * 120, p10 = Math.pow(10, Math.floor(Math.log10(raw)));
    const len = [5, 2, 1].map(k => k * p10).find(v => v <= raw) || p10;
    $('scalebar-bar').style.width = (len / mpp).toFixed(0) + 'px';
    $('scalebar-label').textContent = len >= 1000 ? `${len / 1000} km` : `${+len.toPrecision(3)} m`;
    // Minimap (north up): the target's place.
    const dot = $('minimap-dot').style;
    dot.left = (100 * tg.x / W).toFixed(2) + '%';
    dot.top = (100 * (1 + tg.z / H)).toFixed(2) + '%';
    // World rectangle on screen (for the top view and tests).
    const c0 = toScreen(new T.Vector3(0, 0, -H), cam), c1 = toScreen(new T.Vector3(W, 0, 0), cam);
    api.view = Object.assign(api.view, { mode, worldRect: mode === 'top' ? { x0: c0.x, y0: c0.y, x1: c1.x, y1: c1.y } : null,
      target: { x: tg.x, y: -tg.z, z: tg.y }, metresPerPixel: mpp, northAngleDeg: angle });
    updateStats();
  }

  function updateStats() {
    const rows = [];
    const sec = t => rows.push(`<tr><th colspan="2">${t}</th></tr>`);
    const row = (k, v) => rows.push(`<tr><td>${k}</td><td>${v}</td></tr>`);
    sec('Terrain triangles');
    for (const t of (M.meshes.terrain || []).slice().sort((a, b) => a.lod - b.lod))
      row(`LOD ${t.lod}${stats.lodTiles[t.lod] ? ` (${stats.lodTiles[t.lod]} tiles)` : ''}`,
        stats.triangles[t.path] === undefined ? '…' : stats.triangles[t.path].toLocaleString('en'));
    if (M.meshes.roads) row('roads', (stats.triangles[M.meshes.roads] || 0).toLocaleString('en'));
    sec('Instances');
    for (const [k, v] of Object.entries(stats.species)) row(k, v.toLocaleString('en'));
    row('total', stats.instances.toLocaleString('en'));
    row('drawn now', (stats.instancesDrawn || 0).toLocaleString('en'));
    sec('Frame');
    row('draw calls', stats.drawCalls);
    row('triangles drawn', (stats.renderedTriangles || 0).toLocaleString('en'));
    row('frame time', stats.frameMs + ' ms');
    row('QA findings', stats.markers);
    $('stats').innerHTML = rows.join('');
  }

  // ---- panel ---------------------------------------------------------------
  function setupUi() {
    for (const b of document.querySelectorAll('[data-camera]'))
      b.addEventListener('click', () => setMode(b.dataset.camera));
    $('lod').addEventListener('change', e => {
      frozenLod = e.target.value === 'auto' ? null : +e.target.value; requestRender();
    });
    const toggle = (id, grp) => $(id).addEventListener('change', e => { grp().visible = e.target.checked; requestRender(); });
    toggle('show-roads', () => roadsGroup);
    toggle('show-water', () => waterGroup);
    toggle('show-instances', () => instGroup);
    toggle('show-qa', () => markerGroup);
    $('all-instances').addEventListener('change', e => { cullAll = !e.target.checked; requestRender(); });
    $('opacity').addEventListener('input', e => { ov.ovOpacity.value = +e.target.value; requestRender(); });
    const mm = $('minimap');
    mm.style.height = (200 * H / W).toFixed(0) + 'px';
    mm.addEventListener('click', e => {
      const r = mm.getBoundingClientRect();
      const x = (e.clientX - r.left) / r.width * W, z = ((e.clientY - r.top) / r.height - 1) * H;
      focus(x, z, null);
    });
    addEventListener('hashchange', () => applyHash(parseHash()));
    mode = null;
    setMode('orbit');
  }

  // Moves the orbit (or top) view to glTF (x, z), keeping the distance.
  function focus(x, z, dist) {
    const y = groundHeight(x, z);
    if (mode === 'top') { topControls.target.set(x, 0, z); ortho.position.set(x, ortho.position.y, z); topControls.update(); }
    else {
      if (mode === 'fly') setMode('orbit');
      const off = persp.position.clone().sub(orbit.target);
      if (dist) off.setLength(dist);
      orbit.target.set(x, y, z);
      persp.position.copy(orbit.target).add(off);
      orbit.update();
    }
    requestRender();
  }

  // ---- URL hash: camera=orbit|fly|top, x, y (world metres, east and north),
  // dist (m), az (compass degrees the camera looks towards), el (degrees
  // above the horizon), lod (frozen LOD), overlay (layer or mask name), ui=0.
  function parseHash() {
    const h = {};
    for (const [k, v] of new URLSearchParams(location.hash.slice(1))) h[k] = v;
    return h;
  }
  function applyHash(h) {
    if (!persp) return;
    const x = h.x !== undefined ? +h.x : W / 2, z = h.y !== undefined ? -h.y : -H / 2;
    const dist = h.dist !== undefined ? +h.dist : h.x !== undefined ? 400 : Math.hypot(W, H) * 0.9;
    const az = T.MathUtils.degToRad(h.az !== undefined ? +h.az : 0);
    const el = T.MathUtils.degToRad(h.el !== undefined ? +h.el : 35);
    const y = h.z !== undefined ? +h.z : tiles.size ? groundHeight(x, z) : (hmin + hmax) / 2;
    orbit.target.set(x, y, z);
    // Looking towards azimuth az (0 = north = -Z, 90 = east = +X).
    const look = new T.Vector3(Math.sin(az) * Math.cos(el), -Math.sin(el), -Math.cos(az) * Math.cos(el));
    persp.position.copy(orbit.target).addScaledVector(look, -dist);
    if (tiles.size) persp.position.y = Math.max(persp.position.y, groundHeight(persp.position.x, persp.position.z) + 2);
    persp.lookAt(orbit.target);
    orbit.update();
    if (h.camera === 'top') {
      frameTop();
      if (h.x !== undefined) { topControls.target.set(x, 0, z); ortho.position.set(x, hmax + 1000, z); topControls.update(); }
    }
    setMode(h.camera === 'top' || h.camera === 'fly' ? h.camera : 'orbit');
    if (h.lod !== undefined && lods.length) { frozenLod = +h.lod; $('lod').value = h.lod; }
    if (h.overlay !== undefined && overlays.length) selectOverlay(h.overlay);
    requestRender();
  }

  // ---- overlays draped on the terrain ----------------------------------------
  let overlays = [];
  function setupOverlays(initial) {
    overlays = (M.files || []).map(f => f.path)
      .filter(p => /^landscape\/(layers|masks)\/[^/]+\.png$/.test(p) && !/_x\d+_y\d+\.png$/.test(p))
      .map(p => ({ path: p, name: p.split('/').pop().replace(/\.png$/, ''), mask: p.includes('/masks/') }));
    for (const o of overlays) $('overlay').add(new Option(`${o.mask ? 'mask' : 'layer'}: ${o.name}`, o.name));
    $('overlay').addEventListener('change', e => selectOverlay(e.target.value));
    if (initial) selectOverlay(initial);
  }
  const overlayCache = new Map();
  async function selectOverlay(name) {
    $('overlay').value = name;
    const o = overlays.find(x => x.name === name);
    api.view.overlay = null;
    if (!o) { ov.ovOn.value = 0; $('legend').textContent = ''; requestRender(); return; }
    $('legend').textContent = 'loading…';
    try {
      if (!overlayCache.has(name)) overlayCache.set(name, loadOverlay(o));
      const tex = await overlayCache.get(name);
      if ($('overlay').value !== name) return;
      ov.ovMap.value = tex;
      ov.ovRamp.value = o.mask ? 1 : 0;
      ov.ovRange.value.set(o.mask ? tex.userData.min : 0, o.mask ? tex.userData.max : 1);
      ov.ovOn.value = 1;
      const info = (M.masks || []).find(m => m.path === o.path);
      $('legend').textContent = o.mask
        ? `${info ? info.meaning + '; ' + info.encoding : ''} (colours span the file's values ${tex.userData.min.toFixed(3)}…${tex.userData.max.toFixed(3)} of 1, dark blue → red → yellow)`
        : 'paint-layer weight 0…1 as pink';
    } catch (e) { report(`${o.path} (overlay): ${e.message || e}`); $('legend').textContent = 'failed'; return; }
    await nextFrame();
    if ($('overlay').value === name) api.view.overlay = name; // drawn
  }
  async function loadOverlay(o) {
    const bytes = await packFile(o.path);
    const bmp = await createImageBitmap(new Blob([bytes], { type: 'image/png' }),
      { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
    const c = new OffscreenCanvas(bmp.width, bmp.height).getContext('2d');
    c.drawImage(bmp, 0, 0);
    const px = c.getImageData(0, 0, bmp.width, bmp.height).data;
    let lo = 255, hi = 0;
    for (let i = 0; i < px.length; i += 4) { const v = px[i]; if (v < lo) lo = v; if (v > hi) hi = v; }
    const tex = new T.Texture(bmp);
    tex.flipY = false; // like glTF: v = 0 is the image's first (north) row
    tex.colorSpace = T.NoColorSpace;
    tex.needsUpdate = true;
    tex.userData = { min: lo / 255, max: Math.max(hi, lo + 1) / 255 };
    return tex;
  }
  function patchTerrainMaterial(mat) {
    if (terrainMaterials.includes(mat)) return;
    terrainMaterials.push(mat);
    mat.onBeforeCompile = sh => {
      Object.assign(sh.uniforms, ov);
      sh.fragmentShader = sh.fragmentShader
        .replace('#include <common>', `#include <common>
uniform sampler2D ovMap; uniform float ovOn, ovRamp, ovOpacity; uniform vec2 ovRange;
vec3 ovColor(float t) {
  return t < 0.5 ? mix(vec3(0.05, 0.05, 0.35), vec3(0.85, 0.15, 0.15), 2.0 * t)
                 : mix(vec3(0.85, 0.15, 0.15), vec3(1.0, 0.95, 0.4), 2.0 * t - 1.0);
}`)
        .replace('#include <map_fragment>', `#include <map_fragment>
#ifdef USE_MAP
  if (ovOn > 0.5) {
    float v = clamp((texture2D(ovMap, vMapUv).r - ovRange.x) / max(ovRange.y - ovRange.x, 1e-6), 0.0, 1.0);
    vec3 c = ovRamp > 0.5 ? ovColor(v) : vec3(1.0, 0.15, 0.55);
    diffuseColor.rgb = mix(diffuseColor.rgb, c, ovRamp > 0.5 ? ovOpacity : v * ovOpacity);
  }
#endif`);
    };
    mat.needsUpdate = true;
  }

  // ---- QA findings as markers --------------------------------------------------
  let findings = [];
  function setupMarkers() {
    const qa = pack.qa;
    for (const f of (qa && qa.files) || []) {
      const add = (c, mesh) => {
        for (const x of c.findings || [])
          if (x.position) findings.push({ file: f.path, mesh, check: c.name, severity: c.severity, summary: c.summary, ...x });
      };
      (f.file_checks || []).forEach(c => add(c, null));
      for (const p of f.primitives || []) (p.checks || []).forEach(c => add(c, p.name));
    }
    const colors = { error: '#e22', warning: '#f90', info: '#39f' };
    const mats = {};
    for (const [sev, col] of Object.entries(colors)) {
      const cv = document.createElement('canvas'); cv.width = cv.height = 32;
      const g = cv.getContext('2d');
      g.fillStyle = col; g.strokeStyle = '#fff'; g.lineWidth = 4;
      g.beginPath(); g.arc(16, 16, 12, 0, Math.PI * 2); g.fill(); g.stroke();
      mats[sev] = new T.SpriteMaterial({ map: new T.CanvasTexture(cv), depthTest: false, sizeAttenuation: false });
    }
    for (const f of findings) {
      const s = new T.Sprite(mats[f.severity] || mats.error);
      s.position.fromArray(f.position);
      s.scale.setScalar(0.03);
      s.renderOrder = 10;
      s.userData.finding = f;
      markerGroup.add(s);
      if (f.to) {
        const g = new T.BufferGeometry().setFromPoints([s.position, new T.Vector3().fromArray(f.to)]);
        markerGroup.add(new T.Line(g, new T.LineBasicMaterial({ color: colors[f.severity] || colors.error, depthTest: false })));
      }
    }
    stats.markers = findings.length;
    $('view').addEventListener('pointerdown', pickStart);
  }
  let pickAt = null;
  function pickStart(e) { pickAt = { x: e.clientX, y: e.clientY }; }
  addEventListener('pointerup', e => {
    if (!pickAt || Math.hypot(e.clientX - pickAt.x, e.clientY - pickAt.y) > 4 || !findings.length) { pickAt = null; return; }
    pickAt = null;
    const ray = new T.Raycaster();
    ray.setFromCamera(new T.Vector2(e.clientX / innerWidth * 2 - 1, 1 - e.clientY / innerHeight * 2), camera());
    const hit = ray.intersectObjects(markerGroup.children.filter(o => o.isSprite && markerGroup.visible));
    const box = $('finding');
    if (!hit.length) { box.classList.add('hidden'); return; }
    const f = hit[0].object.userData.finding;
    const p = f.position;
    box.textContent = `${f.severity} · ${f.check}\n${f.file}${f.mesh ? ' · mesh ' + f.mesh : ''}\n${f.summary}\n` +
      `value: ${f.value}\nelements: ${JSON.stringify(f.elements)}\n` +
      `at x ${p[0].toFixed(2)} m east, y ${(-p[2]).toFixed(2)} m north, z ${p[1].toFixed(2)} m` +
      (f.to ? `\nto x ${f.to[0].toFixed(2)}, y ${(-f.to[2]).toFixed(2)}, z ${f.to[1].toFixed(2)}` : '');
    box.classList.remove('hidden');
  });

  document.addEventListener('DOMContentLoaded', () => main().catch(e => {
    report(e);
    hideSplash();
    api.ready = true; // finished, with errors
  }));
})();
