import { describe, expect, it } from 'vitest';
import { collectionBounds, footprintLayer, geoJsonCrs, missionView, projDefinition, roiCollection, routeCollections, sceneBboxFeature, toLonLat } from '../../src/geo';
import { findJobResult, missionCount, timelineModel } from '../../src/results';
import { frustumCorners, viewDirection } from '../../src/view3d';

describe('CRS to WGS84', () => {
  it('places RD New (EPSG:28992 / 7415) points where they are', () => {
    // Amersfoort, the origin of RD: x 155000, y 463000 is 52.1551744 N, 5.38720621 E.
    const conv = toLonLat('EPSG:7415')!;
    const [lon, lat] = conv(155000, 463000);
    expect(lat).toBeCloseTo(52.15517, 4);
    expect(lon).toBeCloseTo(5.38721, 4);
    // The Delft sample, RD x 84880 y 447480: about 52.01 N 4.36 E.
    const [dlon, dlat] = conv(84880, 447480);
    expect(dlat).toBeGreaterThan(51.99);
    expect(dlat).toBeLessThan(52.03);
    expect(dlon).toBeGreaterThan(4.33);
    expect(dlon).toBeLessThan(4.39);
  });
  it('knows UTM zones and nothing it cannot place', () => {
    expect(projDefinition('EPSG:32631')).toContain('+zone=31');
    expect(projDefinition('EPSG:32761')).toBeUndefined();
    expect(projDefinition('EPSG:32731')).toContain('+south');
    expect(toLonLat('LOCAL')).toBeUndefined();
    expect(toLonLat('EPSG:999999')).toBeUndefined();
    const [lon, lat] = toLonLat('EPSG:32631')!(500000, 0);
    expect(lon).toBeCloseTo(3, 6);
    expect(lat).toBeCloseTo(0, 6);
  });
});

const scene = {
  id: 'scn-1',
  name: 'delft',
  kind: 'SCENE_KIND_CITY_MODEL',
  crs: 'EPSG:7415',
  stats: { bbox: { min: { x: 84800, y: 447400, z: -2 }, max: { x: 85000, y: 447600, z: 40 } }, elementCount: '160' },
};

