// The job result from GET /jobs/{id}/results, whatever envelope the REST
// face puts around the JobResult message (OGC API - Processes allows a map
// of outputs): the first object that looks like a JobResult (it has
// `route`, `repair` or `reconstruct`) or a FleetSummary holder wins.
import { arr, get, isObject, num, optNum } from './proto';
import { droneColour } from './palette';
import type { MissionView } from './geo';

const KINDS = ['route', 'repair', 'reconstruct'] as const;

export function findJobResult(doc: unknown, depth = 0): Record<string, unknown> | undefined {
  if (!isObject(doc) || depth > 4) return undefined;
  if (KINDS.some((k) => isObject(doc[k]) && get(doc[k], 'fleet') !== undefined)) return doc;
  if (KINDS.some((k) => isObject(doc[k])) && ('mission_count' in doc || 'missionCount' in doc)) return doc;
  for (const v of Object.values(doc)) {
    const r = findJobResult(isObject(v) && 'value' in v ? v.value : v, depth + 1);
    if (r) return r;
  }
  return undefined;
}

/** The job kind's part of the result ({route: ...} -> that object). */
export function resultBody(result: unknown): { kind: string; body: unknown } | undefined {
  for (const k of KINDS) {
    const b = get(result, k);
    if (isObject(b)) return { kind: k, body: b };
  }
  return undefined;
}

export function fleetSummary(result: unknown): unknown {
  return get(resultBody(result)?.body, 'fleet');
}

export function missionCount(result: unknown): number {
  const n = optNum(result, 'mission_count');
  if (n !== undefined) return n;
  return num(fleetSummary(result), 'uav_count', 0);
}

export interface TimelineRow {
  uav: number;
  colour: string;
  flightTimeS: number;
  lengthM: number;
  /** Arrival times of the survey waypoints, seconds after the common start. */
  marks: number[];
  /** [start, end] seconds of each sortie. */
  sorties: [number, number][];
}

export interface SeparationWarning {
  a: number;
  b: number;
  distanceM: number;
  beforeM?: number;
  atS: number;
}

export interface TimelineModel {
  rows: TimelineRow[];
  warnings: SeparationWarning[];
  makespanS: number;
  minSeparationM?: number;
  separated: boolean;
}

/**
 * The timeline of every drone from the fleet summary (flight time, pair
 * separations) and, when loaded, the missions (waypoint ETAs, sorties).
 * A pair is a warning when its closest approach after deconfliction is
 * below `separationM` (the job's separation_m), each pair once.
 */
