// The fleet dashboard: scenes, the job form, the job list and one job's
// live view over the REST face of vantaged (docs/dashboard.md).
import './style.css';
import { Api, ApiError, FINAL_STATUSES, jobStatus, loadSettings, saveSettings } from './api';
import { collectInputs, fieldsFromProcess, renderFields, type FieldSpec } from './schema_form';
import { watchJobEvents } from './sse';
import { footprintLayer, missionView, roiCollection, routeCollections, sceneBboxFeature, emptyCollection, type FootprintLayer, type MissionView } from './geo';
import { findJobResult, missionCount, renderTimeline, resultBody, timelineModel } from './results';
import { Map2D } from './map2d';
import { View3D } from './view3d';
import { droneColour } from './palette';
import { rerunForm, submittedParam } from './rerun';
import { arr, enumName, get, isObject, num, str } from './proto';
import type { Feature } from 'geojson';

const $ = <T extends HTMLElement = HTMLElement>(id: string) => document.getElementById(id) as T;

/** Mission formats of GET /jobs/{id}/missions/{uav}?f= (docs/mission-formats.md). */
export const MISSION_FORMATS = ['qgc-plan', 'mavlink-wpl', 'dji-wpml', 'litchi-csv', 'kml', 'geojson', 'csv', 'json'];

let settings = loadSettings();
const api = new Api('', () => settings);
const map = new Map2D($('map'), settings.tileUrl);
let view3d: View3D | undefined;
let scenes: unknown[] = [];
let processes: unknown[] = [];
let currentSpecs: FieldSpec[] = [];
let form: ReturnType<typeof renderFields> | undefined;
let currentJob = '';
/** The open job's statusInfo (GET /jobs/{id}): its submitted inputs. */
let currentInfo: unknown;
let watchAbort: AbortController | undefined;
let missions: MissionView[] = [];
let resultsShownFor = '';

/** What the browser tests read (docs/dashboard.md): the sources' data and rendered feature counts. */
const testHooks = {
  map,
  data: map.data,
  rendered: (layer: string) => map.renderedCount(layer),
  missions: () => missions,
  view3d: () => view3d?.counts,
  events: [] as unknown[],
};
(window as unknown as { __vantage: typeof testHooks }).__vantage = testHooks;

function showError(id: string, e: unknown): void {
  const el = $(id);
  el.textContent = e instanceof ApiError ? e.message : e ? String(e instanceof Error ? e.message : e) : '';
}

// ---- tabs (WAI-ARIA tabs pattern: arrow keys move between tabs) ----
const tabs = ['scenes', 'submit', 'jobs'];
function selectTab(name: string, focus = false): void {
  for (const t of tabs) {
    const tab = $(`tab-${t}`);
    const on = t === name;
    tab.setAttribute('aria-selected', String(on));
    tab.tabIndex = on ? 0 : -1;
    $(`panel-${t}`).hidden = !on;
    if (on && focus) tab.focus();
  }
  if (name === 'jobs') void refreshJobs();
}
for (const t of tabs) {
  const tab = $(`tab-${t}`);
  tab.addEventListener('click', () => selectTab(t));
  tab.addEventListener('keydown', (e) => {
    const i = tabs.indexOf(t);
    if (e.key === 'ArrowRight') selectTab(tabs[(i + 1) % tabs.length], true);
    else if (e.key === 'ArrowLeft') selectTab(tabs[(i + tabs.length - 1) % tabs.length], true);
    else return;
    e.preventDefault();
  });
}

// ---- settings ----
$<HTMLInputElement>('set-token').value = settings.token;
$<HTMLInputElement>('set-tiles').value = settings.tileUrl;
$('settings-form').addEventListener('submit', (e) => {
  e.preventDefault();
  const tileUrl = $<HTMLInputElement>('set-tiles').value.trim();
  if (tileUrl && !/\{z\}/.test(tileUrl)) {
    $('settings-error').textContent = 'the tile URL needs {z}, {x} and {y}';
    return;
  }
  const reloadMap = tileUrl !== settings.tileUrl;
  settings = { token: $<HTMLInputElement>('set-token').value.trim(), tileUrl };
  saveSettings(settings);
  $('settings-error').textContent = reloadMap ? 'saved; reloading the map' : 'saved';
  if (reloadMap) location.reload();
  else void boot();
});

// ---- scenes ----
// Footprints by scene id, fetched once: a stored scene never changes. A
// failed fetch is forgotten so that the next refresh asks again.
const footprintCache = new Map<string, Promise<FootprintLayer | Error>>();
let footprintGeneration = 0;

