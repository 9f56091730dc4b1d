// Drone colours shared with the C++ mission preview renderer (both read
// src/palette.json), so a drone has the same colour on screen and on paper.
import palette from './palette.json';

export const DRONE_COLOURS: readonly string[] = palette.colours;
export const ROI_COLOURS = palette.roi;
export const FOOTPRINT_COLOUR = palette.footprint;
export const BACKGROUND_COLOUR = palette.background;

/**
 * The colour of drone `uavIndex` (0-based); wraps after the palette ends,
 * a negative index counts as 0 (as core/report/palette.h's DroneColour).
 */
export function droneColour(uavIndex: number): string {
  const i = Math.max(0, Math.trunc(uavIndex) || 0);
  return DRONE_COLOURS[i % DRONE_COLOURS.length];
}

/** "#RRGGBB" -> [r, g, b] in 0..255. */
export function hexToRgb(hex: string): [number, number, number] {
  const m = /^#?([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i.exec(hex);
  if (!m) throw new Error(`not a #RRGGBB colour: ${hex}`);
  return [parseInt(m[1], 16), parseInt(m[2], 16), parseInt(m[3], 16)];
}
