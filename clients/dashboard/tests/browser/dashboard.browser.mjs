// Browser test of the dashboard (issue 11 acceptance, docs/dashboard.md):
// starts a real vantaged with a temp SQLite data dir, the REST face on a
// free port and dist/ as its static dir; drives Debian's Chromium headless
// with playwright-core through what an operator does: upload the Delft
// sample, run `repair` and see the ROIs and the route drawn, run a 3-drone
// `route` job and see three coloured routes and the timeline, download a
// .plan and parse it. Screenshots go to --artifacts. Exits non-zero on the
// first failed check; skips nothing.
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, mkdirSync, readFileSync, rmSync, existsSync, writeFileSync } from 'node:fs';
import { createServer } from 'node:net';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
// --base URL: use a vantaged already serving the dashboard there (debugging)
// instead of starting one.
for (const k of ['dist', 'chromium', 'data', 'demo-waypoints', 'artifacts', ...(args.base ? [] : ['vantaged'])]) {
  if (!args[k]) throw new Error(`missing --${k}`);
}
const palette = JSON.parse(readFileSync(new URL('../../src/palette.json', import.meta.url), 'utf8'));
const T0 = Date.now();
const log = (...m) => console.log(`[${((Date.now() - T0) / 1000).toFixed(1)} s]`, ...m);
const check = (cond, what) => {
  if (!cond) throw new Error(`check failed: ${what}`);
  log(`ok: ${what}`);
};

mkdirSync(args.artifacts, { recursive: true });
const tmp = mkdtempSync(join(tmpdir(), 'vantage-dash-'));
let server;
let browser;
let page;

