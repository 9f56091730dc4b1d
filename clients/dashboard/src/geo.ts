// GeoJSON for the map from what the REST face returns: scene bounding boxes
// and footprints (scene CRS -> WGS84 here), repair ROIs (rois.geojson is already RFC 7946
// WGS84), and each drone's route and viewpoints from its mission (the
// mission's waypoints carry WGS84 latitude/longitude when the scene CRS is
// geodetic; docs/mission-formats.md). Coordinates are [lon, lat] degrees.
import proj4 from 'proj4';
import type { Feature, FeatureCollection, Geometry } from 'geojson';
import { droneColour, ROI_COLOURS } from './palette';
import { arr, enumName, get, isObject, num, optNum, str } from './proto';

// Horizontal CRSs of the sample data and the common survey frames; the
// parameters are the EPSG registry's (towgs84 of EPSG:28992 is the
// Bessel -> ETRS89 7-parameter transformation EPSG:15739, good to ~1 m,
// enough to place a footprint on a map). Compound CRSs map to their
// horizontal part.
const DEFS: Record<string, string> = {
  'EPSG:28992':
    '+proj=sterea +lat_0=52.1561605555556 +lon_0=5.38763888888889 +k=0.9999079 +x_0=155000 +y_0=463000 +ellps=bessel +towgs84=565.417,50.3319,465.552,-0.398957,0.343988,-1.8774,4.0725 +units=m +no_defs',
  'EPSG:2056':
    '+proj=somerc +lat_0=46.9524055555556 +lon_0=7.43958333333333 +k_0=1 +x_0=2600000 +y_0=1200000 +ellps=bessel +towgs84=674.374,15.056,405.346,0,0,0,0 +units=m +no_defs',
  'EPSG:3857':
    '+proj=merc +a=6378137 +b=6378137 +lat_ts=0 +lon_0=0 +x_0=0 +y_0=0 +k=1 +units=m +nadgrids=@null +no_defs',
};
const COMPOUND: Record<string, string> = { 'EPSG:7415': 'EPSG:28992', 'EPSG:9907': 'EPSG:2056' };
const GEOGRAPHIC = new Set(['EPSG:4326', 'EPSG:4979', 'EPSG:4258', 'EPSG:4937', 'OGC:CRS84']);

/** The proj4 definition of a CRS the dashboard can place on the map, or undefined. */
export function projDefinition(crs: string): string | undefined {
  const c = COMPOUND[crs.toUpperCase()] ?? crs.toUpperCase();
  if (DEFS[c]) return DEFS[c];
  const m = /^EPSG:(326|327|258)(\d\d)$/.exec(c);
  if (m) {
    const zone = Number(m[2]);
    if (zone < 1 || zone > 60) return undefined;
    const south = m[1] === '327' ? ' +south' : '';
    const datum = m[1] === '258' ? '+ellps=GRS80 +towgs84=0,0,0' : '+datum=WGS84';
    return `+proj=utm +zone=${zone}${south} ${datum} +units=m +no_defs`;
  }
  return undefined;
}

export type ToLonLat = (x: number, y: number) => [number, number];

/** A converter from the CRS to [lon, lat], or undefined for LOCAL / unknown CRSs. */
export function toLonLat(crs: string): ToLonLat | undefined {
  if (GEOGRAPHIC.has(crs.toUpperCase())) return (x, y) => [x, y];
  const def = projDefinition(crs);
  if (!def) return undefined;
  const conv = proj4(def, 'WGS84');
  return (x, y) => {
    const [lon, lat] = conv.forward([x, y]);
    return [lon, lat];
  };
}

function feature(geometry: Geometry, properties: Record<string, unknown>): Feature {
  return { type: 'Feature', geometry, properties };
}

export function emptyCollection(): FeatureCollection {
  return { type: 'FeatureCollection', features: [] };
}

