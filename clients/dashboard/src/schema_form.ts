// The job form, generated from an OGC API - Processes process description
// (GET /processes/{id}: `inputs` as JSON Schema, OGC API - Processes Part 1
// sec. 7.11.2 / Requirement 11). Every param becomes one field with its
// default, unit and range; parsing and validation are pure functions so that
// the rules are unit tested without a DOM, and the same messages appear next
// to the field in the page.
import { get, isObject, str } from './proto';

export type FieldKind =
  | 'number'
  | 'integer'
  | 'boolean'
  | 'enum'
  | 'number_list'
  | 'integer_list'
  | 'vec3'
  | 'vec3_list'
  | 'string';

export interface FieldSpec {
  name: string;
  title: string;
  description: string;
  kind: FieldKind;
  unit: string;
  /** JSON default of the schema (undefined: none, the server decides). */
  defaultValue: unknown;
  min?: number;
  max?: number;
  exclusiveMin: boolean;
  exclusiveMax: boolean;
  choices: string[];
  required: boolean;
  /** How a vec3 is written: {"x","y","z"} (proto3 JSON of Vec3) or [x, y, z]. */
  vec3Style: 'object' | 'array';
}

function schemaType(schema: unknown): string {
  const t = get(schema, 'type');
  if (Array.isArray(t)) return String(t.find((x) => x !== 'null') ?? '');
  return typeof t === 'string' ? t : '';
}

function isVec3Schema(raw: unknown): 'object' | 'array' | undefined {
  if (!isObject(raw)) return undefined;
  const schema = mainAlternative(raw);
  const t = schemaType(schema);
  const props = get(schema, 'properties');
  if (t === 'object' && isObject(props) && 'x' in props && 'y' in props) return 'object';
  if (t === 'array' && (get(schema, 'minItems') === 3 || get(schema, 'maxItems') === 3)) {
    const items = get(schema, 'items');
    if (isObject(items) && ['number', 'integer'].includes(schemaType(items))) return 'array';
  }
  return undefined;
}

function numberOrUndefined(v: unknown): number | undefined {
  return typeof v === 'number' && Number.isFinite(v) ? v : undefined;
}

/**
 * The alternative of a oneOf/anyOf schema the form edits: the first one that
 * is not a plain string (vantaged offers vec3 lists as an array of {x,y,z}
 * or as the CLI's "x,y,z;x,y,z" text; the form writes the structured form).
 */
export function mainAlternative(schema: unknown): unknown {
  const alts = get(schema, 'oneOf') ?? get(schema, 'anyOf');
  if (!Array.isArray(alts) || alts.length === 0) return schema;
  const pick = alts.find((a) => schemaType(a) !== 'string') ?? alts[0];
  // Keep the outer default, description and unit.
  return { ...(schema as object), ...(pick as object), oneOf: undefined, anyOf: undefined };
}

