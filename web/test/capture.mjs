// Loads the built page (scripts/web.sh --build-only) in headless Chromium on WebGPU, once per
// query, and writes what each frame showed: the canvas as OUT/<i>.png and, in OUT/results.json,
// per query its title ('srrt: ready' or 'srrt: error: …'), the console's errors, the time to
// the first frame and the frames' times and statistics.
//
//   node web/test/capture.mjs OUT 'scene=sphere&scenario=selective&width=320&height=180' ...
//
// Chromium is /usr/bin/chromium (SRRT_CHROMIUM overrides); its WebGPU runs on SwiftShader, the
// CPU Vulkan it carries (no GPU needed). A query with frames=N waits for N frames; one with
// drop=FILE (a file here) then drops FILE onto the canvas, as a user would, and waits for the
// frame of the scene it loads.
import http from 'node:http';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import puppeteer from 'puppeteer-core';

const [out, ...queries] = process.argv.slice(2);
if (!out || queries.length === 0) {
  console.error('usage: node web/test/capture.mjs OUT QUERY...');
  process.exit(2);
}
const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../../target/web');
if (!fs.existsSync(path.join(root, 'pkg/srrt_web_bg.wasm'))) {
  console.error(`${root}: no built page; run scripts/web.sh --build-only`);
  process.exit(2);
}
fs.mkdirSync(out, { recursive: true });

const types = { '.html': 'text/html', '.js': 'text/javascript', '.json': 'application/json', '.wasm': 'application/wasm' };
const server = http.createServer((req, res) => {
  const file = path.join(root, decodeURIComponent(new URL(req.url, 'http://x').pathname));
  const name = file.endsWith('/') ? path.join(file, 'index.html') : file;
  if (!name.startsWith(root) || !fs.existsSync(name)) {
    res.writeHead(404).end();
    return;
  }
  res.writeHead(200, { 'Content-Type': types[path.extname(name)] || 'application/octet-stream' });
  fs.createReadStream(name).pipe(res);
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const base = `http://127.0.0.1:${server.address().port}/`;

const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'srrt-chromium-'));
const browser = await puppeteer.launch({
  executablePath: process.env.SRRT_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  userDataDir: profile,
  args: [
    '--no-sandbox', '--no-first-run', '--disable-background-networking', '--disable-component-update',
    '--disable-sync', '--disable-quic',
    // WebGPU on SwiftShader, headless (no GPU, no display).
    '--enable-unsafe-webgpu', '--enable-features=Vulkan', '--use-vulkan=swiftshader',
    '--use-webgpu-adapter=swiftshader', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--disable-vulkan-surface',
  ],
});

const results = [];
try {
  for (const [i, query] of queries.entries()) {
    const page = await browser.newPage();
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(String(e)));
    const frames = Number(new URLSearchParams(query).get('frames') || 1);
    const started = Date.now();
    let title = '';
    try {
      await page.goto(`${base}?${query}`);
      await page.waitForFunction(
        (n) => document.title.startsWith('srrt: error') || (window.srrt && window.srrt.frames >= n),
        { timeout: 300_000, polling: 100 },
        frames,
      );
      const drop = new URLSearchParams(query).get('drop');
      if (drop) {
        const bytes = fs.readFileSync(drop).toString('base64');
        const name = path.basename(drop);
        await page.evaluate((bytes, name) => {
          const data = Uint8Array.from(atob(bytes), (c) => c.charCodeAt(0));
          const transfer = new DataTransfer();
          transfer.items.add(new File([data], name));
          document.getElementById('frame').dispatchEvent(new DragEvent('drop', { dataTransfer: transfer, bubbles: true }));
        }, bytes, name);
        const stem = name.replace(/\.[^.]*$/, '');
        await page.waitForFunction(
          (stem) => document.title.startsWith('srrt: error') || window.srrt.stats.scene === stem,
          { timeout: 300_000, polling: 100 },
          stem,
        );
      }
      title = await page.title();
    } catch (e) {
      title = `srrt: error: ${e.message} (title: ${await page.title()})`;
    }
    const measured = await page.evaluate(() => window.srrt && {
      firstFrameMs: window.srrt.firstFrameMs, frameMs: window.srrt.frameMs, stats: window.srrt.stats,
    });
    const png = await page.evaluate(() => document.getElementById('frame').toDataURL('image/png'));
    fs.writeFileSync(path.join(out, `${i}.png`), Buffer.from(png.split(',')[1], 'base64'));
    results.push({ query, title, errors, loadMs: Date.now() - started, ...measured });
    console.error(`${query}: ${title} (${Date.now() - started} ms)`);
    await page.close();
  }
} finally {
  fs.writeFileSync(path.join(out, 'results.json'), JSON.stringify(results, null, 2));
  await browser.close();
  server.close();
  fs.rmSync(profile, { recursive: true, force: true });
}