describe('GeoJSON from results', () => {
  it('builds a closed densified bbox polygon and skips what it cannot place', () => {
    const f = sceneBboxFeature(scene)!;
    const ring = (f.geometry as { coordinates: number[][][] }).coordinates[0];
    expect(ring).toHaveLength(33);
    expect(ring[0]).toEqual(ring[32]);
    expect(f.properties).toMatchObject({ scene: 'scn-1', kind: 'city_model' });
    expect(sceneBboxFeature({ ...scene, crs: 'LOCAL' })).toBeUndefined();
    expect(sceneBboxFeature({ id: 'x' })).toBeUndefined();
    expect(sceneBboxFeature({ ...scene, stats: { bbox: { min: { x: 5, y: 0 }, max: { x: 1, y: 1 } } } })).toBeUndefined();
  });
  it('colours ROIs by kind and drops malformed features', () => {
    const fc = roiCollection({
      type: 'FeatureCollection',
      features: [
        { type: 'Feature', geometry: { type: 'Polygon', coordinates: [[[0, 0], [1, 0], [1, 1], [0, 0]]] }, properties: { kind: 'no_data' } },
        { type: 'Feature', geometry: { type: 'Polygon', coordinates: [[[0, 0], [1, 0], [1, 1], [0, 0]]] }, properties: { kind: 'ROI_KIND_OUTLIER' } },
        { type: 'Feature', geometry: null },
        'junk',
      ],
    });
    expect(fc.features.map((f) => f.properties!.colour)).toEqual(['#7F7F7F', '#D55E00']);
    expect(roiCollection(null).features).toEqual([]);
  });

  const mission = (uav: number, pts: number[][], camel = true) => ({
    [camel ? 'uavIndex' : 'uav_index']: uav,
    crs: 'EPSG:7415',
    lengthM: 100 * (uav + 1),
    flightTimeS: 60 * (uav + 1),
    waypoints: pts.map(([x, y, z, eta], i) => ({
      role: i === 0 ? 'WAYPOINT_ROLE_TAKEOFF' : i === pts.length - 1 ? 'WAYPOINT_ROLE_RETURN' : 'WAYPOINT_ROLE_SURVEY',
      position: { x, y, z },
      ...(camel ? { etaS: eta, sortie: 0 } : { eta_s: eta }),
    })),
  });

  it('makes one coloured route per drone and a point per viewpoint, snake or camel case', () => {
    const views = [
      missionView(mission(0, [[84900, 447500, 0, 0], [84910, 447500, 30, 10], [84920, 447510, 30, 20], [84900, 447500, 0, 30]]), 0),
      missionView(mission(1, [[85100, 447400, 0, 0], [85090, 447410, 30, 15], [85100, 447400, 0, 40]], false), 1),
      missionView({ uavIndex: 2, crs: 'LOCAL', waypoints: [{ position: { x: 0, y: 0, z: 0 } }, { position: { x: 1, y: 0, z: 0 } }] }, 2),
    ];
    const { routes, viewpoints } = routeCollections(views);
    expect(routes.features.map((f) => f.properties!.colour)).toEqual(['#0072B2', '#D55E00']);
    expect(viewpoints.features.map((f) => f.properties!.uav)).toEqual([0, 0, 1]);
    expect(views[1].waypoints[1].etaS).toBe(15);
    const b = collectionBounds(routes, viewpoints)!;
    expect(b[0][0]).toBeLessThan(b[1][0]);
    expect(collectionBounds(routeCollections([]).routes)).toBeUndefined();
    // Geodetic coordinates of the mission win over the CRS conversion.
    const g = missionView({ waypoints: [{ hasGeodetic: true, latitudeDeg: 52, longitudeDeg: 4.3, position: { x: 1, y: 2, z: 3 } }] }, 0);
    expect(g.waypoints[0].lonLat).toEqual([4.3, 52]);
  });

  it('builds the timeline with separation warnings once per pair', () => {
    const result = {
      route: {
        fleet: {
          uavCount: 3,
          makespanS: 120,
          minSeparationM: 4,
          separated: false,
          drones: [
            { uavIndex: 0, flightTimeS: 100, separation: [{ otherUav: 1, minDistanceM: 4, atTimeS: 50, beforeDeconflictionM: 2 }, { otherUav: 2, minDistanceM: 30, atTimeS: 10 }] },
            { uavIndex: 1, flightTimeS: 120, separation: [{ otherUav: 0, minDistanceM: 4, atTimeS: 50 }] },
            { uavIndex: 2, flightTimeS: 90, separation: [] },
          ],
        },
      },
      missionCount: 3,
    };
    const doc = { outputs: { result: { value: result } } };
    expect(findJobResult(doc)).toBe(result);
    expect(findJobResult({ nothing: 1 })).toBeUndefined();
    expect(missionCount(result)).toBe(3);
    const tl = timelineModel(result, [], 10);
    expect(tl.rows.map((r) => [r.uav, r.colour, r.flightTimeS])).toEqual([
      [0, '#0072B2', 100],
      [1, '#D55E00', 120],
      [2, '#009E73', 90],
    ]);
    expect(tl.warnings).toEqual([{ a: 0, b: 1, distanceM: 4, beforeM: 2, atS: 50 }]);
    expect(tl.separated).toBe(false);
    expect(timelineModel(result, [], 3).warnings).toEqual([]);
    expect(tl.makespanS).toBe(120);
  });
});