function freePort() {
  return new Promise((resolve, reject) => {
    const s = createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

async function startServer() {
  const help = execFileSync(args.vantaged, ['--help'], { encoding: 'utf8' });
  if (!help.includes('--http-listen')) throw new Error('vantaged has no --http-listen: the REST face (server/http) is not built in');
  const portFile = join(tmp, 'http-port');
  const usePortFile = help.includes('--http-port-file');
  const httpPort = usePortFile ? 0 : await freePort();
  const argv = [
    '--listen', '127.0.0.1:0', '--port-file', join(tmp, 'grpc-port'),
    '--data-dir', join(tmp, 'data'), '--workers', '2', '--log-level', 'warn',
    '--http-listen', `127.0.0.1:${httpPort}`, '--http-static-dir', args.dist,
  ];
  if (usePortFile) argv.push('--http-port-file', portFile);
  server = spawn(args.vantaged, argv, { stdio: ['ignore', 'inherit', 'pipe'] });
  let stderr = '';
  server.stderr.on('data', (d) => {
    stderr += d;
    if (stderr.length > 20000) stderr = stderr.slice(-20000);
  });
  server.on('exit', (code) => {
    if (code !== null && code !== 0) console.error(`vantaged exited ${code}\n${stderr}`);
  });
  for (let i = 0; i < 200; i++) {
    let port = httpPort;
    if (usePortFile && existsSync(portFile)) port = Number(readFileSync(portFile, 'utf8').trim());
    if (port) {
      try {
        const r = await fetch(`http://127.0.0.1:${port}/index.html`);
        if (r.ok) return `http://127.0.0.1:${port}`;
      } catch {
        /* not up yet */
      }
    }
    if (server.exitCode !== null) throw new Error(`vantaged exited: ${stderr}`);
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`vantaged did not serve the dashboard within 20 s: ${stderr}`);
}

/** Pixels of the map canvas that differ from the background colour, and per-drone-colour counts. */
async function canvasStats(page, selector, colours) {
  return page.evaluate(
    ({ selector, colours, background }) => {
      const src = document.querySelector(selector);
      const c = document.createElement('canvas');
      c.width = src.width;
      c.height = src.height;
      const ctx = c.getContext('2d');
      ctx.drawImage(src, 0, 0);
      const d = ctx.getImageData(0, 0, c.width, c.height).data;
      const hex = (h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16));
      const bg = hex(background);
      const cs = colours.map(hex);
      let nonBg = 0;
      const per = cs.map(() => 0);
      for (let i = 0; i < d.length; i += 4) {
        const px = [d[i], d[i + 1], d[i + 2]];
        if (Math.abs(px[0] - bg[0]) + Math.abs(px[1] - bg[1]) + Math.abs(px[2] - bg[2]) > 24) nonBg++;
        cs.forEach((col, k) => {
          if (Math.abs(px[0] - col[0]) + Math.abs(px[1] - col[1]) + Math.abs(px[2] - col[2]) < 40) per[k]++;
        });
      }
      return { total: d.length / 4, nonBg, per };
    },
    { selector, colours, background: palette.background },
  );
}

async function upload(page, file, kind, crs, name) {
  await page.setInputFiles('#up-file', file);
  await page.selectOption('#up-kind', kind);
  await page.fill('#up-crs', crs);
  await page.fill('#up-name', name);
  const before = await page.locator('#scene-list li').count();
  await page.click('#up-submit');
  await page.waitForFunction(
    ({ n, err }) => document.querySelectorAll('#scene-list li').length > n || document.querySelector(err).textContent,
    { n: before, err: '#up-error' },
    { timeout: 60000 },
  );
  const err = await page.textContent('#up-error');
  check(!err, `upload ${name} (${err || 'stored'})`);
  const id = (await page.textContent('#up-status')).replace(/^stored /, '');
  return id;
}

async function runJob(page, process, sceneIds, params) {
  await page.click('#tab-submit');
  await page.selectOption('#job-process', process);
  await page.waitForSelector('#param-seed');
  for (const id of sceneIds) await page.check(`#job-scene-${id}`);
  for (const [k, v] of Object.entries(params)) {
    const sel = `#param-${k}`;
    if ((await page.locator(sel).evaluate((e) => e.tagName)) === 'SELECT') await page.selectOption(sel, v);
    else await page.fill(sel, v);
  }
  const before = await page.textContent('#job-detail-title');
  await page.click('#job-submit');
  await page.waitForFunction((t) => document.querySelector('#job-detail-title').textContent !== t || document.querySelector('#job-error').textContent, before, { timeout: 30000 });
  await page.waitForFunction(() => /^(successful|failed|dismissed)/.test(document.querySelector('#job-status').dataset.status ?? '') || document.querySelector('#job-error').textContent, null, { timeout: 120000 });
  const err = await page.textContent('#job-error');
  check(!err, `submit ${process} (${err || 'accepted'})`);
  const status = await page.getAttribute('#job-status', 'data-status');
  check(status === 'successful', `${process} job successful (${await page.textContent('#job-status')})`);
  // Results, missions and layers arrive after the final event.
  await page.waitForFunction(() => document.querySelectorAll('#job-missions li').length > 0 || document.querySelector('#job-action-error').textContent, null, { timeout: 30000 });
  const aerr = await page.textContent('#job-action-error');
  check(!aerr, `results of ${process} loaded (${aerr || 'ok'})`);
  await page.waitForFunction(() => window.__vantage.map.map.loaded(), null, { timeout: 20000 });
}

async function main() {
  const base = args.base ?? (await startServer());
  log(`vantaged serves ${base}`);
  browser = await chromium.launch({
    executablePath: args.chromium,
    headless: true,
    // docs/dashboard.md: the closed network refuses Chromium's own background connections.
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  page = await context.newPage();
  const foreign = [];
  const consoleErrors = [];
  page.on('request', (r) => {
    const u = new URL(r.url());
    if (!['127.0.0.1', 'localhost'].includes(u.hostname) && !['data:', 'blob:'].includes(u.protocol)) foreign.push(r.url());
  });
  page.on('console', (m) => m.type() === 'error' && consoleErrors.push(m.text()));
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(base);
  await page.waitForSelector('#job-process option', { state: 'attached', timeout: 20000 });

  // Keyboard: the tabs move with the arrow keys.
  await page.focus('#tab-scenes');
  await page.keyboard.press('ArrowRight');
  check((await page.evaluate(() => document.activeElement.id)) === 'tab-submit', 'arrow key moves to the next tab');
  await page.keyboard.press('ArrowLeft');

  // --- upload the Delft sample (scripts/demo.sh) ---
  const delft = join(args.data, 'ahn3-delft');
  const city = await upload(page, join(delft, 'delft_lod1.city.json'), 'city-model', 'EPSG:7415', 'delft-lod1');
  const cloud = await upload(page, join(delft, 'ahn3_crop_84880_447480_100m.las'), 'point-cloud', 'EPSG:28992', 'ahn3-crop');
  const sceneCount = await page.evaluate(() => window.__vantage.data.scenes.features.length);
  check(sceneCount === 2, `both scene bboxes on the map (${sceneCount})`);
  // The scenes' own footprints: the city model's buildings, exactly the
  // features GET /scenes/{id}/footprints returns, drawn and counted in the
  // list; the LiDAR's covered area.
  const restFootprints = await page.evaluate(async (id) => {
    const r = await fetch(`/scenes/${id}/footprints`);
    return { type: r.headers.get('content-type'), n: (await r.json()).features.length };
  }, city);
  check(restFootprints.type === 'application/geo+json' && restFootprints.n > 0, `GET /scenes/{id}/footprints gives ${restFootprints.n} features`);
  await page.waitForFunction(
    ({ city, cloud }) => {
      const fs = window.__vantage.data.footprints.features;
      return fs.some((f) => f.properties.scene === city) && fs.some((f) => f.properties.scene === cloud);
    },
    { city, cloud },
    { timeout: 30000 },
  );
  const fp = await page.evaluate(({ city, cloud }) => {
    const fs = window.__vantage.data.footprints.features;
    return { city: fs.filter((f) => f.properties.scene === city).length, cloud: fs.filter((f) => f.properties.scene === cloud).length };
  }, { city, cloud });
  check(fp.city === restFootprints.n, `the footprints layer holds the city model's ${fp.city} footprints (REST: ${restFootprints.n})`);
  check(fp.cloud === 1, `the point cloud's covered area is one footprint (${fp.cloud})`);
  await page.waitForFunction(() => window.__vantage.rendered('footprints-fill') > 0, null, { timeout: 20000 });
  check(true, `footprints rendered (${await page.evaluate(() => window.__vantage.rendered('footprints-fill'))} in the viewport)`);
  await page.waitForSelector(`#scene-list li[data-scene="${city}"] .footprints[data-count]`, { timeout: 20000 });
  const listed = await page.getAttribute(`#scene-list li[data-scene="${city}"] .footprints`, 'data-count');
  check(Number(listed) === restFootprints.n, `the Scenes list shows the footprint count (${listed})`);
  const scenePx = await canvasStats(page, '#map canvas', [palette.footprint]);
  check(scenePx.nonBg > scenePx.total * 0.005, `scenes map not blank (${scenePx.nonBg} of ${scenePx.total} pixels drawn)`);
  await page.screenshot({ path: join(args.artifacts, '1-scenes.png') });

  // A bad value is refused next to its field, before anything is sent.
  await page.click('#tab-submit');
  await page.selectOption('#job-process', 'repair');
  await page.waitForSelector('#param-cell_size_m');
  await page.fill('#param-cell_size_m', '-1');
  // Enter submits the form from the field (keyboard use).
  await page.press('#param-cell_size_m', 'Enter');
  const fieldErr = await page.textContent('#param-cell_size_m-error');
  check(/must be in/.test(fieldErr), `invalid cell_size_m shown at the field ("${fieldErr}")`);
  check((await page.textContent('#job-error')) === 'fix the fields marked above', 'the job was not submitted');
  check((await page.evaluate(() => document.activeElement.id)) === 'param-cell_size_m', 'focus on the bad field');
  await page.fill('#param-cell_size_m', '');

  // --- repair ---
  await runJob(page, 'repair', [city, cloud], { seed: '1' });
  const rep = await page.evaluate(() => ({
    rois: window.__vantage.data.rois.features.length,
    routes: window.__vantage.data.routes.features.length,
    viewpoints: window.__vantage.data.viewpoints.features.length,
    rRois: window.__vantage.rendered('rois-fill'),
    rRoutes: window.__vantage.rendered('routes-line'),
    rViewpoints: window.__vantage.rendered('viewpoints-circle'),
  }));
  log('repair layers', JSON.stringify(rep));
  check(rep.rois > 0 && rep.rRois > 0, `ROIs in the source and rendered (${rep.rois} / ${rep.rRois})`);
  check(rep.routes === 1 && rep.rRoutes >= 1, `one repair route drawn (${rep.routes} / ${rep.rRoutes})`);
  check(rep.viewpoints > 0 && rep.rViewpoints > 0, `viewpoints drawn (${rep.viewpoints} / ${rep.rViewpoints})`);
  const repPx = await canvasStats(page, '#map canvas', [palette.colours[0], palette.roi.outlier]);
  check(repPx.nonBg > repPx.total * 0.005, `repair map not blank (${repPx.nonBg} of ${repPx.total} pixels drawn)`);
  check(repPx.per[0] > 50, `the route's colour is on the map (${repPx.per[0]} px)`);
  await page.screenshot({ path: join(args.artifacts, '2-repair.png') });

  // --- three-drone route (scripts/demo.sh's fleet) ---
  await page.click('#tab-scenes');
  const wp = await upload(page, args['demo-waypoints'], 'waypoints', 'EPSG:7415', 'delft-roofs');
  // The form's texts; the re-run below must show them again.
  const fleetParams = {
    uav_count: '3',
    objective: 'min_max',
    takeoff: '84900,447500,0;85100,447400,0;84900,447500,0',
    range_m: '450,400,450',
    time_budget_s: '2',
    seed: '1',
  };
  await runJob(page, 'route', [wp], fleetParams);
  const fleetJob = (await page.textContent('#job-detail-title')).replace(/^Job /, '');
  const fleet = await page.evaluate(() => {
    const v = window.__vantage;
    const rendered = v.map.map.queryRenderedFeatures({ layers: ['routes-line'] });
    return {
      routes: v.data.routes.features.map((f) => f.properties.colour),
      renderedUavs: [...new Set(rendered.map((f) => f.properties.uav))].sort(),
      bars: [...document.querySelectorAll('#timeline .tl-bar')].map((b) => [b.getAttribute('data-uav'), b.getAttribute('fill')]),
      warnings: document.querySelectorAll('#warnings li').length,
    };
  });
  log('fleet', JSON.stringify(fleet));
  check(fleet.routes.length === 3 && new Set(fleet.routes).size === 3, `three routes in three colours (${fleet.routes})`);
  check(JSON.stringify(fleet.routes) === JSON.stringify(palette.colours.slice(0, 3)), 'the routes have the palette colours of drones 0, 1, 2');
  check(fleet.renderedUavs.length === 3, `all three routes rendered (${fleet.renderedUavs})`);
  check(new Set(fleet.bars.map((b) => b[0])).size === 3, `timeline has a row per drone (${fleet.bars.length} bars)`);
  check(fleet.warnings >= 1, 'the separation line under the timeline is shown');
  const px = await canvasStats(page, '#map canvas', palette.colours.slice(0, 3));
  check(px.nonBg > px.total * 0.003, `route map not blank (${px.nonBg} px drawn)`);
  check(px.per.every((n) => n > 30), `each drone colour is on the map (${px.per})`);
  await page.screenshot({ path: join(args.artifacts, '3-fleet.png') });

  // --- download drone 0's QGC .plan and parse it ---
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#job-missions a[data-uav="0"][data-format="qgc-plan"]')]);
  const planPath = join(tmp, 'drone0.plan');
  await download.saveAs(planPath);
  const plan = JSON.parse(readFileSync(planPath, 'utf8'));
  const items = plan?.mission?.items ?? [];
  check(plan.fileType === 'Plan' && items.length > 2, `downloaded ${download.suggestedFilename()}: a QGC plan with ${items.length} items`);
  check(items.some((it) => it.command === 16), 'the plan has NAV_WAYPOINT items');

  // --- 3D view ---
  await page.click('#view-3d');
  await page.waitForTimeout(500);
  const c3 = await page.evaluate(() => window.__vantage.view3d());
  check(c3.routes === 3 && c3.frustums > 0, `3D: 3 routes, ${c3.frustums} frustums`);
  const px3 = await canvasStats(page, '#three canvas', palette.colours.slice(0, 3));
  check(px3.nonBg > px3.total * 0.002, `3D view not blank (${px3.nonBg} px)`);
  await page.screenshot({ path: join(args.artifacts, '4-3d.png') });
  await page.click('#view-2d');

  // --- the job list and a tablet-width view ---
  await page.click('#tab-jobs');
  await page.selectOption('#jobs-status', 'successful');
  await page.click('#jobs-filter button[type=submit]');
  await page.waitForFunction(() => document.querySelectorAll('#job-table tbody tr').length >= 2, null, { timeout: 10000 });
  check(true, 'job list filtered by status shows both jobs');
  await page.setViewportSize({ width: 820, height: 1180 });
  await page.waitForTimeout(300);
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  check(overflow <= 0, `no horizontal scrolling at tablet width (${overflow} px)`);
  await page.screenshot({ path: join(args.artifacts, '5-tablet.png'), fullPage: true });

  // --- Re-run with changes from another browser (no storage of its own):
  // the form is refilled from the server's statusInfo.inputs ---
  const other = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const page2 = await other.newPage();
  page2.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page2.goto(`${base}#job=${encodeURIComponent(fleetJob)}`);
  await page2.waitForFunction((id) => document.querySelector('#job-detail-title')?.textContent === `Job ${id}`, fleetJob, { timeout: 20000 });
  await page2.waitForFunction(() => (document.querySelector('#job-status')?.dataset.status ?? '') === 'successful', null, { timeout: 20000 });
  await page2.click('#job-rerun');
  await page2.waitForSelector('#param-uav_count');
  await page2.waitForFunction(() => document.querySelector('#param-uav_count').value === '3', null, { timeout: 10000 });
  const refilled = await page2.evaluate(() => ({
    process: document.querySelector('#job-process').value,
    uav_count: document.querySelector('#param-uav_count').value,
    objective: document.querySelector('#param-objective').value,
    takeoff: document.querySelector('#param-takeoff').value,
    range_m: document.querySelector('#param-range_m').value,
    time_budget_s: document.querySelector('#param-time_budget_s').value,
    seed: document.querySelector('#param-seed').value,
    separation_m: document.querySelector('#param-separation_m').value,
    scenes: [...document.querySelectorAll('#job-scenes input:checked')].map((c) => c.value),
  }));
  log('re-run form', JSON.stringify(refilled));
  check(
    JSON.stringify(refilled) ===
      JSON.stringify({ process: 'route', ...fleetParams, separation_m: '', scenes: [wp] }),
    'Re-run in another browser refills the form with the submitted params (and leaves the rest at the defaults)',
  );
  await other.close();

  check(foreign.length === 0, `no request left the machine (${foreign.slice(0, 3)})`);
  writeFileSync(join(args.artifacts, 'console-errors.txt'), consoleErrors.join('\n'));
  log(`done; console errors: ${consoleErrors.length}`);
}

let rc = 0;
try {
  await main();
} catch (e) {
  console.error(e);
  rc = 1;
  await page?.screenshot({ path: join(args.artifacts, 'failure.png'), fullPage: true }).catch(() => {});
} finally {
  await browser?.close().catch(() => {});
  if (server && server.exitCode === null) {
    server.kill('SIGTERM');
    await new Promise((r) => {
      const t = setTimeout(() => {
        server.kill('SIGKILL');
        r();
      }, 10000);
      server.once('exit', () => {
        clearTimeout(t);
        r();
      });
    });
  }
  rmSync(tmp, { recursive: true, force: true });
}
process.exit(rc);