function sceneFootprints(s: unknown): Promise<FootprintLayer | Error> {
  const id = str(s, 'id');
  let p = footprintCache.get(id);
  if (!p) {
    p = api.footprints(id).then(
      (doc) => footprintLayer(doc, s),
      (e: unknown) => {
        footprintCache.delete(id);
        return e instanceof Error ? e : new Error(String(e));
      },
    );
    footprintCache.set(id, p);
  }
  return p;
}

function footprintText(r: FootprintLayer | Error): string {
  if (r instanceof Error) return `footprints unavailable (${r.message}); the map shows the bbox`;
  const n = `${r.count} footprint${r.count === 1 ? '' : 's'}${r.truncated ? ` of ${r.total}` : ''}`;
  return r.features ? n : `${n}; ${r.crs} cannot be placed on the map, which shows the bbox`;
}

function sceneLabel(s: unknown): string {
  return `${str(s, 'name') || str(s, 'id')} (${enumName(get(s, 'kind'), 'SCENE_KIND').replace('_', ' ')})`;
}

function renderScenes(): void {
  const list = $('scene-list');
  list.replaceChildren();
  for (const s of scenes) {
    const li = document.createElement('li');
    li.dataset.scene = str(s, 'id');
    const stats = get(s, 'stats');
    const bbox = get(stats, 'bbox');
    const counts = get(stats, 'counts');
    const b = (k: string) => num(get(bbox, k === 'min' ? 'min' : 'max'), 'x').toFixed(1);
    const h = document.createElement('h3');
    h.textContent = sceneLabel(s);
    const p = document.createElement('p');
    p.className = 'desc';
    const countText = isObject(counts) ? Object.entries(counts).map(([k, v]) => `${k} ${String(v)}`).join(', ') : '';
    p.textContent = `${str(s, 'id')} · ${str(s, 'crs')} · ${str(s, 'format')} · ${num(stats, 'element_count')} elements${countText ? ` (${countText})` : ''} · ${(num(s, 'size_bytes') / 1e6).toFixed(2)} MB`;
    const bb = document.createElement('p');
    bb.className = 'desc';
    if (isObject(bbox)) {
      const mn = get(bbox, 'min');
      const mx = get(bbox, 'max');
      bb.textContent = `bbox x ${num(mn, 'x').toFixed(1)}..${num(mx, 'x').toFixed(1)}, y ${num(mn, 'y').toFixed(1)}..${num(mx, 'y').toFixed(1)}, z ${num(mn, 'z').toFixed(1)}..${num(mx, 'z').toFixed(1)} m`;
    }
    void b;
    const fp = document.createElement('p');
    fp.className = 'desc footprints';
    fp.textContent = 'footprints: loading';
    void sceneFootprints(s).then((r) => {
      fp.textContent = footprintText(r);
      if (!(r instanceof Error)) fp.dataset.count = String(r.count);
    });
    const del = document.createElement('button');
    del.type = 'button';
    del.textContent = 'Delete';
    del.setAttribute('aria-label', `Delete scene ${str(s, 'name')}`);
    const err = document.createElement('span');
    err.className = 'error';
    err.setAttribute('role', 'alert');
    del.addEventListener('click', async () => {
      if (!confirm(`Delete scene ${sceneLabel(s)}?`)) return;
      try {
        await api.deleteScene(str(s, 'id'));
        footprintCache.delete(str(s, 'id'));
        await refreshScenes();
      } catch (e) {
        err.textContent = e instanceof Error ? e.message : String(e);
      }
    });
    li.append(h, p, bb, fp, del, err);
    list.append(li);
  }
  const feats = scenes.map(sceneBboxFeature).filter((f): f is Feature => f !== undefined);
  void map.set('scenes', { type: 'FeatureCollection', features: feats }).then(() => {
    if (!currentJob) void map.fit();
  });
  // Each scene's footprints where its CRS can be placed; the bbox above
  // stays for every scene (and is all a scene without footprints shows).
  const generation = ++footprintGeneration;
  void Promise.all(scenes.map(sceneFootprints)).then(async (layers) => {
    if (generation !== footprintGeneration) return;  // a newer list is drawn
    const features = layers.flatMap((l) => (l instanceof Error ? [] : (l.features ?? [])));
    await map.set('footprints', { type: 'FeatureCollection', features });
    if (!currentJob) void map.fit();
  });
  renderSceneChoices();
}

