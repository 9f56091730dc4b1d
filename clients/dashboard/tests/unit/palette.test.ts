import { existsSync, readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import palette from '../../src/palette.json';
import { DRONE_COLOURS, droneColour, hexToRgb } from '../../src/palette';

// Relative luminance and contrast ratio, WCAG 2.1 sec. 1.4.11 / G17.
function luminance(hex: string): number {
  const [r, g, b] = hexToRgb(hex).map((c) => {
    const s = c / 255;
    return s <= 0.03928 ? s / 12.92 : ((s + 0.055) / 1.055) ** 2.4;
  });
  return 0.2126 * r + 0.7152 * g + 0.0722 * b;
}
const contrast = (a: string, b: string) => {
  const [hi, lo] = [luminance(a), luminance(b)].sort((x, y) => y - x);
  return (hi + 0.05) / (lo + 0.05);
};

describe('palette', () => {
  it('is the eight Okabe-Ito colours, distinct, #RRGGBB', () => {
    expect(DRONE_COLOURS).toHaveLength(8);
    expect(new Set(DRONE_COLOURS.map((c) => c.toUpperCase())).size).toBe(8);
    for (const c of [...DRONE_COLOURS, palette.background, palette.footprint, palette.roi.no_data, palette.roi.outlier]) {
      expect(c).toMatch(/^#[0-9A-F]{6}$/);
    }
  });
  it('gives each drone its colour and wraps', () => {
    expect(droneColour(0)).toBe('#0072B2');
    expect(droneColour(1)).toBe('#D55E00');
    expect(droneColour(2)).toBe('#009E73');
    expect(droneColour(8)).toBe(droneColour(0));
    expect(droneColour(-1)).toBe(droneColour(0));
    expect(droneColour(Number.NaN)).toBe(droneColour(0));
  });
  it('keeps the first three drone colours visible on the map background (3:1, WCAG non-text)', () => {
    for (const c of DRONE_COLOURS.slice(0, 3)) expect(contrast(c, palette.background)).toBeGreaterThanOrEqual(3);
  });
  it('rejects malformed colours', () => {
    expect(() => hexToRgb('#12345')).toThrow();
    expect(() => hexToRgb('blue')).toThrow();
    expect(hexToRgb('#0072B2')).toEqual([0, 114, 178]);
  });
});

// The mission preview PNG (core/report/palette.h, issue 11) draws drone k in
// the same colour; this fails when the two lists drift apart.
const previewPalette = new URL('../../../../core/report/palette.h', import.meta.url);
describe.runIf(existsSync(previewPalette))('palette of the mission preview', () => {
  it('lists the same colours in the same order', () => {
    const hex = [...readFileSync(previewPalette, 'utf8').matchAll(/"(#[0-9A-Fa-f]{6})"/g)].map((m) => m[1].toUpperCase());
    expect(hex).toEqual(DRONE_COLOURS.map((c) => c.toUpperCase()));
  });
});
