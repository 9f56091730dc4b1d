// The 2D map: MapLibre GL with a style of our own that references no
// external tiles, fonts, glyphs or sprites (issue 11: no request leaves the
// machine) — a background and the scene's own GeoJSON layers, plus an
// optional raster tile URL the operator sets. Labels would need glyphs, so
// the map draws none; the lists beside it carry the text.
import * as maplibregl from 'maplibre-gl';
import type { GeoJSONSource, StyleSpecification } from 'maplibre-gl';
import 'maplibre-gl/dist/maplibre-gl.css';
// MapLibre 6 runs its tile work in a separate module worker file; Vite copies
// it into dist/assets and this tells MapLibre where (same origin, no CDN).
import workerUrl from 'maplibre-gl/dist/maplibre-gl-worker.mjs?url';
import type { FeatureCollection } from 'geojson';
import { BACKGROUND_COLOUR, FOOTPRINT_COLOUR } from './palette';
import { collectionBounds, emptyCollection } from './geo';

export const LAYER_SOURCES = ['scenes', 'footprints', 'rois', 'routes', 'viewpoints'] as const;
export type LayerSource = (typeof LAYER_SOURCES)[number];

/** The map style: only local sources; `tileUrl` (an {z}/{x}/{y} template) adds a raster basemap. */
export function blankStyle(tileUrl = ''): StyleSpecification {
  const style: StyleSpecification = {
    version: 8,
    sources: {},
    layers: [{ id: 'background', type: 'background', paint: { 'background-color': BACKGROUND_COLOUR } }],
  };
  if (tileUrl) {
    style.sources.basemap = { type: 'raster', tiles: [tileUrl], tileSize: 256 };
    style.layers.push({ id: 'basemap', type: 'raster', source: 'basemap' });
  }
  for (const s of LAYER_SOURCES) style.sources[s] = { type: 'geojson', data: emptyCollection() };
  style.layers.push(
    { id: 'scenes-fill', type: 'fill', source: 'scenes', paint: { 'fill-color': FOOTPRINT_COLOUR, 'fill-opacity': 0.08 } },
    { id: 'scenes-line', type: 'line', source: 'scenes', paint: { 'line-color': FOOTPRINT_COLOUR, 'line-width': 1.5, 'line-dasharray': [3, 2] } },
    // The scenes' own footprints (GET /scenes/{id}/footprints), below ROIs and
    // routes; a point cloud's covered area only tinted.
    { id: 'footprints-fill', type: 'fill', source: 'footprints', filter: ['in', ['geometry-type'], ['literal', ['Polygon', 'MultiPolygon']]], paint: { 'fill-color': FOOTPRINT_COLOUR, 'fill-opacity': ['match', ['get', 'source'], ['point-coverage', 'bbox'], 0.06, 0.25] } },
    { id: 'footprints-line', type: 'line', source: 'footprints', paint: { 'line-color': FOOTPRINT_COLOUR, 'line-width': 1 } },
    { id: 'footprints-point', type: 'circle', source: 'footprints', filter: ['in', ['geometry-type'], ['literal', ['Point', 'MultiPoint']]], paint: { 'circle-color': FOOTPRINT_COLOUR, 'circle-radius': 3 } },
    { id: 'rois-fill', type: 'fill', source: 'rois', paint: { 'fill-color': ['get', 'colour'], 'fill-opacity': 0.45 } },
    { id: 'rois-line', type: 'line', source: 'rois', paint: { 'line-color': ['get', 'colour'], 'line-width': 1.5 } },
    { id: 'routes-line', type: 'line', source: 'routes', layout: { 'line-join': 'round', 'line-cap': 'round' }, paint: { 'line-color': ['get', 'colour'], 'line-width': 3 } },
    { id: 'viewpoints-circle', type: 'circle', source: 'viewpoints', paint: { 'circle-color': ['get', 'colour'], 'circle-radius': 4, 'circle-stroke-color': '#FFFFFF', 'circle-stroke-width': 1 } },
  );
  return style;
}

maplibregl.setWorkerUrl(workerUrl);

export class Map2D {
  readonly map: maplibregl.Map;
  /** What each source holds, for the lists beside the map and the browser tests. */
  readonly data: Record<LayerSource, FeatureCollection> = {
    scenes: emptyCollection(),
    footprints: emptyCollection(),
    rois: emptyCollection(),
    routes: emptyCollection(),
    viewpoints: emptyCollection(),
  };
  private ready: Promise<void>;

  constructor(container: HTMLElement, tileUrl: string) {
    this.map = new maplibregl.Map({
      container,
      style: blankStyle(tileUrl),
      center: [4.36, 52.0],
      zoom: 3,
      attributionControl: false,
      // Keeps the canvas readable for screenshots and tests.
      canvasContextAttributes: { preserveDrawingBuffer: true },
    });
    this.map.addControl(new maplibregl.NavigationControl({ showCompass: true }), 'top-right');
    this.map.addControl(new maplibregl.ScaleControl({ unit: 'metric' }), 'bottom-left');
    this.ready = new Promise((r) => this.map.once('load', () => r()));
  }

  async set(source: LayerSource, fc: FeatureCollection): Promise<void> {
    this.data[source] = fc;
    await this.ready;
    (this.map.getSource(source) as GeoJSONSource).setData(fc);
  }

  /** Fits the view to whatever is drawn. */
  async fit(): Promise<void> {
    await this.ready;
    const b = collectionBounds(this.data.scenes, this.data.footprints, this.data.rois, this.data.routes, this.data.viewpoints);
    if (!b) return;
    this.map.fitBounds(b, { padding: 40, maxZoom: 19, duration: 0 });
  }

  /** Features of a layer drawn in the viewport now (map.queryRenderedFeatures). */
  renderedCount(layer: string): number {
    return this.map.getLayer(layer) ? this.map.queryRenderedFeatures({ layers: [layer] }).length : 0;
  }
}