async function refreshScenes(): Promise<void> {
  try {
    const doc = await api.scenes();
    scenes = Array.isArray(doc) ? doc : arr(doc, 'scenes');
    $('scenes-error').textContent = '';
    renderScenes();
  } catch (e) {
    showError('scenes-error', e);
  }
}
$('scenes-refresh').addEventListener('click', () => void refreshScenes());

let uploadAbort: AbortController | undefined;
$('upload-form').addEventListener('submit', async (e) => {
  e.preventDefault();
  const file = $<HTMLInputElement>('up-file').files?.[0];
  const crs = $<HTMLInputElement>('up-crs').value.trim();
  $('up-error').textContent = '';
  if (!file) {
    $('up-error').textContent = 'choose a file';
    return;
  }
  if (!/^(EPSG:\d+|LOCAL)$/i.test(crs)) {
    $('up-error').textContent = 'CRS is EPSG:<code> or LOCAL';
    $('up-crs').focus();
    return;
  }
  const progress = $<HTMLProgressElement>('up-progress');
  progress.hidden = false;
  progress.value = 0;
  $<HTMLButtonElement>('up-submit').disabled = true;
  $('up-cancel').hidden = false;
  uploadAbort = new AbortController();
  const t0 = performance.now();
  try {
    const scene = await api.uploadScene(
      file,
      {
        kind: $<HTMLSelectElement>('up-kind').value,
        crs: crs.toUpperCase(),
        name: $<HTMLInputElement>('up-name').value.trim() || file.name,
        format: $<HTMLInputElement>('up-format').value.trim() || undefined,
        // The same key for a retry of the same file (issue 11: restartable uploads).
        idempotencyKey: `dash-${file.name}-${file.size}-${file.lastModified}`.slice(0, 128),
      },
      (sent, total) => {
        progress.value = total ? sent / total : 0;
        const s = (performance.now() - t0) / 1000;
        $('up-status').textContent = `${(sent / 1e6).toFixed(1)} of ${(total / 1e6).toFixed(1)} MB${sent >= total ? ', the server is checking the scene' : ` (${(sent / 1e6 / Math.max(s, 0.001)).toFixed(1)} MB/s)`}`;
      },
      uploadAbort.signal,
    );
    $('up-status').textContent = `stored ${str(scene, 'id')}`;
    await refreshScenes();
  } catch (err) {
    showError('up-error', err);
    $('up-status').textContent = '';
  } finally {
    progress.hidden = true;
    $<HTMLButtonElement>('up-submit').disabled = false;
    $('up-cancel').hidden = true;
  }
});
$('up-cancel').addEventListener('click', () => uploadAbort?.abort());

// ---- job form ----
function renderSceneChoices(selected: string[] = []): void {
  const fs = $('job-scenes');
  fs.querySelectorAll('div').forEach((d) => d.remove());
  for (const s of scenes) {
    const id = str(s, 'id');
    const d = document.createElement('div');
    const cb = document.createElement('input');
    cb.type = 'checkbox';
    cb.id = `job-scene-${id}`;
    cb.value = id;
    cb.checked = selected.includes(id);
    const l = document.createElement('label');
    l.htmlFor = cb.id;
    l.textContent = sceneLabel(s);
    d.append(cb, l);
    fs.append(d);
  }
}

async function loadProcessForm(id: string, initial: Record<string, unknown> = {}): Promise<void> {
  try {
    const desc = await api.process(id);
    $('job-process-desc').textContent = str(desc, 'description');
    currentSpecs = fieldsFromProcess(desc);
    form = renderFields($('job-params'), currentSpecs, initial);
    $('job-error').textContent = '';
  } catch (e) {
    showError('job-error', e);
  }
}

async function loadProcesses(): Promise<void> {
  try {
    const doc = await api.processes();
    processes = arr(doc, 'processes');
    const sel = $<HTMLSelectElement>('job-process');
    sel.replaceChildren();
    for (const p of processes) {
      const o = document.createElement('option');
      o.value = str(p, 'id');
      o.textContent = `${str(p, 'id')}: ${str(p, 'title')}`;
      sel.append(o);
    }
    if (processes.length) await loadProcessForm(sel.value);
  } catch (e) {
    showError('job-error', e);
  }
}
$('job-process').addEventListener('change', () => void loadProcessForm($<HTMLSelectElement>('job-process').value));