/** One field from one input description ({title, description, schema, minOccurs, ...}). */
export function fieldFromInput(name: string, input: unknown): FieldSpec {
  const outer = get(input, 'schema') ?? {};
  const schema = mainAlternative(outer);
  const unit =
    str(input, 'x-unit') || str(outer, 'x-unit') || str(schema, 'x-unit') || str(schema, 'unit') || str(input, 'unit');
  const spec: FieldSpec = {
    name,
    title: str(input, 'title') || str(schema, 'title') || name,
    description: str(input, 'description') || str(schema, 'description'),
    kind: 'string',
    unit,
    defaultValue: get(schema, 'default'),
    exclusiveMin: false,
    exclusiveMax: false,
    choices: [],
    required: Number(get(input, 'minOccurs') ?? 0) > 0,
    vec3Style: 'object',
  };
  // JSON Schema 2020-12 (numbers) and draft 4 (booleans) exclusive bounds.
  const bounds = (s: unknown) => {
    const exMin = get(s, 'exclusiveMinimum');
    const exMax = get(s, 'exclusiveMaximum');
    if (typeof exMin === 'number') {
      spec.min = exMin;
      spec.exclusiveMin = true;
    } else {
      spec.min = numberOrUndefined(get(s, 'minimum'));
      spec.exclusiveMin = exMin === true;
    }
    if (typeof exMax === 'number') {
      spec.max = exMax;
      spec.exclusiveMax = true;
    } else {
      spec.max = numberOrUndefined(get(s, 'maximum'));
      spec.exclusiveMax = exMax === true;
    }
  };
  const t = schemaType(schema);
  const en = get(schema, 'enum');
  const v3 = isVec3Schema(schema);
  if (Array.isArray(en)) {
    spec.kind = 'enum';
    spec.choices = en.map(String);
  } else if (v3) {
    spec.kind = 'vec3';
    spec.vec3Style = v3;
  } else if (t === 'number') {
    spec.kind = 'number';
    bounds(schema);
  } else if (t === 'integer') {
    spec.kind = 'integer';
    bounds(schema);
  } else if (t === 'boolean') {
    spec.kind = 'boolean';
  } else if (t === 'array') {
    const items = mainAlternative(get(schema, 'items'));
    const iv3 = isVec3Schema(items);
    if (iv3) {
      spec.kind = 'vec3_list';
      spec.vec3Style = iv3;
    } else if (schemaType(items) === 'integer') {
      spec.kind = 'integer_list';
      bounds(items);
    } else {
      spec.kind = 'number_list';
      bounds(items);
    }
  }
  return spec;
}

/** Inputs the form has its own controls for (the scene picker, the labels field). */
const OWN_CONTROLS = new Set(['scenes', 'labels']);

/** The param fields of a process description, without the inputs of OWN_CONTROLS. */
export function fieldsFromProcess(process: unknown): FieldSpec[] {
  const inputs = get(process, 'inputs');
  const out: FieldSpec[] = [];
  if (Array.isArray(inputs)) {
    // OGC API - Processes 1.0 drafts listed inputs as an array with `id`.
    for (const inp of inputs) {
      const id = str(inp, 'id');
      if (id && !OWN_CONTROLS.has(id)) out.push(fieldFromInput(id, inp));
    }
  } else if (isObject(inputs)) {
    // The server's `x-order` (the registry's order: related params
    // together); inputs without one keep their place after those with one.
    const entries = Object.entries(inputs).filter(([name]) => !OWN_CONTROLS.has(name));
    const order = (inp: unknown): number => {
      const o = get(inp, 'x-order');
      return typeof o === 'number' && Number.isFinite(o) ? o : Number.MAX_SAFE_INTEGER;
    };
    entries.sort((a, b) => order(a[1]) - order(b[1]));
    for (const [name, inp] of entries) out.push(fieldFromInput(name, inp));
  }
  return out;
}

/** "[0.05, 10]", "(0, 3600]", ">= 0", "" (the notation of docs/job-types.md). */
export function rangeText(spec: FieldSpec): string {
  if (spec.min === undefined && spec.max === undefined) return '';
  if (spec.min !== undefined && spec.max !== undefined) {
    return `${spec.exclusiveMin ? '(' : '['}${spec.min}, ${spec.max}${spec.exclusiveMax ? ')' : ']'}`;
  }
  if (spec.min !== undefined) return `${spec.exclusiveMin ? '>' : '>='} ${spec.min}`;
  return `${spec.exclusiveMax ? '<' : '<='} ${spec.max}`;
}

function formatVec3(v: unknown): string {
  if (Array.isArray(v)) return v.join(',');
  if (isObject(v)) return [v.x ?? 0, v.y ?? 0, v.z ?? 0].join(',');
  return '';
}

/** A JSON value as the text a field shows (the CLI's --set spelling). */
export function textOf(spec: FieldSpec, v: unknown): string {
  if (v === undefined || v === null) return '';
  switch (spec.kind) {
    case 'vec3':
      return formatVec3(v);
    case 'vec3_list':
      return Array.isArray(v) ? v.map(formatVec3).join(';') : '';
    case 'number_list':
    case 'integer_list':
      return Array.isArray(v) ? v.join(',') : String(v);
    default:
      return String(v);
  }
}

