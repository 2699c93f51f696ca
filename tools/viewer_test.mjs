// Opens a pack's offline viewer (PACKDIR/viewer/index.html, from file://, no
// server, no extra browser permissions) in headless Chromium with software GL
// and checks it:
//   node tools/viewer_test.mjs PACKDIR [--shots DIR] [--http | --view WORLDSMITH]
// (--http: the same checks with the pack served on localhost by a server in
// this script; --view: served by `WORLDSMITH view PACKDIR`, the URL it prints;
// over http the viewer fetches the pack's files directly).
// - `worldsmith.ready` is reached with no page error, console error or
//   failed request, and how long it took is printed;
// - its stats equal the manifest: instances (total and per species, also
//   against scatter/instances.json), triangles per terrain LOD, roads, QA markers;
// - a straight-down screenshot matches preview/preview.png's colours on a
//   coarse grid far better than the preview mirrored or rotated does (so a
//   mirrored, rotated, white or black world fails);
// - a low camera draws LOD 0 near it and instances; overlays load.
// Exit status 0 when every check passes, 1 otherwise. CHROMIUM overrides the
// browser (default /usr/bin/chromium); VIEWER_MAX_SECONDS the limit to ready
// (default 30; the target is 10).
import fs from 'node:fs';
import path from 'node:path';
import http from 'node:http';
import { pathToFileURL } from 'node:url';
import { spawn } from 'node:child_process';
import puppeteer from 'puppeteer-core';

const args = process.argv.slice(2);
const shotsAt = args.indexOf('--shots');
const shots = shotsAt >= 0 ? args.splice(shotsAt, 2)[1] : null;
const httpAt = args.indexOf('--http');
const overHttp = httpAt >= 0 && args.splice(httpAt, 1).length > 0;
const viewAt = args.indexOf('--view');
const viewBinary = viewAt >= 0 ? args.splice(viewAt, 2)[1] : null;
const pack = args[0];
if (!pack) { console.error('usage: node tools/viewer_test.mjs PACKDIR [--shots DIR] [--http | --view WORLDSMITH]'); process.exit(2); }
const maxSeconds = +(process.env.VIEWER_MAX_SECONDS || 30);
const GRID = 16;

const failures = [];
const check = (ok, what) => { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) failures.push(what); return ok; };

const index = path.resolve(pack, 'viewer', 'index.html');
if (!fs.existsSync(index)) { console.error(`FAIL no ${index} (node tools/pack_viewer.mjs PACKDIR writes one)`); process.exit(1); }
const manifest = JSON.parse(fs.readFileSync(path.join(pack, 'manifest.json'), 'utf8'));
let url = pathToFileURL(index).href, server = null, viewer = null;
if (viewBinary) {
  viewer = spawn(viewBinary, ['view', pack], { stdio: ['ignore', 'pipe', 'inherit'] });
  url = await new Promise((resolve, reject) => {
    let out = '';
    viewer.stdout.on('data', d => { out += d; if (out.includes('\n')) resolve(out.split('\n')[0].trim()); });
    viewer.on('exit', code => reject(new Error(`${viewBinary} view exited with ${code} before printing its URL`)));
  });
  if (!check(/^http:\/\/127\.0\.0\.1:\d+\/viewer\/index\.html$/.test(url), `worldsmith view prints its URL (${url})`)) process.exit(1);
} else if (overHttp) {
  // A static server of the pack directory, like `worldsmith view`.
  const types = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.json': 'application/json',
    '.png': 'image/png', '.glb': 'model/gltf-binary', '.wasm': 'application/wasm' };
  const root = path.resolve(pack);
  server = http.createServer((req, res) => {
    const file = path.join(root, decodeURIComponent(new URL(req.url, 'http://x').pathname));
    if (!file.startsWith(root + path.sep) || !fs.existsSync(file) || !fs.statSync(file).isFile()) { res.writeHead(404); res.end(); return; }
    res.writeHead(200, { 'Content-Type': types[path.extname(file)] || 'application/octet-stream' });
    fs.createReadStream(file).pipe(res);
  });
  await new Promise(r => server.listen(0, '127.0.0.1', r));
  url = `http://127.0.0.1:${server.address().port}/viewer/index.html`;
}
console.log(`     ${url}`);

const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-sandbox', '--disable-gpu-sandbox'],
});