export function parseLabels(text: string): { labels: Record<string, string>; error?: string } {
  const labels: Record<string, string> = {};
  for (const part of text.split(',')) {
    const t = part.trim();
    if (!t) continue;
    const m = /^([a-z0-9_.-]{1,63})=(.*)$/.exec(t);
    if (!m) return { labels, error: `"${t}": key=value with a key of a-z 0-9 _ . - (at most 63)` };
    labels[m[1]] = m[2];
  }
  return { labels };
}

$('job-form').addEventListener('submit', async (e) => {
  e.preventDefault();
  if (!form) return;
  const proc = $<HTMLSelectElement>('job-process').value;
  const { inputs, errors } = collectInputs(currentSpecs, form.read());
  form.showErrors(errors);
  const sceneIds = [...$('job-scenes').querySelectorAll<HTMLInputElement>('input:checked')].map((c) => c.value);
  $('job-scenes-error').textContent = sceneIds.length ? '' : 'choose the scenes the job plans over';
  const lab = parseLabels($<HTMLInputElement>('job-labels').value);
  $('job-labels-error').textContent = lab.error ?? '';
  if (Object.keys(errors).length || !sceneIds.length || lab.error) {
    $('job-error').textContent = 'fix the fields marked above';
    return;
  }
  const btn = $<HTMLButtonElement>('job-submit');
  btn.disabled = true;
  $('job-error').textContent = '';
  try {
    const all = { scenes: sceneIds, ...inputs };
    const id = await api.execute(proc, all, lab.labels);
    await openJob(id);
  } catch (err) {
    if (err instanceof ApiError) {
      const fe = err.fieldErrors();
      form.showErrors(fe);
      if (fe.scenes) $('job-scenes-error').textContent = fe.scenes;
    }
    showError('job-error', err);
  } finally {
    btn.disabled = false;
  }
});

// ---- job list ----
async function refreshJobs(): Promise<void> {
  const q = new URLSearchParams();
  const status = $<HTMLSelectElement>('jobs-status').value;
  if (status) q.set('status', status);
  const lab = parseLabels($<HTMLInputElement>('jobs-labels').value);
  if (lab.error) {
    $('jobs-error').textContent = lab.error;
    return;
  }
  for (const [k, v] of Object.entries(lab.labels)) q.append('label', `${k}=${v}`);
  try {
    const doc = await api.jobs(q);
    const body = $('job-table').querySelector('tbody') as HTMLElement;
    body.replaceChildren();
    for (const j of arr(doc, 'jobs')) {
      const id = str(j, 'jobID') || str(j, 'id');
      const tr = document.createElement('tr');
      const a = document.createElement('a');
      a.href = `#job=${encodeURIComponent(id)}`;
      a.textContent = id;
      const cells = [a, str(j, 'processID') || str(j, 'type'), jobStatus(j), `${num(j, 'progress')} %`, str(j, 'created')];
      for (const c of cells) {
        const td = document.createElement('td');
        if (typeof c === 'string') td.textContent = c;
        else td.append(c);
        tr.append(td);
      }
      body.append(tr);
    }
    $('jobs-error').textContent = '';
  } catch (e) {
    showError('jobs-error', e);
  }
}
$('jobs-filter').addEventListener('submit', (e) => {
  e.preventDefault();
  void refreshJobs();
});

// ---- one job ----
const stages = new Map<string, { fraction: number; message: string }>();

function renderStages(): void {
  const ol = $('job-stages');
  ol.replaceChildren();
  for (const [stage, p] of stages) {
    const li = document.createElement('li');
    const label = document.createElement('span');
    label.textContent = `${stage} ${Math.round(p.fraction * 100)} %${p.message ? ` — ${p.message}` : ''}`;
    const bar = document.createElement('progress');
    bar.max = 1;
    bar.value = p.fraction;
    bar.setAttribute('aria-label', `stage ${stage}`);
    li.append(label, bar);
    ol.append(li);
  }
}

function setStatus(s: string, error = ''): void {
  const b = $('job-status');
  b.textContent = error ? `${s}: ${error}` : s;
  b.dataset.status = s;
  $<HTMLButtonElement>('job-cancel').disabled = FINAL_STATUSES.has(s);
  $<HTMLButtonElement>('job-delete').disabled = !FINAL_STATUSES.has(s);
}