describe('3D frustums', () => {
  it('looks down at nadir and north at heading 0 / pitch 0', () => {
    const d = viewDirection(0, -90);
    expect(d[2]).toBeCloseTo(-1);
    expect(viewDirection(0, 0)).toEqual([0, 1, 0]);
    const e = viewDirection(90, 0);
    expect(e[0]).toBeCloseTo(1);
  });
  it('puts the far rectangle depth metres along the view', () => {
    const c = frustumCorners([0, 0, 10], 0, -90, 4);
    expect(c).toHaveLength(5);
    for (const p of c.slice(1)) expect(p[2]).toBeCloseTo(6);
    const xs = c.slice(1).map((p) => p[0]);
    expect(Math.max(...xs) - Math.min(...xs)).toBeCloseTo(2 * Math.tan(0.55) * 4);
  });
});

describe('problem details', () => {
  it('maps field violations to params', async () => {
    const { problemFrom } = await import('../../src/api');
    const e = problemFrom(400, 'Bad Request', JSON.stringify({ title: 'Bad Request', detail: 'bad params', violations: [{ field: 'repair.cell_size_m', description: 'must be in [0.05, 10]' }, { field: 'uav_count', description: 'too many' }] }));
    expect(e.message).toBe('Bad Request: bad params');
    expect(e.fieldErrors()).toEqual({ cell_size_m: 'must be in [0.05, 10]', uav_count: 'too many' });
    const t = problemFrom(502, 'Bad Gateway', '<html>oops</html>');
    expect(t.title).toBe('Bad Gateway');
    expect(t.detail).toBe('<html>oops</html>');
    expect(t.fieldErrors()).toEqual({});
  });
});

describe('the vantage JSON mission format (?f=json)', () => {
  it('reads x/y/z on the waypoint and plain role names', () => {
    const doc = {
      format: 'vantage-mission',
      crs: 'EPSG:7415',
      uav_index: 1,
      length_m: 812.5,
      flight_time_s: 301,
      waypoints: [
        { index: 0, role: 'takeoff', x: 84900, y: 447500, z: 0, eta_s: 0, sortie: 0, latitude_deg: 52.0, longitude_deg: 4.36 },
        { index: 1, role: 'survey', x: 84950, y: 447520, z: 36, true_heading_deg: 90, gimbal_pitch_deg: -90, eta_s: 20, sortie: 0 },
        { index: 2, role: 'return', x: 84900, y: 447500, z: 0, eta_s: 40, sortie: 0 },
      ],
    };
    const m = missionView(doc, 0);
    expect(m.uav).toBe(1);
    expect(m.colour).toBe('#D55E00');
    expect(m.waypoints.map((w) => w.role)).toEqual(['takeoff', 'survey', 'return']);
    expect(m.waypoints[1].xyz).toEqual([84950, 447520, 36]);
    expect(m.waypoints[1].headingDeg).toBe(90);
    expect(m.waypoints[0].lonLat).toEqual([4.36, 52.0]);
    // No geodetic coordinates: placed through the CRS.
    expect(m.waypoints[1].lonLat![1]).toBeCloseTo(52.0, 1);
    const { routes, viewpoints } = routeCollections([m]);
    expect(routes.features).toHaveLength(1);
    expect(viewpoints.features).toHaveLength(1);
  });
});

