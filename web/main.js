// The page's loop: it owns the controls and asks the renderer (srrt_web, WebAssembly) for one
// frame at a time, awaiting each (a frame's readbacks resolve on this event loop), then puts
// the pixels on the canvas. URL parameters pick what renders first: scene, scenario, width,
// height, layout, camera, snap (1: vertices snapped as `srrt render --snap-vertices`), frames
// (render at least this many frames, for timing).
// document.title says `srrt: ready` after the first frame, `srrt: error: …` on any failure;
// window.srrt holds the last frame's statistics and the times, for tests and benchmarks.
import init, { Page, provide_file, forget_files } from './pkg/srrt_web.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const canvas = $('frame');
const context = canvas.getContext('2d');
window.srrt = { stats: null, frames: 0, firstFrameMs: null, frameMs: [] };

let failed = false;
function fail(e) {
  const message = String(e && e.message ? e.message : e);
  failed = true;
  document.title = `srrt: error: ${message}`;
  $('error').textContent = message;
}
window.addEventListener('error', (e) => fail(e.error || e.message));
window.addEventListener('unhandledrejection', (e) => fail(e.reason));

function choose(name, value) {
  const input = document.querySelector(`input[name=${name}][value="${value}"]`);
  if (!input) throw new Error(`${name} '${value}' is not one of the page's`);
  input.checked = true;
}
const chosen = (name) => document.querySelector(`input[name=${name}]:checked`).value;

// Sponza, where scripts/web.sh serves it beside the page: its OBJ, its MTL and the textures the
// MTL names (map_Kd, map_d: what the loader reads) fetched and handed to the loaders, which have
// no file system here. Returns the scene's name for Page.open / load_builtin.
const SPONZA = 'scenes/crytek-sponza';
async function fetchScene(name) {
  if (name !== 'sponza') return name;
  const fetchBytes = async (file) => {
    const response = await fetch(`${SPONZA}/${file}`);
    if (!response.ok) {
      throw new Error(`${SPONZA}/${file}: ${response.status} ${response.statusText} (scripts/web.sh serves Sponza ` +
        'when ../shared/scenes/crytek-sponza or $SRRT_SCENES/crytek-sponza is there)');
    }
    return new Uint8Array(await response.arrayBuffer());
  };
  const mtl = await fetchBytes('sponza.mtl');
  const textures = new Set();
  for (const line of new TextDecoder().decode(mtl).split('\n')) {
    const map = line.trim().match(/^(map_Kd|map_d)\s+(.+)$/);
    if (map) textures.add(map[2].trim());
  }
  const files = ['sponza.obj', ...textures];
  provide_file(`${SPONZA}/sponza.mtl`, mtl);
  for (const [i, file] of files.entries()) {
    $('adapter').textContent = `fetching Sponza: ${file} (${i + 1} of ${files.length})`;
    provide_file(`${SPONZA}/${file}`, await fetchBytes(file));
  }
  return `sponza:${SPONZA}`;
}

const megabytes = (bytes) => (bytes / (1 << 20)).toFixed(2);
function showStats(stats, wallMs) {
  const rows = [['frame (wall clock)', `${wallMs.toFixed(1)} ms`]];
  for (const [pass, ms] of Object.entries(stats.timings_ms)) {
    rows.push([pass === 'total' ? `total (${stats.timing_source.replace('_', ' ')})` : pass, `${ms.toFixed(2)} ms`]);
  }
  rows.push(['representation', `${megabytes(stats.refresh.representation_bytes)} MiB`]);
  const entries = stats.abuffer.x.entries + stats.abuffer.y.entries + stats.abuffer.z.entries;
  rows.push(['A-buffer entries', entries.toLocaleString()]);
  rows.push(['reflective pixels', stats.reflective_pixels.toLocaleString()]);
  rows.push(['traced pixels', stats.traced_pixels.toLocaleString()]);
  rows.push(['triangles', stats.triangles.toLocaleString()]);
  $('stats').innerHTML = rows.map(([k, v]) => `<tr><td>${k}</td><td class="n">${v}</td></tr>`).join('');
}