async function openJob(id: string): Promise<void> {
  watchAbort?.abort();
  currentJob = id;
  resultsShownFor = '';
  setStatus('loading');
  if (location.hash !== `#job=${encodeURIComponent(id)}`) history.replaceState(null, '', `#job=${encodeURIComponent(id)}`);
  stages.clear();
  renderStages();
  missions = [];
  testHooks.events = [];
  $('job-missions').replaceChildren();
  $('job-summary').replaceChildren();
  $('timeline').replaceChildren();
  $('warnings').replaceChildren();
  $('job-action-error').textContent = '';
  await Promise.all([map.set('rois', emptyCollection()), map.set('routes', emptyCollection()), map.set('viewpoints', emptyCollection())]);
  $('job-detail').hidden = false;
  $('job-detail-title').textContent = `Job ${id}`;
  $('job-detail').scrollIntoView({ block: 'start' });
  let info: unknown;
  try {
    info = await api.job(id);
  } catch (e) {
    showError('job-action-error', e);
    return;
  }
  currentInfo = info;
  setStatus(jobStatus(info), str(info, 'message'));
  if (jobStatus(info) === 'successful') {
    await showResults(id);
    return;
  }
  watchAbort = new AbortController();
  const abort = watchAbort;
  void watchJobEvents(
    api.eventsUrl(id),
    {
      onEvent: (ev) => {
        testHooks.events.push(ev);
        const pr = get(ev, 'progress');
        if (pr) {
          stages.set(str(pr, 'stage') || 'job', { fraction: num(pr, 'fraction'), message: str(pr, 'message') });
          renderStages();
        }
        const st = get(ev, 'state');
        if (st) {
          const s = jobStatus({ state: str(st, 'state') });
          setStatus(s, str(st, 'message'));
          if (s === 'successful') void showResults(id);
        }
      },
      onStatus: (s, detail) => {
        $('job-stream').textContent = s === 'open' ? 'live' : s === 'ended' ? (detail ?? '') : `${s}${detail ? ` (${detail})` : ''}`;
      },
    },
    abort.signal,
    {
      token: settings.token,
      isDone: async () => {
        const j = await api.job(id);
        const s = jobStatus(j);
        setStatus(s, str(j, 'message'));
        if (s === 'successful') void showResults(id);
        return FINAL_STATUSES.has(s);
      },
    },
  );
}

async function showResults(id: string): Promise<void> {
  if (resultsShownFor === id) return;
  resultsShownFor = id;
  try {
    const doc = await api.results(id);
    const result = findJobResult(doc) ?? doc;
    const body = resultBody(result);
    const dl = $('job-summary');
    dl.replaceChildren();
    if (body) {
      for (const [k, v] of Object.entries(body.body as Record<string, unknown>)) {
        if (typeof v === 'object') continue;
        const dt = document.createElement('dt');
        dt.textContent = k;
        const dd = document.createElement('dd');
        dd.textContent = typeof v === 'number' ? String(Math.round(v * 1000) / 1000) : String(v);
        dl.append(dt, dd);
      }
    }
    const n = missionCount(result);
    missions = (await Promise.all(Array.from({ length: n }, (_, i) => api.mission(id, i)))).map((m, i) => missionView(m, i));
    const { routes, viewpoints } = routeCollections(missions);
    let rois = emptyCollection();
    if (body?.kind === 'repair') {
      try {
        rois = roiCollection(JSON.parse(await api.text(`/jobs/${encodeURIComponent(id)}/artifacts/rois.geojson`)));
      } catch (e) {
        showError('map-error', e);
      }
    }
    await Promise.all([map.set('rois', rois), map.set('routes', routes), map.set('viewpoints', viewpoints)]);
    await map.fit();
    view3d?.show(missions);
    renderMissions(id);
    const sep = Number(submittedParam(currentInfo, 'separation_m') ?? currentSpecs.find((s) => s.name === 'separation_m')?.defaultValue ?? 10);
    const tl = timelineModel(result, missions, sep);
    renderTimeline($('timeline'), tl);
    const wl = $('warnings');
    wl.replaceChildren();
    for (const w of tl.warnings) {
      const li = document.createElement('li');
      li.textContent = `drones ${w.a} and ${w.b}: ${w.distanceM.toFixed(1)} m apart at ${w.atS.toFixed(0)} s (below ${sep} m${w.beforeM !== undefined ? `; ${w.beforeM.toFixed(1)} m before deconfliction` : ''})`;
      wl.append(li);
    }
    if (!tl.warnings.length && tl.rows.length > 1) {
      const li = document.createElement('li');
      li.className = 'ok';
      li.textContent = `every pair keeps ${sep} m${tl.minSeparationM !== undefined ? ` (closest ${tl.minSeparationM.toFixed(1)} m)` : ''}`;
      wl.append(li);
    }
    $('legend').replaceChildren(
      ...missions.map((m) => {
        const s = document.createElement('span');
        s.className = 'swatch';
        s.style.setProperty('--c', droneColour(m.uav));
        s.textContent = `drone ${m.uav}`;
        return s;
      }),
    );
    // The timeline took its height from the map: fit again to the final size.
    map.map.resize();
    await map.fit();
  } catch (e) {
    resultsShownFor = '';
    showError('job-action-error', e);
  }
}