/** The default as the text the field shows. */
export function defaultText(spec: FieldSpec): string {
  return textOf(spec, spec.defaultValue);
}

export interface Parsed {
  /** Absent when the field is left at its default (the param is then not sent). */
  value?: unknown;
  error?: string;
}

function checkRange(spec: FieldSpec, n: number): string | undefined {
  if (spec.min !== undefined && (spec.exclusiveMin ? n <= spec.min : n < spec.min)) {
    return `must be in ${rangeText(spec)}${spec.unit ? ` ${spec.unit}` : ''}`;
  }
  if (spec.max !== undefined && (spec.exclusiveMax ? n >= spec.max : n > spec.max)) {
    return `must be in ${rangeText(spec)}${spec.unit ? ` ${spec.unit}` : ''}`;
  }
  return undefined;
}

const NUMBER_RE = /^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$/;
const INTEGER_RE = /^[+-]?\d+$/;

function parseNumber(spec: FieldSpec, text: string, integer: boolean): number | string {
  const t = text.trim();
  if (!(integer ? INTEGER_RE : NUMBER_RE).test(t)) {
    return integer ? `"${t}" is not a whole number` : `"${t}" is not a number`;
  }
  const n = Number(t);
  if (integer && !Number.isSafeInteger(n)) return `"${t}" is too large`;
  return checkRange(spec, n) ?? n;
}

function parseVec3(spec: FieldSpec, text: string): unknown {
  const parts = text.split(',').map((p) => p.trim());
  if (parts.length !== 3) return `"${text.trim()}" needs three numbers x,y,z`;
  const xyz: number[] = [];
  for (const p of parts) {
    if (!NUMBER_RE.test(p)) return `"${p}" is not a number`;
    xyz.push(Number(p));
  }
  return spec.vec3Style === 'array' ? xyz : { x: xyz[0], y: xyz[1], z: xyz[2] };
}

/**
 * The JSON value of a field from what the operator typed (text, or the
 * checkbox state). Empty text means the default: nothing is sent.
 */
export function parseField(spec: FieldSpec, raw: string | boolean): Parsed {
  if (spec.kind === 'boolean') {
    const b = typeof raw === 'boolean' ? raw : raw === 'true';
    return b === spec.defaultValue ? {} : { value: b };
  }
  const text = String(raw).trim();
  if (text === '') {
    return spec.required && spec.defaultValue === undefined ? { error: 'required' } : {};
  }
  switch (spec.kind) {
    case 'number':
    case 'integer': {
      const r = parseNumber(spec, text, spec.kind === 'integer');
      return typeof r === 'string' ? { error: r } : { value: r };
    }
    case 'enum':
      if (text === spec.defaultValue) return {};
      return spec.choices.includes(text)
        ? { value: text }
        : { error: `one of ${spec.choices.join(', ')}` };
    case 'number_list':
    case 'integer_list': {
      const out: number[] = [];
      for (const part of text.split(',')) {
        const r = parseNumber(spec, part, spec.kind === 'integer_list');
        if (typeof r === 'string') return { error: r };
        out.push(r);
      }
      return { value: out };
    }
    case 'vec3': {
      const r = parseVec3(spec, text);
      return typeof r === 'string' ? { error: r } : { value: r };
    }
    case 'vec3_list': {
      const out: unknown[] = [];
      for (const part of text.split(';')) {
        if (part.trim() === '') continue;
        const r = parseVec3(spec, part);
        if (typeof r === 'string') return { error: r };
        out.push(r);
      }
      return { value: out };
    }
    default:
      return { value: text };
  }
}

/** Every field parsed: the execution `inputs` (without scenes) and the errors by field name. */
export function collectInputs(
  specs: FieldSpec[],
  raw: Record<string, string | boolean>,
): { inputs: Record<string, unknown>; errors: Record<string, string> } {
  const inputs: Record<string, unknown> = {};
  const errors: Record<string, string> = {};
  for (const spec of specs) {
    if (!(spec.name in raw)) continue;
    const p = parseField(spec, raw[spec.name]);
    if (p.error) errors[spec.name] = p.error;
    else if (p.value !== undefined) inputs[spec.name] = p.value;
  }
  return { inputs, errors };
}