/** A scene's bounding box (Scene.stats.bbox, scene CRS) as a WGS84 polygon; undefined if it cannot be placed. */
export function sceneBboxFeature(scene: unknown): Feature | undefined {
  const bbox = get(get(scene, 'stats'), 'bbox');
  const min = get(bbox, 'min');
  const max = get(bbox, 'max');
  if (!isObject(min) || !isObject(max)) return undefined;
  const conv = toLonLat(str(scene, 'crs'));
  if (!conv) return undefined;
  const x0 = num(min, 'x');
  const y0 = num(min, 'y');
  const x1 = num(max, 'x');
  const y1 = num(max, 'y');
  if (!(x1 >= x0 && y1 >= y0)) return undefined;
  // Densify the edges: a projected box is not a lon/lat box.
  const ring: [number, number][] = [];
  const steps = 8;
  const edge = (ax: number, ay: number, bx: number, by: number) => {
    for (let i = 0; i < steps; i++) {
      const t = i / steps;
      ring.push(conv(ax + (bx - ax) * t, ay + (by - ay) * t));
    }
  };
  edge(x0, y0, x1, y0);
  edge(x1, y0, x1, y1);
  edge(x1, y1, x0, y1);
  edge(x0, y1, x0, y0);
  ring.push(ring[0]);
  return feature(
    { type: 'Polygon', coordinates: [ring] },
    { scene: str(scene, 'id'), name: str(scene, 'name'), kind: enumName(get(scene, 'kind'), 'SCENE_KIND') },
  );
}

/**
 * The CRS a GeoJSON document declares with the GeoJSON 2008 named-CRS
 * member ("urn:ogc:def:crs:EPSG::7415", "EPSG:7415",
 * "http://www.opengis.net/def/crs/EPSG/0/7415" -> "EPSG:7415"); "LOCAL" for
 * `"crs": null`; `fallback` when the member is missing or unreadable.
 */
export function geoJsonCrs(doc: unknown, fallback = ''): string {
  if (!isObject(doc) || !('crs' in doc)) return fallback;
  if (doc.crs === null) return 'LOCAL';
  const name = str(get(doc.crs, 'properties'), 'name');
  if (/CRS84$/i.test(name)) return 'OGC:CRS84';
  const m = /EPSG(?:::|:|\/0\/)(\d+)$/i.exec(name);
  return m ? `EPSG:${m[1]}` : fallback;
}

export interface FootprintLayer {
  /** The features in [lon, lat], or undefined when the CRS cannot be placed. */
  features: Feature[] | undefined;
  /** Features the answer holds, and the scene has (numberReturned / numberMatched). */
  count: number;
  total: number;
  truncated: boolean;
  crs: string;
}

// Converts every position of a GeoJSON geometry's coordinates; undefined if
// one is not a finite [x, y].
function mapPositions(c: unknown, conv: ToLonLat): unknown {
  if (!Array.isArray(c)) return undefined;
  if (typeof c[0] === 'number') {
    const [x, y] = c as number[];
    if (!Number.isFinite(x) || !Number.isFinite(y)) return undefined;
    return conv(x, y);
  }
  const out: unknown[] = [];
  for (const x of c) {
    const m = mapPositions(x, conv);
    if (m === undefined) return undefined;
    out.push(m);
  }
  return out;
}

const FOOTPRINT_TYPES = new Set(['Point', 'LineString', 'Polygon', 'MultiPolygon', 'MultiPoint', 'MultiLineString']);

/**
 * GET /scenes/{id}/footprints (a FeatureCollection in the scene CRS,
 * docs/rest.md) for the map: every position to [lon, lat], properties
 * `scene`, `id`, `name` (the scene's name) and `source` (buildings,
 * point-coverage, ...). Features of another geometry
 * type or with a bad position are skipped. `sceneCrs` is used when the
 * document declares none.
 */
export function footprintLayer(doc: unknown, scene: unknown): FootprintLayer {
  const crs = geoJsonCrs(doc, str(scene, 'crs'));
  const conv = toLonLat(crs);
  const all = arr(doc, 'features');
  const features: Feature[] = [];
  if (conv) {
    for (const f of all) {
      const g = get(f, 'geometry');
      const type = str(g, 'type');
      if (!FOOTPRINT_TYPES.has(type)) continue;
      const coordinates = mapPositions(get(g, 'coordinates'), conv);
      if (coordinates === undefined) continue;
      features.push(
        feature({ type, coordinates } as unknown as Geometry, {
          scene: str(scene, 'id'),
          id: str(get(f, 'properties'), 'id', str(f, 'id')),
          name: str(scene, 'name'),
          source: str(doc, 'source'),
        }),
      );
    }
  }
  return {
    features: conv ? features : undefined,
    count: optNum(doc, 'numberReturned') ?? all.length,
    total: optNum(doc, 'numberMatched') ?? all.length,
    truncated: get(doc, 'truncated') === true,
    crs,
  };
}