describe('scene footprints (GET /scenes/{id}/footprints) to map coordinates', () => {
  const ring = [
    [84900, 447500],
    [84920, 447500],
    [84920, 447510],
    [84900, 447510],
    [84900, 447500],
  ];
  const doc = {
    type: 'FeatureCollection',
    crs: { type: 'name', properties: { name: 'urn:ogc:def:crs:EPSG::7415' } },
    source: 'buildings',
    numberReturned: 5,
    numberMatched: 160,
    truncated: true,
    features: [
      { type: 'Feature', id: 'b1', geometry: { type: 'Polygon', coordinates: [ring] }, properties: { id: 'b1', scene: 'scn-1' } },
      { type: 'Feature', geometry: { type: 'MultiPolygon', coordinates: [[ring], [ring]] }, properties: { id: 'b2' } },
      { type: 'Feature', id: 'path', geometry: { type: 'LineString', coordinates: [[84900, 447500], [85000, 447600]] }, properties: {} },
      { type: 'Feature', geometry: { type: 'Point', coordinates: [84950, 447550] }, properties: { id: 'img-1' } },
      { type: 'Feature', geometry: { type: 'Point', coordinates: ['x', 447550] }, properties: { id: 'bad' } },
      { type: 'Feature', geometry: { type: 'GeometryCollection', geometries: [] }, properties: { id: 'gc' } },
      { type: 'Feature', geometry: null, properties: { id: 'none' } },
    ],
  };

  it('reads the named CRS in its spellings', () => {
    expect(geoJsonCrs(doc)).toBe('EPSG:7415');
    expect(geoJsonCrs({ crs: { type: 'name', properties: { name: 'EPSG:28992' } } })).toBe('EPSG:28992');
    expect(geoJsonCrs({ crs: { type: 'name', properties: { name: 'http://www.opengis.net/def/crs/EPSG/0/2056' } } })).toBe('EPSG:2056');
    expect(geoJsonCrs({ crs: { type: 'name', properties: { name: 'urn:ogc:def:crs:OGC:1.3:CRS84' } } })).toBe('OGC:CRS84');
    expect(geoJsonCrs({ crs: null })).toBe('LOCAL');
    expect(geoJsonCrs({}, 'EPSG:4326')).toBe('EPSG:4326');
    expect(geoJsonCrs({ crs: { type: 'link' } }, 'EPSG:4326')).toBe('EPSG:4326');
    expect(geoJsonCrs('not json', 'X')).toBe('X');
  });

  it('converts every position to lon/lat and keeps the ids', () => {
    const l = footprintLayer(doc, scene);
    expect(l.crs).toBe('EPSG:7415');
    expect(l.count).toBe(5);
    expect(l.total).toBe(160);
    expect(l.truncated).toBe(true);
    const fs = l.features!;
    expect(fs.map((f) => f.properties?.id)).toEqual(['b1', 'b2', 'path', 'img-1']);
    expect(fs.map((f) => f.geometry.type)).toEqual(['Polygon', 'MultiPolygon', 'LineString', 'Point']);
    for (const f of fs) {
      expect(f.properties).toMatchObject({ scene: 'scn-1', name: 'delft', source: 'buildings' });
    }
    const outer = (fs[0].geometry as { coordinates: number[][][] }).coordinates[0];
    expect(outer).toHaveLength(5);
    expect(outer[4]).toEqual(outer[0]);
    // The same conversion as the bbox's: the Delft sample near 52.01 N 4.36 E.
    const conv = toLonLat('EPSG:7415')!;
    expect(outer[1][0]).toBeCloseTo(conv(84920, 447500)[0], 9);
    expect(outer[1][1]).toBeCloseTo(conv(84920, 447500)[1], 9);
    expect(outer[1][1]).toBeGreaterThan(51.99);
    expect(outer[1][1]).toBeLessThan(52.03);
    // East of the first corner, as in RD.
    expect(outer[1][0]).toBeGreaterThan(outer[0][0]);
    const b = collectionBounds({ type: 'FeatureCollection', features: fs })!;
    expect(b[0][0]).toBeCloseTo(Math.min(conv(84900, 447500)[0], conv(84900, 447510)[0]), 9);
  });

  it('uses the scene CRS without a crs member; nothing to draw where it cannot be placed', () => {
    const bare: Record<string, unknown> = { ...doc };
    delete bare.crs;
    expect(footprintLayer(bare, scene).features).toHaveLength(4);
    const local = footprintLayer({ ...doc, crs: null }, scene);
    expect(local.features).toBeUndefined();
    expect(local.count).toBe(5);
    const empty = footprintLayer({ type: 'FeatureCollection' }, scene);
    expect(empty.features).toEqual([]);
    expect(empty.count).toBe(0);
    expect(empty.truncated).toBe(false);
  });
});