// Opens the viewer at `hash`, waits for ready; returns the page, its stats
// and the seconds it took. Page errors, console errors and failed requests
// fail the test.
async function open(hash, width, height) {
  const page = await browser.newPage();
  await page.setViewport({ width, height });
  const problems = [];
  page.on('pageerror', e => problems.push(`page error: ${e.message}`));
  page.on('console', m => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('requestfailed', r => problems.push(`request failed: ${r.url()} ${r.failure() && r.failure().errorText}`));
  const t = Date.now();
  await page.goto(url + hash);
  let ready = true;
  await page.waitForFunction('window.worldsmith && window.worldsmith.ready', { timeout: maxSeconds * 1000, polling: 50 })
    .catch(() => { ready = false; });
  const seconds = (Date.now() - t) / 1000;
  const stats = await page.evaluate('window.worldsmith && window.worldsmith.stats').catch(() => null);
  const view = await page.evaluate('window.worldsmith && window.worldsmith.view').catch(() => null);
  check(ready, `${hash || 'default view'}: ready within ${maxSeconds} s` + (ready ? ` (${seconds.toFixed(2)} s)` : ''));
  check(problems.length === 0, `${hash || 'default view'}: no page or console errors` +
    (problems.length ? ':\n      ' + problems.join('\n      ') : ''));
  check(stats && stats.errors.length === 0, `${hash || 'default view'}: worldsmith.stats.errors empty` +
    (stats && stats.errors.length ? ': ' + stats.errors.join('; ') : ''));
  return { page, stats: stats || { triangles: {}, species: {}, errors: [] }, view, seconds, ready };
}

// Mean colour per cell of a GRID x GRID grid over an image (PNG bytes),
// optionally cropped to a rectangle in pixels; decoded in the browser.
async function grid(page, png, rect) {
  return page.evaluate(async (b64, rect, n) => {
    const bytes = Uint8Array.from(atob(b64), c => c.charCodeAt(0));
    const bmp = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
    const r = rect || { x0: 0, y0: 0, x1: bmp.width, y1: bmp.height };
    const w = Math.round(r.x1 - r.x0), h = Math.round(r.y1 - r.y0);
    const c = new OffscreenCanvas(w, h).getContext('2d');
    c.drawImage(bmp, Math.round(r.x0), Math.round(r.y0), w, h, 0, 0, w, h);
    const px = c.getImageData(0, 0, w, h).data;
    const sum = new Float64Array(n * n * 3), cnt = new Float64Array(n * n);
    for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) {
      const k = Math.min(n - 1, Math.floor(y * n / h)) * n + Math.min(n - 1, Math.floor(x * n / w)), i = (y * w + x) * 4;
      sum[k * 3] += px[i]; sum[k * 3 + 1] += px[i + 1]; sum[k * 3 + 2] += px[i + 2]; cnt[k]++;
    }
    return Array.from(sum, (v, i) => v / cnt[Math.floor(i / 3)]);
  }, Buffer.from(png).toString('base64'), rect, GRID);
}
// Pearson correlation of two colour grids (0 when either is flat).
function correlation(a, b) {
  const mean = v => v.reduce((s, x) => s + x, 0) / v.length;
  const ma = mean(a), mb = mean(b);
  let ab = 0, aa = 0, bb = 0;
  for (let i = 0; i < a.length; i++) { ab += (a[i] - ma) * (b[i] - mb); aa += (a[i] - ma) ** 2; bb += (b[i] - mb) ** 2; }
  return aa < 1e-9 || bb < 1e-9 ? 0 : ab / Math.sqrt(aa * bb);
}
// The grid with its cells moved: f(x, y) -> source cell.
const remap = (g, f) => g.map((_, i) => {
  const cell = Math.floor(i / 3), [x, y] = f(cell % GRID, Math.floor(cell / GRID));
  return g[(y * GRID + x) * 3 + i % 3];
});
const last = GRID - 1;
const variants = {
  'mirrored east-west': (x, y) => [last - x, y],
  'mirrored north-south': (x, y) => [x, last - y],
  'rotated 90°': (x, y) => [y, last - x],
  'rotated 180°': (x, y) => [last - x, last - y],
  'rotated 270°': (x, y) => [last - y, x],
  'transposed': (x, y) => [y, x],
};

