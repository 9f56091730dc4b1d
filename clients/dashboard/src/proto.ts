// Access to protobuf-JSON objects whichever way the server printed field
// names: the proto3 JSON mapping writes lowerCamelCase, with
// preserving_proto_field_names the .proto's snake_case. The dashboard asks
// for the snake_case name and accepts both.

export type Json = unknown;
export type JsonObject = Record<string, unknown>;

export function camel(snake: string): string {
  return snake.replace(/_([a-z0-9])/g, (_, c: string) => c.toUpperCase());
}

export function isObject(v: unknown): v is JsonObject {
  return typeof v === 'object' && v !== null && !Array.isArray(v);
}

export function get(obj: unknown, snake: string): unknown {
  if (!isObject(obj)) return undefined;
  if (snake in obj) return obj[snake];
  const c = camel(snake);
  return c in obj ? obj[c] : undefined;
}

export function num(obj: unknown, snake: string, fallback = 0): number {
  const v = get(obj, snake);
  // int64 fields are strings in proto3 JSON.
  if (typeof v === 'number') return v;
  if (typeof v === 'string' && v.trim() !== '' && !Number.isNaN(Number(v))) return Number(v);
  return fallback;
}

export function optNum(obj: unknown, snake: string): number | undefined {
  const v = get(obj, snake);
  if (v === undefined || v === null) return undefined;
  const n = num(obj, snake, Number.NaN);
  return Number.isNaN(n) ? undefined : n;
}

export function str(obj: unknown, snake: string, fallback = ''): string {
  const v = get(obj, snake);
  return typeof v === 'string' ? v : v === undefined || v === null ? fallback : String(v);
}

export function arr(obj: unknown, snake: string): unknown[] {
  const v = get(obj, snake);
  return Array.isArray(v) ? v : [];
}

/** Enum value without its prefix, lowercase: "WAYPOINT_ROLE_SURVEY" -> "survey". */
export function enumName(v: unknown, prefix: string): string {
  if (typeof v !== 'string') return '';
  const p = prefix.endsWith('_') ? prefix : `${prefix}_`;
  return (v.startsWith(p) ? v.slice(p.length) : v).toLowerCase();
}
