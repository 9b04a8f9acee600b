// The reading-room viewer in a real browser: Debian's Chromium, headless, driven by
// playwright-core, against a real `colonflat serve` with the small phantom's study made through
// the API. Screenshots go to $COLONFLAT_TEST_OUTPUT (default build/test-output/web).
//   node --test tests/web/viewer.test.mjs
import assert from 'node:assert/strict';
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import { createRequire } from 'node:module';
import os from 'node:os';
import path from 'node:path';
import { after, before, describe, it } from 'node:test';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const cli = process.env.COLONFLAT_CLI || path.join(repo, 'build/colonflat');
const output = process.env.COLONFLAT_TEST_OUTPUT || path.join(repo, 'build/test-output/web');
const { chromium } = createRequire(path.join(repo, 'web/package.json'))('playwright-core');

const CHROMIUM_FLAGS = ['--headless', '--no-sandbox', '--disable-gpu',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--no-first-run'];

// A `colonflat serve` on a free port; resolves once it prints where it listens.
function startServer(work, extra = [], data = path.join(work, 'data')) {
  const server = spawn(cli, ['serve', '--data', data, '--port', '0',
    '--import-root', work, '--no-access-log', ...extra], { stdio: ['ignore', 'pipe', 'pipe'] });
  return new Promise((resolve, reject) => {
    let seen = '';
    const timer = setTimeout(() => reject(new Error(`no start: ${seen}`)), 30000);
    const onData = (chunk) => {
      seen += chunk;
      const m = seen.match(/listening on http:\/\/[^:]+:(\d+)\//);
      if (m) {
        clearTimeout(timer);
        resolve({ server, base: `http://127.0.0.1:${m[1]}` });
      }
    };
    server.stdout.on('data', onData);
    server.stderr.on('data', onData);
    server.on('exit', (code) => reject(new Error(`colonflat serve exited (${code}): ${seen}`)));
  });
}

function stopServer(server) {
  return new Promise((resolve) => {
    if (server.exitCode !== null) return resolve();
    server.once('exit', resolve);
    server.kill('SIGTERM');
  });
}

async function api(base, route, init = {}) {
  const response = await fetch(base + route, init);
  const body = await response.text();
  return { status: response.status, body: body ? JSON.parse(body) : null };
}

async function createStudy(base, relative) {
  const r = await api(base, '/api/v1/studies', {
    method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ path: relative }),
  });
  assert.equal(r.status, 202, JSON.stringify(r.body));
  return r.body.id;
}

async function waitStatus(base, id, wanted, seconds = 300) {
  for (let i = 0; i < seconds * 4; ++i) {
    const r = await api(base, `/api/v1/studies/${id}`);
    if (wanted.includes(r.body.status)) return r.body;
    await new Promise((done) => setTimeout(done, 250));
  }
  throw new Error(`study ${id} never became ${wanted}`);
}

// A NIfTI-1 CT of solid soft tissue (+40 HU): a valid volume in which there is no colon.
function writeTissueOnlyNifti(file) {
  const n = 40, header = Buffer.alloc(352);
  header.writeInt32LE(348, 0);
  [3, n, n, n, 1, 1, 1, 1].forEach((v, i) => header.writeInt16LE(v, 40 + 2 * i));
  header.writeInt16LE(4, 70);   // datatype int16
  header.writeInt16LE(16, 72);  // bits per voxel
  [1, 2, 2, 2].forEach((v, i) => header.writeFloatLE(v, 76 + 4 * i));
  header.writeFloatLE(352, 108);  // vox_offset
  header.writeFloatLE(1, 112);    // scl_slope
  header.writeInt16LE(1, 254);    // sform_code: scanner
  [[-2, 0, 0, 0], [0, -2, 0, 0], [0, 0, 2, 0]].forEach((row, r) =>
    row.forEach((v, c) => header.writeFloatLE(v, 280 + 16 * r + 4 * c)));
  header.write('n+1\0', 344, 'latin1');
  const voxels = Buffer.alloc(n * n * n * 2);
  for (let i = 0; i < n * n * n; ++i) voxels.writeInt16LE(40, 2 * i);
  fs.writeFileSync(file, Buffer.concat([header, voxels]));
}