function renderMissions(id: string): void {
  const ul = $('job-missions');
  ul.replaceChildren();
  for (const m of missions) {
    const li = document.createElement('li');
    li.style.setProperty('--c', m.colour);
    li.className = 'mission';
    const h = document.createElement('span');
    h.textContent = `drone ${m.uav}: ${m.waypoints.length} waypoints, ${m.lengthM.toFixed(0)} m, ${m.flightTimeS.toFixed(0)} s`;
    li.append(h);
    for (const f of MISSION_FORMATS) {
      const a = document.createElement('a');
      a.href = api.missionUrl(id, m.uav, f);
      a.textContent = f;
      a.setAttribute('download', '');
      a.dataset.format = f;
      a.dataset.uav = String(m.uav);
      a.setAttribute('aria-label', `Download drone ${m.uav} mission as ${f}`);
      // A link cannot carry the bearer token: with one set, fetch the file
      // and hand the browser a blob under the server's file name.
      a.addEventListener('click', async (e) => {
        if (!settings.token) return;
        e.preventDefault();
        try {
          const res = await api.request('GET', new URL(a.href).pathname + new URL(a.href).search);
          const cd = res.headers.get('Content-Disposition') ?? '';
          const name = /filename="?([^";]+)"?/.exec(cd)?.[1] ?? `${id}-uav${m.uav}.${f}`;
          const url = URL.createObjectURL(await res.blob());
          const tmp = document.createElement('a');
          tmp.href = url;
          tmp.download = name;
          tmp.click();
          setTimeout(() => URL.revokeObjectURL(url), 10000);
        } catch (err) {
          showError('job-action-error', err);
        }
      });
      li.append(' ', a);
    }
    ul.append(li);
  }
}

$('job-cancel').addEventListener('click', async () => {
  try {
    await api.dismiss(currentJob);
    setStatus('dismissed');
  } catch (e) {
    showError('job-action-error', e);
  }
});
$('job-delete').addEventListener('click', async () => {
  if (!confirm(`Delete job ${currentJob} with its missions and artifacts?`)) return;
  try {
    await api.dismiss(currentJob);
    $('job-detail').hidden = true;
    currentJob = '';
    history.replaceState(null, '', '#');
    await refreshJobs();
  } catch (e) {
    showError('job-action-error', e);
  }
});
$('job-rerun').addEventListener('click', async () => {
  // The server's record of what was submitted (statusInfo.inputs), so a
  // job from any browser or client is re-run with its own params.
  let info: unknown;
  try {
    info = await api.job(currentJob);
  } catch (e) {
    showError('job-action-error', e);
    return;
  }
  const { process: proc, inputs, labels } = rerunForm(info);
  selectTab('submit', true);
  const sel = $<HTMLSelectElement>('job-process');
  if (proc) sel.value = proc;
  await loadProcessForm(sel.value, inputs);
  renderSceneChoices((inputs.scenes as string[] | undefined) ?? []);
  $<HTMLInputElement>('job-labels').value = Object.entries(labels).map(([k, v]) => `${k}=${v}`).join(',');
});

// ---- 2D / 3D ----
function setView(three: boolean): void {
  $('view-2d').setAttribute('aria-pressed', String(!three));
  $('view-3d').setAttribute('aria-pressed', String(three));
  $('map').hidden = three;
  $('three').hidden = !three;
  if (three) {
    try {
      if (!view3d) view3d = new View3D($('three'));
      view3d.show(missions);
    } catch (e) {
      showError('map-error', e);
    }
  } else {
    map.map.resize();
  }
}
$('view-2d').addEventListener('click', () => setView(false));
$('view-3d').addEventListener('click', () => setView(true));

function fromHash(): void {
  const m = /^#job=(.+)$/.exec(location.hash);
  if (m && decodeURIComponent(m[1]) !== currentJob) void openJob(decodeURIComponent(m[1]));
}
window.addEventListener('hashchange', fromHash);

async function boot(): Promise<void> {
  await Promise.all([refreshScenes(), loadProcesses()]);
  fromHash();
}
void boot();