/**
 * Builds the form's fields into `container`: a label, the input (with the
 * default as placeholder), unit, range, meaning and an error line tied to
 * the input by aria-describedby. Returns a reader of the raw values.
 */
export function renderFields(
  container: HTMLElement,
  specs: FieldSpec[],
  initial: Record<string, unknown> = {},
): { read: () => Record<string, string | boolean>; showErrors: (e: Record<string, string>) => void } {
  container.replaceChildren();
  const doc = container.ownerDocument;
  const inputs = new Map<string, HTMLInputElement | HTMLSelectElement>();
  const errs = new Map<string, HTMLElement>();
  for (const spec of specs) {
    const row = doc.createElement('div');
    row.className = 'field';
    row.dataset.param = spec.name;
    const id = `param-${spec.name}`;
    const label = doc.createElement('label');
    label.htmlFor = id;
    label.textContent = spec.name;
    let input: HTMLInputElement | HTMLSelectElement;
    if (spec.kind === 'enum') {
      const sel = doc.createElement('select');
      for (const c of spec.choices) {
        const o = doc.createElement('option');
        o.value = c;
        o.textContent = c === spec.defaultValue ? `${c} (default)` : c;
        sel.append(o);
      }
      sel.value = String(initial[spec.name] ?? spec.defaultValue ?? spec.choices[0] ?? '');
      input = sel;
    } else if (spec.kind === 'boolean') {
      const cb = doc.createElement('input');
      cb.type = 'checkbox';
      cb.checked = Boolean(initial[spec.name] ?? spec.defaultValue);
      input = cb;
    } else {
      const t = doc.createElement('input');
      t.type = 'text';
      t.inputMode = spec.kind === 'number' || spec.kind === 'integer' ? 'decimal' : 'text';
      t.placeholder = defaultText(spec) || 'none';
      if (spec.name in initial) t.value = textOf(spec, initial[spec.name]);
      input = t;
    }
    input.id = id;
    input.name = spec.name;
    const hint = doc.createElement('span');
    hint.className = 'hint';
    hint.id = `${id}-hint`;
    const parts = [
      spec.unit ? `unit ${spec.unit}` : '',
      `default ${defaultText(spec) || 'none'}`,
      rangeText(spec) ? `range ${rangeText(spec)}` : '',
    ].filter(Boolean);
    hint.textContent = parts.join(' · ');
    const err = doc.createElement('span');
    err.className = 'error';
    err.id = `${id}-error`;
    err.setAttribute('role', 'alert');
    input.setAttribute('aria-describedby', `${hint.id} ${err.id}`);
    if (spec.description) input.title = spec.description;
    const unit = doc.createElement('span');
    unit.className = 'unit';
    unit.textContent = spec.unit;
    const desc = doc.createElement('span');
    desc.className = 'desc';
    desc.textContent = spec.description;
    row.append(label, input, unit, hint, desc, err);
    container.append(row);
    inputs.set(spec.name, input);
    errs.set(spec.name, err);
    // Validate as the operator leaves the field, not only on submit.
    input.addEventListener('change', () => {
      const p = parseField(spec, input instanceof HTMLInputElement && input.type === 'checkbox' ? input.checked : input.value);
      err.textContent = p.error ?? '';
      input.setAttribute('aria-invalid', p.error ? 'true' : 'false');
    });
  }
  return {
    read: () => {
      const out: Record<string, string | boolean> = {};
      for (const [name, el] of inputs) {
        out[name] = el instanceof HTMLInputElement && el.type === 'checkbox' ? el.checked : el.value;
      }
      return out;
    },
    showErrors: (e) => {
      for (const [name, el] of errs) {
        el.textContent = e[name] ?? '';
        inputs.get(name)?.setAttribute('aria-invalid', e[name] ? 'true' : 'false');
      }
      const first = Object.keys(e)[0];
      if (first) inputs.get(first)?.focus();
    },
  };
}