// A plain static file server (no colonflat): what a prerendered pyramid must be enough for.
function staticServer(root) {
  const types = { '.html': 'text/html', '.js': 'text/javascript', '.json': 'application/json',
                  '.jpg': 'image/jpeg', '.png': 'image/png', '.dzi': 'application/xml' };
  const server = http.createServer((req, res) => {
    const file = path.join(root, decodeURIComponent(new URL(req.url, 'http://x').pathname));
    if (!file.startsWith(root) || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
      res.writeHead(404).end();
      return;
    }
    res.writeHead(200, { 'Content-Type': types[path.extname(file)] || 'application/octet-stream' });
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

// Fraction of the flat view's canvas that is not black: tiles were drawn.
async function drawnFraction(page, canvasSelector = '#flat-view .openseadragon-canvas canvas') {
  return page.evaluate((selector) => {
    const canvas = document.querySelector(selector);
    const g = canvas.getContext('2d');
    const { data } = g.getImageData(0, 0, canvas.width, canvas.height);
    let lit = 0;
    for (let i = 0; i < data.length; i += 16) if (data[i] + data[i + 1] + data[i + 2] > 60) ++lit;
    return lit / (data.length / 16);
  }, canvasSelector);
}

// Polls `condition` (a function in this process) until it holds; fails after `seconds`.
async function eventually(condition, what, seconds = 60) {
  for (let i = 0; i < seconds * 10; ++i) {
    if (await condition()) return;
    await new Promise((done) => setTimeout(done, 100));
  }
  assert.fail(`${what} within ${seconds} s`);
}

// The screen point half way between the two cut lines of a row (of a segment): on the wall, in
// the middle of the row's length and width as far as they are on screen (of the flat view
// `view`; a row may be taller than a short view).
async function rowCentre(page, { segment = 1, row, view = '#flat-view' } = {}) {
  const selector = `${view} .cut-line[data-segment="${segment}"]` +
                   (row === undefined ? '' : `[data-row="${row}"]`);
  const lines = page.locator(selector);
  await eventually(async () => await lines.count() >= 2, `the cut lines of ${selector}`);
  const [a, b] = [await lines.nth(0).boundingBox(), await lines.nth(1).boundingBox()];
  const flat = await page.locator(view).boundingBox();
  const left = Math.max(a.x, flat.x), right = Math.min(a.x + a.width, flat.x + flat.width);
  const top = Math.max(Math.min(a.y, b.y), flat.y);
  const bottom = Math.min(Math.max(a.y, b.y), flat.y + flat.height);
  return { x: (left + right) / 2, y: (top + bottom) / 2 };
}

async function imageLoaded(page, selector) {
  await page.waitForFunction((s) => {
    const image = document.querySelector(s);
    return image && image.src.startsWith('blob:') && image.complete && image.naturalWidth > 0;
  }, selector, { timeout: 60000 });
}

// A server on a new phantom study (`phantomArgs` for `colonflat phantom`) made ready through the
// API, and Chromium on a 1280×720 page that collects console errors into `consoleErrors`.
async function readyStudyInChromium(prefix, phantomArgs, consoleErrors) {
  fs.mkdirSync(output, { recursive: true });
  const work = fs.mkdtempSync(path.join(os.tmpdir(), prefix));
  const phantom = spawnSync(cli, ['phantom', '--out', path.join(work, 'phantom'), '--size', 'small',
                                  ...phantomArgs], { stdio: 'ignore' });
  assert.equal(phantom.status, 0, `colonflat phantom ${phantomArgs.join(' ')} failed`);
  const { server, base } = await startServer(work);
  const studyId = await createStudy(base, 'phantom/ct.nii.gz');
  await waitStatus(base, studyId, ['ready']);
  // playwright-core gives the browser a fresh temporary profile of its own.
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true,
                                          args: CHROMIUM_FLAGS });
  const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  return { work, server, base, studyId, browser, page };
}

describe('the reading-room viewer', { timeout: 900000 }, () => {
  let work, server, base, browser, page, studyId;
  let rowsFill = 0;  // the share of the view the rows draw at load
  const consoleErrors = [];
  const tileRequests = [];

  const shot = (name) => page.screenshot({ path: path.join(output, `${name}.png`) });

  before(async () => {
    ({ work, server, base, studyId, browser, page } =
      await readyStudyInChromium('colonflat-web-', [], consoleErrors));
    page.on('response', (r) => { if (r.url().includes('/iiif/3/')) tileRequests.push([r.url(), r.status()]); });
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await stopServer(server);
    if (work) fs.rmSync(work, { recursive: true, force: true });
  });

  it('lists the ready study with a link to it', async () => {
    await page.goto(base + '/');
    const link = page.locator(`#studies tr[data-id="${studyId}"] a`);
    await link.waitFor();
    assert.match(await page.locator(`#studies tr[data-id="${studyId}"]`).innerText(), /ready/);
    await shot('01-study-list');
  });

  it('draws the flattened colon from IIIF tiles in stacked rows that fill the screen', async () => {
    await page.locator(`#studies tr[data-id="${studyId}"] a`).click();
    await page.waitForFunction(() => document.querySelector('#flat-view .openseadragon-canvas canvas'));
    await page.waitForFunction(() => /of wall here/.test(document.querySelector('#scale span').textContent));
    const tiles = () => tileRequests.filter(([url]) => /\/default\.jpg$/.test(url));
    await eventually(() => tiles().length > 0, 'a tile was requested');
    // A landscape screen opens on rows: the colon's start fills the view instead of a thin
    // strip across a black screen.
    assert.match(await page.locator('[data-layout="rows"]').getAttribute('class'), /\bon\b/);
    await eventually(async () => (rowsFill = await drawnFraction(page)) > 0.5,
                     'the rows fill more than half of the view');
    assert.ok(tiles().every(([, status]) => status === 200), JSON.stringify(tiles().slice(0, 5)));
    // The true cut (u = 0 and u = W) is marked by two thin lines along every row; beyond them
    // the image repeats the wall (the overlap band).
    const cuts = page.locator('#flat-view .cut-line[data-row="0"]');
    await eventually(async () => await cuts.count() === 2, 'the cut is marked by two lines a row');
    const [first, second] = [await cuts.nth(0).boundingBox(), await cuts.nth(1).boundingBox()];
    for (const line of [first, second])
      assert.ok(line && line.width > 500 && line.height <= 4, JSON.stringify({ first, second }));
    assert.ok(Math.abs(first.y - second.y) > 60, `the lines lie apart: ${JSON.stringify({ first, second })}`);
    const rows = await page.locator('#flat-view .cut-line').evaluateAll((lines) =>
      new Set(lines.map((l) => l.dataset.row)).size);
    assert.ok(rows >= 4, `a 1.2 m colon in rows of at most 30 cm: ${rows} rows`);
    // The rulers name the colon's regions under the rows in view: the rectum first.
    assert.match(await page.locator('#ruler').getAttribute('aria-label'), /regions in view: rectum, sigmoid/);
    await shot('02-flattened-colon-rows-1280');
  });

  it('shows the single strip one click away, and the rows again', async () => {
    await page.locator('[data-layout="strip"]').click();
    const cuts = page.locator('#flat-view .cut-line');
    await eventually(async () => await cuts.count() === 2, 'the strip: one row, two cut lines');
    await page.waitForTimeout(1500);
    await eventually(async () => await drawnFraction(page) > 0.03, 'the strip was drawn');
    const stripFill = await drawnFraction(page);
    assert.ok(rowsFill > 2.5 * stripFill, `rows fill ${rowsFill}, the strip ${stripFill}`);
    // A click on the strip still names its wall point and moves the cursor there.
    const maps = [];
    const onRequest = (r) => { if (r.url().includes('/map?')) maps.push(new URL(r.url()).searchParams); };
    page.on('request', onRequest);
    const centre = await rowCentre(page);
    await page.mouse.click(centre.x, centre.y);
    await eventually(() => maps.length > 0, 'the click on the strip asked for its wall point');
    page.off('request', onRequest);
    assert.equal(maps[0].get('segment'), '1');
    const marker = await page.locator('.marker').first().boundingBox();
    assert.ok(Math.hypot(marker.x + marker.width / 2 - centre.x, marker.y + marker.height / 2 - centre.y) < 3,
              `the cursor is where the strip was clicked: ${JSON.stringify({ marker, centre })}`);
    await shot('02a-flattened-colon-strip-1280');
    await page.locator('[data-layout="rows"]').click();
    await eventually(async () => await cuts.count() >= 8, 'the rows again');
    await eventually(async () => await drawnFraction(page) > 0.5, 'the rows were drawn');
  });

  it('resolves a click in the overlap band beyond the cut to its twin inside the rectangle', async () => {
    const lines = page.locator('#flat-view .cut-line');
    const [a, b] = [await lines.nth(0).boundingBox(), await lines.nth(1).boundingBox()];
    const upper = a.y < b.y ? a : b;  // the band lies beyond it, towards the image's edge
    const maps = [];
    const onRequest = (r) => { if (r.url().includes('/map?')) maps.push(r.url()); };
    page.on('request', onRequest);
    await page.mouse.click(upper.x + upper.width / 2, upper.y - 5);
    await eventually(() => maps.length > 0, 'the click asked for its wall point');
    page.off('request', onRequest);
    const query = new URL(maps[0]).searchParams;
    const u = Number(query.get('u')), v = Number(query.get('v'));
    const ruler = (await api(base, `/api/v1/studies/${studyId}/ruler?bands=2`)).body;
    assert.ok(u < 0 || u > ruler.width_mm, `u = ${u} mm lies in the band beyond [0, ${ruler.width_mm}]`);
    const twin = u < 0 ? u + ruler.width_mm : u - ruler.width_mm;
    const [inBand, inside] = await Promise.all([u, twin].map((x) =>
      api(base, `/api/v1/studies/${studyId}/map?u=${x}&v=${v}`)));
    assert.equal(inBand.status, 200, JSON.stringify(inBand.body));
    inBand.body.point_lps.forEach((c, k) => assert.ok(Math.abs(c - inside.body.point_lps[k]) < 1e-3,
                                                      JSON.stringify({ inBand, inside })));
    await imageLoaded(page, '#view3d');
    await shot('02b-click-in-the-band');
  });

  it('opens the 3D, MPR and overview images of a clicked point', async () => {
    const centre = await rowCentre(page, { row: 0 });
    await page.mouse.click(centre.x, centre.y);
    for (const id of ['#view3d', '#mpr-axial', '#mpr-coronal', '#mpr-sagittal', '#overview'])
      await imageLoaded(page, id);
    // The point is named by its region of the colon and its distance from the anal verge.
    assert.match(await page.locator('#where').innerText(),
                 /(rectum|sigmoid|descending|splenic flexure|transverse|hepatic flexure|ascending|cecum) · [\d.]+ cm from the anal verge/);
    await shot('03-linked-views');
  });

  it('moves the marker on the flat image when the 3D view moves forward', async () => {
    const marker = page.locator('.marker').first();
    const before = await marker.boundingBox();
    const where = await page.locator('#where').innerText();
    await page.locator('[data-move="forward"]').click();
    await page.waitForFunction((w) => document.querySelector('#where').textContent !== w, where);
    const after = await marker.boundingBox();
    assert.ok(after.x > before.x + 1, `marker did not move right: ${before.x} -> ${after.x}`);
  });

  it('saves a marked finding and a measured one, and keeps them after a reload', async () => {
    const box = await page.locator('#flat-view').boundingBox();
    const { y } = await rowCentre(page, { row: 0 });
    await page.locator('#label').fill('sessile polyp');
    await page.locator('[data-tool="mark"]').click();
    await page.mouse.click(box.x + box.width * 0.4, y);
    await page.locator('#findings li', { hasText: 'sessile polyp' }).waitFor();
    await page.locator('#label').fill('measured');
    await page.locator('[data-tool="measure"]').click();
    await page.mouse.click(box.x + box.width * 0.6, y);
    await page.mouse.click(box.x + box.width * 0.6 + 12, y + 4);
    const measured = page.locator('#findings li', { hasText: 'measured' });
    await measured.waitFor();
    assert.match(await measured.innerText(), /\d+\.\d mm/);
    assert.match(await measured.innerText(), /(rectum|sigmoid), [\d.]+ cm from the anal verge/);
    const stored = await api(base, `/api/v1/studies/${studyId}/annotations`);
    assert.equal(stored.body.annotations.length, 2);
    await page.reload();
    await page.locator('#findings li', { hasText: 'sessile polyp' }).waitFor();
    await page.locator('#findings li', { hasText: 'measured' }).waitFor();
    await shot('04-findings-after-reload');
  });

  it('steps through findings and zooms with the keyboard', async () => {
    await page.locator('#flat-view').click({ position: { x: 5, y: 5 } }).catch(() => {});
    await page.keyboard.press('n');
    await page.locator('#findings li.current').waitFor();
    const first = await page.locator('#findings li.current').innerText();
    await page.keyboard.press('n');
    await page.waitForFunction((f) => document.querySelector('#findings li.current').textContent !== f,
                               first);
    const scale = () => page.locator('#scale').getAttribute('data-wall-mm-per-px');
    const before = Number(await scale());
    await page.keyboard.press('+');
    await page.waitForTimeout(1500);
    assert.ok(Number(await scale()) < before, 'zooming in did not refine the scale');
  });

  it('switches the render mode in the tile requests', async () => {
    await page.locator('#mode').selectOption('curvature');
    await eventually(() => tileRequests.some(([url, status]) => /\/curvature\.jpg$/.test(url) &&
                                                                status === 200),
                     'a curvature tile arrived');
    await eventually(async () => await drawnFraction(page) > 0.05, 'curvature tiles were drawn');
    await shot('05-curvature-mode');
  });

  it('prints a report of the findings', async () => {
    const report = await browser.newPage({ viewport: { width: 1280, height: 720 } });
    report.on('pageerror', (e) => consoleErrors.push(String(e)));
    await report.goto(`${base}/report.html#${studyId}`);
    await report.locator('#report tbody tr').nth(1).waitFor();
    const body = await report.locator('#report tbody').innerText();
    assert.match(body, /sessile polyp/);
    assert.match(body, /cm from the anal verge/);
    assert.match(body, /C[0-4]/);  // the measured finding's C-RADS category
    const api = (await fetch(`${base}/api/v1/studies/${studyId}/report`).then((r) => r.json()));
    assert.equal(await report.locator('#exam-category').innerText(), api.exam.category);
    // Each finding's key images: the flattened crop and the endoluminal view, loaded.
    await report.waitForFunction(() => {
      const images = [...document.querySelectorAll('.key-images img')];
      return images.length >= 4 && images.every((i) => i.complete && i.naturalWidth > 0);
    }, null, { timeout: 120000 });
    assert.equal(await report.locator('.key-images .mark').count(), 2, 'each flattened crop marks its finding');
    await report.emulateMedia({ media: 'print' });
    assert.equal(await report.locator('#print').isVisible(), false, 'the Print button is not printed');
    await report.screenshot({ path: path.join(output, '06-report.png'), fullPage: true });
    await report.close();
  });

  it('lays out at 1920×1080', async () => {
    await page.setViewportSize({ width: 1920, height: 1080 });
    await page.waitForTimeout(1500);
    const flat = await page.locator('#flat-view').boundingBox();
    const side = await page.locator('.side').boundingBox();
    assert.ok(flat.width > 1000 && flat.x + flat.width <= side.x + 1, JSON.stringify({ flat, side }));
    await shot('07-flattened-colon-1920');
    await page.setViewportSize({ width: 1280, height: 720 });
  });

  it('shows the progress bar moving while a study is computed', async () => {
    await page.goto(base + '/#/');
    const id = await createStudy(base, 'phantom/ct.nii.gz');
    const bar = page.locator(`#studies tr[data-id="${id}"] progress`);
    await bar.waitFor({ timeout: 30000 });
    const seen = new Set();
    for (let i = 0; i < 600 && seen.size < 3; ++i) {
      const value = await bar.evaluate((b) => b.value).catch(() => null);
      if (value === null) break;  // done: the row was redrawn as ready
      seen.add(value);
      await page.waitForTimeout(100);
    }
    assert.ok(seen.size >= 2, `the bar never moved: ${[...seen]}`);
    await page.locator(`#studies tr[data-id="${id}"] a`).waitFor({ timeout: 300000 });
    await shot('08-progress-done');
  });

  it('uploads a study by file and shows plainly why it failed', async () => {
    const file = path.join(work, 'no-colon.nii');
    writeTissueOnlyNifti(file);
    await page.goto(base + '/#/');
    await page.locator('#file').setInputFiles(file);
    const failed = page.locator('#studies tr.failed .error');
    await failed.first().waitFor({ timeout: 120000 });
    const text = await failed.first().innerText();
    assert.ok(text.length > 10 && !/^failed$/.test(text), `no reason shown: "${text}"`);
    await shot('09-failed-study');
  });

  it('asks for a token on a server that requires one, and works with it', async () => {
    const guarded = await startServer(work, ['--read-token', 'reader-secret'],
                                      path.join(work, 'guarded-data'));
    const other = await browser.newPage({ viewport: { width: 1280, height: 720 } });
    await other.goto(guarded.base + '/');
    await other.locator('#message').waitFor();
    assert.match(await other.locator('#message').innerText(), /token/i);
    await other.locator('#token').fill('reader-secret');
    await other.locator('#token').dispatchEvent('change');
    await other.waitForFunction(() => document.getElementById('message').hidden);
    await other.close();
    await stopServer(guarded.server);
  });

  it('shows prerendered IIIF and Deep Zoom pyramids in OpenSeadragon from a plain file server', async () => {
    const root = path.join(work, 'static');
    const study = path.join(work, 'data', 'studies', studyId, 'study');
    for (const [format, out, level] of [['iiif', 'colon-iiif', '3'], ['dzi', 'dzi', '11']]) {
      const run = spawnSync(cli, ['prerender', study, '--out', path.join(root, out), '--format',
                                  format, '--max-level', level], { encoding: 'utf8' });
      assert.equal(run.status, 0, run.stderr);
    }
    fs.cpSync(path.join(path.dirname(cli), 'web', 'vendor'), path.join(root, 'vendor'),
              { recursive: true });
    fs.writeFileSync(path.join(root, 'view.html'), `<!doctype html><meta charset="utf-8">
      <link rel="icon" href="data:,"><div id="v" style="width:1000px;height:300px"></div>
      <script src="vendor/openseadragon/openseadragon.min.js"></script>
      <script>OpenSeadragon({ id: 'v', prefixUrl: 'vendor/openseadragon/images/', drawer: 'canvas',
        degrees: 270,  // the strip lies along the colon, as in the viewer
        tileSources: new URLSearchParams(location.search).get('src') });</script>`);
    const files = await staticServer(root);
    const url = `http://127.0.0.1:${files.address().port}`;
    try {
      for (const [name, src] of [['iiif', 'colon-iiif/segment-1/info.json'], ['dzi', 'dzi/segment-1/colon.dzi']]) {
        const viewer = await browser.newPage({ viewport: { width: 1100, height: 400 } });
        const tiles = [];
        viewer.on('response', (r) => { if (r.url().endsWith('.jpg')) tiles.push(r.status()); });
        await viewer.goto(`${url}/view.html?src=${src}`);
        await viewer.waitForFunction(() => document.querySelector('#v .openseadragon-canvas canvas'));
        await eventually(async () => await drawnFraction(viewer, '#v .openseadragon-canvas canvas') > 0.05,
                         `the ${name} pyramid was drawn`);
        assert.ok(tiles.length > 0 && tiles.every((status) => status === 200), `${name}: ${tiles}`);
        await viewer.screenshot({ path: path.join(output, `10-prerendered-${name}.png`) });
        await viewer.close();
      }
    } finally {
      files.close();
    }
  });

  it('logged no console errors', () => {
    assert.deepEqual(consoleErrors.filter((e) => !/status of 401/.test(e)), []);
  });
});

// A colon collapsed in the sigmoid flattens into two segments: the viewer lays both out in rows,
// states the gap between them, shows the rectum end in 3D at once, and a finding placed in the
// second segment is found again through the findings list.
describe('a collapsed colon in the viewer', { timeout: 900000 }, () => {
  let work, server, base, browser, page, studyId;
  const consoleErrors = [];

  before(async () => {
    ({ work, server, base, studyId, browser, page } =
      await readyStudyInChromium('colonflat-web-collapsed-', ['--collapsed'], consoleErrors));
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await stopServer(server);
    if (work) fs.rmSync(work, { recursive: true, force: true });
  });

  it('fills the screen with rows of every segment, states the gap, shows the rectum end in 3D', async () => {
    await page.goto(`${base}/#/study/${studyId}`);
    const buttons = page.locator('#segments button');
    await eventually(async () => await buttons.count() === 2, 'two segment buttons');
    assert.match(await page.locator('#segments .gap').innerText(), /collapsed: \d+ mm not visible/);
    await eventually(async () => /\bon\b/.test(await buttons.nth(0).getAttribute('class')),
                     'segment 1 is in view');
    await imageLoaded(page, '#view3d');  // no click: the linked views start at the rectum end
    assert.match(await page.locator('#where').innerText(), /segment 1/);
    await eventually(async () => await drawnFraction(page) > 0.5, 'the rows fill the view');
    // Both segments are laid out, each starting a row of its own.
    for (const segment of [1, 2])
      assert.ok(await page.locator(`#flat-view .cut-line[data-segment="${segment}"]`).count() >= 2,
                `segment ${segment} is laid out`);
    await page.screenshot({ path: path.join(output, '10-collapsed-rows.png') });
  });

  it('places a finding in the second segment and finds it again from the list', async () => {
    const second = page.locator('#segments button[data-segment="2"]');
    await second.click();
    await eventually(async () => /\bon\b/.test(await second.getAttribute('class')), 'segment 2 is shown');
    const firstRow = await page.locator('#flat-view .cut-line[data-segment="2"]').first()
      .getAttribute('data-row');
    await page.waitForTimeout(1500);  // the view has panned to segment 2
    const at = await rowCentre(page, { segment: 2, row: firstRow });
    await page.locator('#label').fill('polyp in segment 2');
    await page.locator('[data-tool="mark"]').click();
    await page.mouse.click(at.x, at.y);
    await eventually(async () => (await api(base, `/api/v1/studies/${studyId}/annotations`))
      .body.annotations.length === 1, 'the finding was stored');
    const [finding] = (await api(base, `/api/v1/studies/${studyId}/annotations`)).body.annotations;
    assert.equal(finding.segment, 2);
    const marker = page.locator(`#flat-view .finding[data-key="finding-${finding.id}"]`).first();
    const inView = async () => {
      const [box, flat] = [await marker.boundingBox(), await page.locator('#flat-view').boundingBox()];
      return box && box.x >= flat.x && box.x <= flat.x + flat.width && box.y >= flat.y &&
             box.y <= flat.y + flat.height;
    };
    await eventually(inView, 'the finding is marked where it was clicked');
    await page.locator('#segments button[data-segment="1"]').click();
    await eventually(async () => !(await inView()), 'segment 1 brought into view');
    await page.locator(`#findings li[data-id="${finding.id}"]`).click();
    await eventually(inView, 'selecting the finding brought it into view');
    await eventually(async () => /\bon\b/.test(await second.getAttribute('class')),
                     'the segment bar shows segment 2 in view');
    assert.match(await page.locator(`#findings li[data-id="${finding.id}"]`).innerText(), /segment 2/);
    await page.screenshot({ path: path.join(output, '11-collapsed-finding-in-segment-2.png') });
  });

  it('logged no console errors', () => {
    assert.deepEqual(consoleErrors.filter((e) => !/status of 401/.test(e)), []);
  });
});

// An exam: the supine and prone scans of one phantom patient (one StudyInstanceUID) flattened
// and registered by the server; the viewer shows them one above the other, a finding marked on
// the supine image appears on the prone one as the predicted region the server computes, and a
// click on either puts the linked cursor on the other.
describe('an exam in the viewer: supine above prone', { timeout: 900000 }, () => {
  let work, server, base, browser, page, examId, supine, prone;
  const consoleErrors = [];

  before(async () => {
    fs.mkdirSync(output, { recursive: true });
    work = fs.mkdtempSync(path.join(os.tmpdir(), 'colonflat-web-exam-'));
    for (const position of ['supine', 'prone']) {
      const phantom = spawnSync(cli, ['phantom', '--out', path.join(work, position), '--size',
                                      'small', '--position', position], { stdio: 'ignore' });
      assert.equal(phantom.status, 0, `colonflat phantom --position ${position} failed`);
    }
    ({ server, base } = await startServer(work));
    supine = await createStudy(base, 'supine/dicom');
    prone = await createStudy(base, 'prone/dicom');
    await waitStatus(base, supine, ['ready']);
    examId = (await waitStatus(base, prone, ['ready'])).exam;
    await eventually(async () => {
      const exam = (await api(base, `/api/v1/exams/${examId}`)).body;
      assert.notEqual(exam.status, 'failed', JSON.stringify(exam));
      return exam.status === 'ready';
    }, 'the exam is registered', 300);
    browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true,
                                      args: CHROMIUM_FLAGS });
    page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
    page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
    page.on('pageerror', (e) => consoleErrors.push(String(e)));
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) await stopServer(server);
    if (work) fs.rmSync(work, { recursive: true, force: true });
  });

  it('lists the exam and opens its two series one above the other', async () => {
    await page.goto(base + '/');
    const link = page.locator(`#exams tr[data-id="${examId}"] a`);
    await link.waitFor();
    assert.match(await link.innerText(), /supine \+ prone/);
    assert.match(await page.locator(`#exams tr[data-id="${examId}"]`).innerText(), /registered/);
    await link.click();
    for (const view of ['#exam-view-0', '#exam-view-1'])
      await eventually(async () => await page.locator(`${view} .cut-line`).count() >= 2,
                       `${view} is laid out`);
    assert.equal(await page.locator('#exam-name-0').innerText(), 'SUPINE');  // h2: upper case
    assert.equal(await page.locator('#exam-name-1').innerText(), 'PRONE');
    const [top, bottom] = [await page.locator('#exam-view-0').boundingBox(),
                           await page.locator('#exam-view-1').boundingBox()];
    assert.ok(top.y + top.height <= bottom.y + 1, 'supine above prone');
    await eventually(async () => await drawnFraction(page, '#exam-view-0 .openseadragon-canvas canvas') > 0.2 &&
                                 await drawnFraction(page, '#exam-view-1 .openseadragon-canvas canvas') > 0.2,
                     'both colons are drawn');
    await page.screenshot({ path: path.join(output, '20-exam.png') });
  });

  it('places a finding on the supine image and shows its predicted region on the prone image', async () => {
    await page.locator('[data-exam-tool="mark"]').click();
    const at = await rowCentre(page, { row: 0, view: '#exam-view-0' });
    await page.mouse.click(at.x, at.y);
    await eventually(async () => (await api(base, `/api/v1/studies/${supine}/annotations`))
      .body.annotations.length === 1, 'the finding was stored on the supine series');
    const [finding] = (await api(base, `/api/v1/studies/${supine}/annotations`)).body.annotations;
    const q = (await api(base, `/api/v1/exams/${examId}/correspond?from=${supine}` +
                               `&segment=${finding.segment}&u=${finding.u}&v=${finding.v}`)).body;
    assert.ok(q.visible, JSON.stringify(q));
    const region = page.locator(`#exam-view-1 .predicted[data-key="predicted-${finding.id}"]`).first();
    await region.waitFor();
    assert.equal(Number(await region.getAttribute('data-segment')), q.segment);
    // In view (the prone view went to it), round, and about the size of the uncertainty there.
    const inView = async () => {
      const [box, view] = [await region.boundingBox(), await page.locator('#exam-view-1').boundingBox()];
      return box && box.width > 4 && Math.abs(box.width - box.height) < 2 &&
             box.x + box.width / 2 >= view.x && box.x + box.width / 2 <= view.x + view.width &&
             box.y + box.height / 2 >= view.y && box.y + box.height / 2 <= view.y + view.height;
    };
    await eventually(inView, 'the predicted region is shown on the prone image');
    assert.match(await page.locator('#exam-status').innerText(),
                 new RegExp(`prone: ${(q.colon_mm / 10).toFixed(1)} cm .* within ${q.uncertainty_mm.toFixed(1)} mm`));
    await page.screenshot({ path: path.join(output, '21-exam-predicted-region.png') });
  });

  it('confirms the finding on the prone image: "Seen here" saves the verdict the report states', async () => {
    const [finding] = (await api(base, `/api/v1/studies/${supine}/annotations`)).body.annotations;
    assert.equal(await page.locator('#exam-finding').inputValue(), finding.id);
    await page.locator('#exam-seen').click();
    await eventually(async () => (await api(base, `/api/v1/studies/${supine}/annotations/${finding.id}`))
      .body.other_position?.seen === true, 'the verdict was stored on the annotation');
    const saved = (await api(base, `/api/v1/studies/${supine}/annotations/${finding.id}`)).body;
    assert.deepEqual(saved.other_position, { series: prone, position: 'prone', seen: true });
    assert.equal(saved.position, 'supine');
    for (const key of ['segment', 'u', 'v', 'label']) assert.equal(saved[key], finding[key], key);
    // The marks show it (the region drawn solid, the finding green) and the status line says it.
    await page.locator(`#exam-view-1 .predicted.seen[data-key="predicted-${finding.id}"]`).first().waitFor();
    await page.locator(`#exam-view-0 .finding.seen[data-key="finding-${finding.id}"]`).first().waitFor();
    assert.match(await page.locator('#exam-status').innerText(), /seen on supine and prone/);
    const report = (await api(base, `/api/v1/studies/${supine}/report`)).body;
    assert.equal(report.findings[0].positions, 'seen on supine and prone');
    await page.screenshot({ path: path.join(output, '22-exam-seen.png') });
    // The printable page says it too.
    const printable = await browser.newPage({ viewport: { width: 1280, height: 720 } });
    printable.on('pageerror', (e) => consoleErrors.push(String(e)));
    await printable.goto(`${base}/report.html#${supine}`);
    await printable.locator('#report tbody .positions').first().waitFor();
    assert.equal(await printable.locator('#report tbody .positions').first().innerText(),
                 'seen on supine and prone');
    await printable.close();
  });

  it('links the cursors: a click on the prone image marks the same wall on the supine image', async () => {
    await page.locator('[data-exam-tool="inspect"]').click();
    const at = await rowCentre(page, { row: 0, view: '#exam-view-1' });
    await page.mouse.click(at.x, at.y);
    await page.locator('#exam-view-1 .marker[data-key="cursor"]').first().waitFor();
    await page.locator('#exam-view-0 .predicted.cursor[data-key="cursor"]').first().waitFor();
    assert.match(await page.locator('#exam-status').innerText(), /^supine: /);
    // each series' endoluminal view: at the click on prone, at the corresponding wall on supine
    for (const id of ['#exam-3d-0', '#exam-3d-1']) {
      await page.locator(id).waitFor();
      await eventually(async () => (await page.locator(id).evaluate((img) => img.naturalWidth)) === 256,
                       `${id} shows a 256-pixel view`, 60);
    }
    await page.screenshot({ path: path.join(output, '23-exam-linked-3d.png') });
  });

  it('logged no console errors', () => {
    assert.deepEqual(consoleErrors, []);
  });
});