/** ROIs of a repair job (rois.geojson), each with the colour of its kind. */
export function roiCollection(geojson: unknown): FeatureCollection {
  const out = emptyCollection();
  for (const f of arr(geojson, 'features')) {
    if (!isObject(f) || !isObject(f.geometry)) continue;
    const props = isObject(f.properties) ? { ...f.properties } : {};
    const kind = String(props.kind ?? '').toLowerCase();
    props.colour = kind.includes('no_data') || kind.includes('nodata') ? ROI_COLOURS.no_data : ROI_COLOURS.outlier;
    out.features.push({ type: 'Feature', geometry: f.geometry as unknown as Geometry, properties: props });
  }
  return out;
}

export interface MissionWaypointView {
  lonLat?: [number, number];
  /** Scene (planning) CRS, metres. */
  xyz: [number, number, number];
  role: string;
  headingDeg: number;
  gimbalPitchDeg: number;
  etaS: number;
  sortie: number;
}

export interface MissionView {
  uav: number;
  colour: string;
  crs: string;
  lengthM: number;
  flightTimeS: number;
  waypoints: MissionWaypointView[];
}

/**
 * The parts of a mission the views draw: the vantage JSON mission format
 * (`?f=json`, core/mission/mission_io.cc: x, y, z on each waypoint, roles
 * "survey", ...) or the Mission message as proto3 JSON (a `position`
 * Vec3, WAYPOINT_ROLE_* enums).
 */
export function missionView(mission: unknown, fallbackUav: number): MissionView {
  const uav = optNum(mission, 'uav_index') ?? fallbackUav;
  const crs = str(mission, 'crs');
  const conv = toLonLat(crs);
  const wps: MissionWaypointView[] = arr(mission, 'waypoints').map((w) => {
    const p = get(w, 'position') ?? w;
    const xyz: [number, number, number] = [num(p, 'x'), num(p, 'y'), num(p, 'z')];
    let lonLat: [number, number] | undefined;
    if (get(w, 'has_geodetic') === true || optNum(w, 'latitude_deg') !== undefined) {
      lonLat = [num(w, 'longitude_deg'), num(w, 'latitude_deg')];
    } else if (conv) {
      lonLat = conv(xyz[0], xyz[1]);
    }
    return {
      lonLat,
      xyz,
      role: enumName(get(w, 'role'), 'WAYPOINT_ROLE') || 'survey',
      headingDeg: num(w, 'true_heading_deg', num(w, 'heading_deg')),
      gimbalPitchDeg: num(w, 'gimbal_pitch_deg', -90),
      etaS: num(w, 'eta_s'),
      sortie: num(w, 'sortie'),
    };
  });
  return {
    uav,
    colour: droneColour(uav),
    crs,
    lengthM: num(mission, 'length_m'),
    flightTimeS: num(mission, 'flight_time_s'),
    waypoints: wps,
  };
}

/** One LineString per drone (its whole flight) and one Point per survey waypoint (viewpoint). */
export function routeCollections(missions: MissionView[]): {
  routes: FeatureCollection;
  viewpoints: FeatureCollection;
} {
  const routes = emptyCollection();
  const viewpoints = emptyCollection();
  for (const m of missions) {
    const coords = m.waypoints.filter((w) => w.lonLat).map((w) => w.lonLat as [number, number]);
    if (coords.length >= 2) {
      routes.features.push(
        feature({ type: 'LineString', coordinates: coords }, { uav: m.uav, colour: m.colour, length_m: m.lengthM }),
      );
    }
    m.waypoints.forEach((w, i) => {
      if (!w.lonLat || w.role !== 'survey') return;
      viewpoints.features.push(
        feature({ type: 'Point', coordinates: w.lonLat }, { uav: m.uav, colour: m.colour, index: i, eta_s: w.etaS }),
      );
    });
  }
  return { routes, viewpoints };
}

/** [[west, south], [east, north]] of every coordinate in the collections, or undefined if empty. */
export function collectionBounds(...fcs: FeatureCollection[]): [[number, number], [number, number]] | undefined {
  let w = Infinity;
  let s = Infinity;
  let e = -Infinity;
  let n = -Infinity;
  const visit = (c: unknown): void => {
    if (!Array.isArray(c)) return;
    if (typeof c[0] === 'number' && typeof c[1] === 'number') {
      w = Math.min(w, c[0]);
      e = Math.max(e, c[0]);
      s = Math.min(s, c[1]);
      n = Math.max(n, c[1]);
      return;
    }
    for (const x of c) visit(x);
  };
  for (const fc of fcs) {
    for (const f of fc.features) {
      const g = f.geometry as { coordinates?: unknown } | null;
      if (g && 'coordinates' in g) visit(g.coordinates);
    }
  }
  return Number.isFinite(w) ? [[w, s], [e, n]] : undefined;
}