try {
  // 1. The default view: load time and stats against the manifest.
  const first = await open('', 1000, 700);
  const s = first.stats;
  console.log(`     time to ready: ${first.seconds.toFixed(2)} s from navigation (target 10 s);` +
    ` page times since navigation: preview shown ${s.timings.preview} ms, first 3D frame (LOD ${Math.max(...manifest.meshes.terrain.map(t => t.lod))}) ${s.timings.firstFrame} ms, ready ${s.timings.ready} ms`);
  const sc = manifest.scatter || {};
  if (sc.files && sc.files.glb) {
    check(s.instances === sc.instances, `instances ${s.instances} = manifest scatter.instances ${sc.instances}`);
    const json = JSON.parse(fs.readFileSync(path.join(pack, sc.files.json), 'utf8'));
    const inJson = json.species.reduce((n, sp) => n + sp.count, 0);
    check(s.instances === inJson, `instances ${s.instances} = ${sc.files.json} ${inJson}`);
    for (const sp of sc.species || [])
      check(s.species[sp.name] === sp.placed, `species ${sp.name}: ${s.species[sp.name]} = manifest placed ${sp.placed}`);
  }
  for (const t of manifest.meshes.terrain)
    check(s.triangles[t.path] === t.triangles, `LOD ${t.lod} triangles ${s.triangles[t.path]} = manifest ${t.triangles}`);
  if (manifest.meshes.roads && manifest.roads) {
    const roads = manifest.roads.reduce((n, r) => n + r.triangles, 0);
    check(s.triangles[manifest.meshes.roads] === roads, `road triangles ${s.triangles[manifest.meshes.roads]} = manifest ${roads}`);
  }
  if (manifest.meshes.bridges) {
    const bridges = manifest.bridges.reduce((n, b) => n + b.triangles, 0);
    check(s.triangles[manifest.meshes.bridges] === bridges, `bridge triangles ${s.triangles[manifest.meshes.bridges]} = manifest ${bridges}`);
  }
  const water = manifest.meshes.water ? [].concat(manifest.meshes.water).map(w => w.path || w) : [];
  for (const w of water) check(s.triangles[w] > 0, `water ${w} drawn (${s.triangles[w]} triangles)`);
  const qaFile = path.join(pack, 'qa', 'report.json');
  if (fs.existsSync(qaFile)) {
    const qa = JSON.parse(fs.readFileSync(qaFile, 'utf8'));
    let located = 0;
    for (const f of qa.files || []) for (const c of [...(f.file_checks || []), ...(f.primitives || []).flatMap(p => p.checks || [])])
      located += (c.findings || []).filter(x => x.position).length;
    check(s.markers === located, `QA markers ${s.markers} = located findings in qa/report.json ${located}`);
    const f = (qa.files || []).flatMap(f => [...(f.file_checks || []), ...(f.primitives || []).flatMap(p => p.checks || [])]
      .flatMap(c => (c.findings || []).filter(x => x.position).map(x => ({ check: c.name, ...x }))))[0];
    if (f) {
      // Clicking the first finding's marker shows its check and numbers.
      const at = await first.page.evaluate(p => worldsmith.screenOf(p), f.position);
      await first.page.mouse.click(at.x, at.y);
      const text = await first.page.$eval('#finding', e => e.classList.contains('hidden') ? '' : e.textContent);
      check(text.includes(f.check) && text.includes(String(f.value)), `clicking a QA marker shows "${f.check}" and its value (${JSON.stringify(text.split('\n')[0])})`);
    }
  }
  if (shots) { fs.mkdirSync(shots, { recursive: true }); await first.page.screenshot({ path: path.join(shots, 'default.png') }); }
  check(first.seconds <= maxSeconds, `time to ready ${first.seconds.toFixed(2)} s <= ${maxSeconds} s`);
  await first.page.close();

  // 2. Straight down, coarsest LOD, no panels: against the preview.
  const top = await open('#camera=top&lod=3&ui=0', 700, 700);
  check(JSON.stringify(top.stats.lod) === '[3]', `top view draws LOD 3 only (${JSON.stringify(top.stats.lod)})`);
  const shot = await top.page.screenshot();
  if (shots) fs.writeFileSync(path.join(shots, 'top.png'), shot);
  const r = top.view.worldRect, W0 = (manifest.size[0] - 1) * manifest.spacing_m;
  const mppSeen = W0 / (r.x1 - r.x0);
  check(Math.abs(top.view.metresPerPixel / mppSeen - 1) < 0.02 && Math.abs(top.view.northAngleDeg) < 1,
    `top view: north up (${top.view.northAngleDeg.toFixed(1)}°), scale bar's ${top.view.metresPerPixel.toFixed(3)} m/px = the world's width on screen ${mppSeen.toFixed(3)}`);
  const seen = await grid(top.page, shot, top.view.worldRect);
  const preview = await grid(top.page, fs.readFileSync(path.join(pack, 'preview', 'preview.png')), null);
  const score = correlation(seen, preview);
  const others = Object.entries(variants).map(([name, f]) => [name, correlation(seen, remap(preview, f))]);
  const worst = Math.max(...others.map(o => o[1]));
  console.log(`     colour correlation with preview.png on a ${GRID}x${GRID} grid: ${score.toFixed(3)}; ` +
    others.map(([n, v]) => `${n} ${v.toFixed(3)}`).join(', '));
  check(score >= 0.8, `top view matches preview.png (correlation ${score.toFixed(3)} >= 0.8)`);
  check(score - worst >= 0.2, `the preview mirrored or rotated scores clearly worse (best of them ${worst.toFixed(3)}, margin ${(score - worst).toFixed(3)} >= 0.2)`);
  const flat = v => seen.map(() => v);
  check(correlation(flat(255), preview) < 0.8 && correlation(flat(0), preview) < 0.8, 'a white or a black world would fail');
  await top.page.close();

  // 3. A low camera over the middle of the world, looking north: LOD 0 near, instances.
  const [W, H] = [(manifest.size[0] - 1) * manifest.spacing_m, (manifest.size[1] - 1) * manifest.spacing_m];
  const low = await open(`#x=${W / 2}&y=${H / 3}&dist=250&el=14&az=0`, 1000, 700);
  check(low.stats.lod.includes(0), `low camera draws LOD 0 near it (LODs in view: ${JSON.stringify(low.stats.lod)})`);
  if (sc.instances) check(low.stats.instancesDrawn > 0, `low camera draws instances (${low.stats.instancesDrawn})`);
  if (shots) await low.page.screenshot({ path: path.join(shots, 'low.png') });
  // Each bridge seen from beside it, low over the water.
  for (const [k, b] of (manifest.bridges || []).entries()) {
    const near = await open(`#x=${b.at[0]}&y=${b.at[1]}&dist=${Math.max(40, 1.5 * b.length_m)}&el=12&az=${k * 90 + 45}`, 1000, 700);
    if (shots) await near.page.screenshot({ path: path.join(shots, `bridge_${k}.png`) });
    await near.page.close();
  }
  // Looking east, north is to the left.
  await low.page.evaluate(() => { location.hash = location.hash.replace('az=0', 'az=90'); });
  await low.page.waitForFunction(() => Math.abs(worldsmith.view.northAngleDeg + 90) < 10, { timeout: 10000, polling: 50 }).catch(() => {});
  const east = await low.page.evaluate(() => worldsmith.view.northAngleDeg);
  check(Math.abs(east + 90) < 10, `looking east, the north arrow points left (${east.toFixed(1)}°, want -90°)`);
  // The fly camera: W moves it forwards (north here).
  await low.page.evaluate(() => { location.hash = location.hash.replace('az=90', 'az=0&camera=fly'); });
  await low.page.waitForFunction(() => worldsmith.view.mode === 'fly', { timeout: 10000, polling: 50 }).catch(() => {});
  const before = await low.page.evaluate(() => worldsmith.view.target);
  await low.page.keyboard.down('KeyW');
  await new Promise(r => setTimeout(r, 1500));
  await low.page.keyboard.up('KeyW');
  await low.page.evaluate(() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r))));
  const after = await low.page.evaluate(() => worldsmith.view.target);
  check(after.y - before.y > 0.5 && Math.abs(after.x - before.x) < (after.y - before.y) / 2,
    `fly camera: W moves north (${(after.y - before.y).toFixed(1)} m north, ${(after.x - before.x).toFixed(1)} m east)`);
  await low.page.close();

  // 4. Every overlay loads and drapes.
  const overlays = (manifest.files || []).map(f => f.path)
    .filter(p => /^landscape\/(layers|masks)\/[^/]+\.png$/.test(p)).map(p => path.basename(p, '.png'));
  if (overlays.length) {
    const ovp = await open(`#camera=top&lod=3&ui=0&overlay=${overlays[0]}`, 500, 500);
    for (const name of overlays) {
      await ovp.page.evaluate(n => { location.hash = `camera=top&lod=3&ui=0&overlay=${n}`; }, name);
      const ok = await ovp.page.waitForFunction(n => worldsmith.view.overlay === n || worldsmith.stats.errors.length,
        { timeout: 20000, polling: 50 }, name).then(() => true, () => false);
      const errs = await ovp.page.evaluate('worldsmith.stats.errors');
      check(ok && errs.length === 0, `overlay ${name} drawn` + (errs.length ? ': ' + errs.join('; ') : ''));
      if (shots) await ovp.page.screenshot({ path: path.join(shots, `overlay_${name}.png`) });
    }
    await ovp.page.close();
  }
} catch (e) {
  check(false, `test crashed: ${e.stack || e}`);
} finally {
  await browser.close();
  if (server) server.close();
  if (viewer) viewer.kill();
}
console.log(failures.length ? `\n${failures.length} check(s) failed` : '\nall viewer checks passed');
process.exit(failures.length ? 1 : 0);