export function timelineModel(result: unknown, missions: MissionView[], separationM: number): TimelineModel {
  const fleet = fleetSummary(result);
  const drones = arr(fleet, 'drones');
  const byUav = new Map<number, MissionView>(missions.map((m) => [m.uav, m]));
  const rows: TimelineRow[] = [];
  const count = Math.max(drones.length, missions.length);
  const seen = new Set<number>();
  const addRow = (uav: number, d: unknown) => {
    if (seen.has(uav)) return;
    seen.add(uav);
    const m = byUav.get(uav);
    const flight = num(d, 'flight_time_s', m?.flightTimeS ?? 0);
    const marks = m ? m.waypoints.filter((w) => w.role === 'survey').map((w) => w.etaS) : [];
    const sorties: [number, number][] = [];
    if (m) {
      const bySortie = new Map<number, number[]>();
      for (const w of m.waypoints) {
        const l = bySortie.get(w.sortie) ?? [];
        l.push(w.etaS);
        bySortie.set(w.sortie, l);
      }
      for (const etas of [...bySortie.entries()].sort((x, y) => x[0] - y[0]).map((e) => e[1])) {
        sorties.push([Math.min(...etas), Math.max(...etas)]);
      }
    }
    if (sorties.length === 0) sorties.push([0, flight]);
    rows.push({ uav, colour: droneColour(uav), flightTimeS: flight, lengthM: num(d, 'length_m', m?.lengthM ?? 0), marks, sorties });
  };
  drones.forEach((d, i) => addRow(optNum(d, 'uav_index') ?? i, d));
  for (let i = 0; i < count; i++) if (!seen.has(i) && byUav.has(i)) addRow(i, undefined);
  rows.sort((x, y) => x.uav - y.uav);

  const warnings: SeparationWarning[] = [];
  const pairs = new Set<string>();
  drones.forEach((d, i) => {
    const a = optNum(d, 'uav_index') ?? i;
    for (const s of arr(d, 'separation')) {
      const b = num(s, 'other_uav');
      const key = a < b ? `${a}-${b}` : `${b}-${a}`;
      if (pairs.has(key)) continue;
      pairs.add(key);
      const dist = num(s, 'min_distance_m', Infinity);
      if (dist < separationM) {
        warnings.push({ a: Math.min(a, b), b: Math.max(a, b), distanceM: dist, beforeM: optNum(s, 'before_deconfliction_m'), atS: num(s, 'at_time_s') });
      }
    }
  });
  warnings.sort((x, y) => x.atS - y.atS);
  const makespan = num(fleet, 'makespan_s', Math.max(0, ...rows.map((r) => r.flightTimeS)));
  return {
    rows,
    warnings,
    makespanS: makespan,
    minSeparationM: optNum(fleet, 'min_separation_m'),
    separated: get(fleet, 'separated') !== false || warnings.length === 0,
  };
}

const SVG_NS = 'http://www.w3.org/2000/svg';

/** Draws the timeline as SVG: one bar per sortie, ticks at the photos, a red line at each warning. */
export function renderTimeline(container: HTMLElement, model: TimelineModel): void {
  const doc = container.ownerDocument;
  container.replaceChildren();
  const width = 900;
  const rowH = 26;
  const left = 70;
  const top = 8;
  const axisH = 22;
  const height = top + model.rows.length * rowH + axisH;
  const span = Math.max(1, model.makespanS, ...model.rows.map((r) => r.flightTimeS));
  const x = (t: number) => left + (t / span) * (width - left - 10);
  const svg = doc.createElementNS(SVG_NS, 'svg');
  svg.setAttribute('viewBox', `0 0 ${width} ${height}`);
  svg.setAttribute('role', 'img');
  svg.setAttribute('aria-label', `Timeline of ${model.rows.length} drones, ${model.warnings.length} separation warnings`);
  svg.classList.add('timeline-svg');
  const el = (name: string, attrs: Record<string, string | number>, text?: string) => {
    const e = doc.createElementNS(SVG_NS, name);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
    if (text !== undefined) e.textContent = text;
    svg.append(e);
    return e;
  };
  model.rows.forEach((r, i) => {
    const y = top + i * rowH;
    el('text', { x: 4, y: y + 17, class: 'tl-label' }, `drone ${r.uav}`);
    for (const [s, e] of r.sorties) {
      el('rect', { x: x(s), y: y + 4, width: Math.max(1, x(e) - x(s)), height: rowH - 8, fill: r.colour, 'data-uav': r.uav, class: 'tl-bar' });
    }
    for (const t of r.marks) el('line', { x1: x(t), x2: x(t), y1: y + 2, y2: y + 6, stroke: '#222', 'stroke-width': 1 });
  });
  for (const w of model.warnings) {
    el('line', { x1: x(w.atS), x2: x(w.atS), y1: top, y2: top + model.rows.length * rowH, stroke: '#C00000', 'stroke-width': 2, 'stroke-dasharray': '4 2', class: 'tl-warning' });
  }
  const axisY = top + model.rows.length * rowH + 14;
  for (let k = 0; k <= 5; k++) {
    const t = (span * k) / 5;
    el('text', { x: x(t), y: axisY, class: 'tl-axis', 'text-anchor': 'middle' }, `${Math.round(t)} s`);
  }
  container.append(svg);
}