async function main() {
  const started = performance.now();
  const scene = params.get('scene') || 'sphere';
  const width = Number(params.get('width') || 320);
  const height = Number(params.get('height') || 180);
  if (!(width > 0 && height > 0)) throw new Error(`width ${params.get('width')} × height ${params.get('height')}: expected sizes in pixels`);
  await init();
  if (!navigator.gpu) throw new Error('this browser has no WebGPU (navigator.gpu is undefined)');
  // The scenes scripts/web.sh found to serve beside the page.
  for (const name of await (await fetch('scenes.json')).json()) $('scene').add(new Option(name));
  const page = await Page.open(await fetchScene(scene), width, height);
  forget_files();
  $('adapter').textContent = `adapter: ${page.adapter()}`;
  // What the URL asks for, through the same controls a user would use.
  $('scene').value = scene;
  $('width').value = width;
  $('height').value = height;
  choose('scenario', params.get('scenario') || 'selective');
  choose('layout', params.get('layout') || 'packed');
  choose('camera', params.get('camera') || 'orbit');
  page.set_snap_vertices(params.get('snap') === '1');

  // Input since the last frame, applied between frames (the renderer is busy during one).
  const input = { dx: 0, dy: 0, zoom: 0, keys: new Set(), dragging: false };
  let dirty = true;
  let pending = null; // a change to apply before the next frame: async () => void
  const change = (f) => {
    const before = pending;
    pending = async () => { if (before) await before(); await f(); };
    dirty = true;
  };
  canvas.addEventListener('pointerdown', (e) => { input.dragging = true; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener('pointerup', () => { input.dragging = false; });
  canvas.addEventListener('pointermove', (e) => {
    if (input.dragging) { input.dx += e.movementX; input.dy += e.movementY; dirty = true; }
  });
  canvas.addEventListener('wheel', (e) => { e.preventDefault(); input.zoom -= Math.sign(e.deltaY); dirty = true; });
  window.addEventListener('keydown', (e) => { input.keys.add(e.key.toLowerCase()); dirty = true; });
  window.addEventListener('keyup', (e) => input.keys.delete(e.key.toLowerCase()));
  $('scene').addEventListener('change', () => change(async () => {
    page.load_builtin(await fetchScene($('scene').value));
    forget_files();
    time = 0;
  }));
  for (const name of ['scenario', 'layout', 'camera']) {
    for (const input of document.querySelectorAll(`input[name=${name}]`)) {
      input.addEventListener('change', () => change(() => page[`set_${name}`](chosen(name))));
    }
  }
  for (const id of ['width', 'height']) {
    $(id).addEventListener('change', () => change(() => page.set_size(Number($('width').value), Number($('height').value))));
  }
  $('play').addEventListener('change', () => { dirty = true; });
  canvas.addEventListener('dragover', (e) => { e.preventDefault(); canvas.classList.add('dropping'); });
  canvas.addEventListener('dragleave', () => canvas.classList.remove('dropping'));
  canvas.addEventListener('drop', async (e) => {
    e.preventDefault();
    canvas.classList.remove('dropping');
    const file = e.dataTransfer.files[0];
    if (!file) return;
    const bytes = new Uint8Array(await file.arrayBuffer());
    change(() => {
      page.load_gltf(file.name, bytes);
      time = 0;
    });
  });
  page.set_scenario(chosen('scenario'));
  page.set_layout(chosen('layout'));
  page.set_camera(chosen('camera'));

  const frames = Number(params.get('frames') || 1);
  let time = 0;
  let last = null; // the first frame is at time 0, as `srrt render`'s
  for (;;) {
    const now = performance.now();
    const dt = last === null ? 0 : Math.min((now - last) / 1000, 0.25);
    last = now;
    const key = (k) => (input.keys.has(k) ? 1 : 0);
    const along = [key('d') - key('a'), key('e') - key('q'), key('w') - key('s')];
    const moving = along.some((a) => a !== 0);
    const playing = $('play').checked && page.animated();
    if (!(dirty || moving || playing || (window.srrt.frames < frames && !failed))) {
      await new Promise((r) => requestAnimationFrame(r));
      continue;
    }
    dirty = false;
    if (pending) {
      const apply = pending;
      pending = null;
      try {
        await apply();
      } catch (e) {
        fail(e);
        continue;
      }
    }
    page.turn(input.dx, input.dy, input.zoom);
    page.fly(along[0], along[1], along[2], dt);
    input.dx = input.dy = input.zoom = 0;
    if (playing) time += dt;
    page.set_time(time);
    const t0 = performance.now();
    let stats;
    try {
      stats = JSON.parse(await page.render());
    } catch (e) {
      // Said, and the page goes on: a change of settings may mend it.
      fail(e);
      continue;
    }
    const pixels = page.pixels();
    const wallMs = performance.now() - t0;
    if (canvas.width !== stats.width || canvas.height !== stats.height) {
      canvas.width = stats.width;
      canvas.height = stats.height;
    }
    context.putImageData(new ImageData(new Uint8ClampedArray(pixels.buffer), stats.width, stats.height), 0, 0);
    showStats(stats, wallMs);
    window.srrt.stats = stats;
    window.srrt.frames += 1;
    window.srrt.frameMs.push(wallMs);
    if (window.srrt.frameMs.length > 1000) window.srrt.frameMs.shift();
    if (window.srrt.firstFrameMs === null) window.srrt.firstFrameMs = performance.now() - started;
    // Ready again after a failure that a change of settings mended.
    failed = false;
    document.title = 'srrt: ready';
    $('error').textContent = '';
    await new Promise((r) => requestAnimationFrame(r));
  }
}

main().catch(fail);
