// @vitest-environment jsdom
import { describe, expect, it } from 'vitest';
import { collectInputs, defaultText, fieldFromInput, fieldsFromProcess, parseField, rangeText, renderFields } from '../../src/schema_form';

// The shape of GET /processes/route (OGC API - Processes Part 1 sec. 7.11.2).
const routeProcess = {
  id: 'route',
  inputs: {
    scenes: { schema: { type: 'array', items: { type: 'string' } }, minOccurs: 1 },
    uav_count: { title: 'uav_count', description: 'drones that share the work', schema: { type: 'integer', default: 1, minimum: 1, maximum: 64 } },
    time_budget_s: { schema: { type: 'number', default: 5, exclusiveMinimum: 0, maximum: 3600, 'x-unit': 's' } },
    objective: { schema: { type: 'string', enum: ['min_sum', 'min_max'], default: 'min_max' } },
    return_to_takeoff: { schema: { type: 'boolean', default: true } },
    range_m: { 'x-unit': 'm', schema: { type: 'array', items: { type: 'number', exclusiveMinimum: 0, maximum: 10000000 } } },
    detection_classes: { schema: { type: 'array', items: { type: 'integer' }, default: [6] } },
    takeoff: {
      schema: { type: 'array', items: { type: 'object', properties: { x: { type: 'number' }, y: { type: 'number' }, z: { type: 'number' } } } },
    },
    legacy_bound: { schema: { type: 'number', minimum: 0, maximum: 1, exclusiveMaximum: true } },
  },
};

describe('fieldsFromProcess', () => {
  const specs = fieldsFromProcess(routeProcess);
  const by = (n: string) => specs.find((s) => s.name === n)!;
  it('makes one field per param, not for scenes', () => {
    expect(specs.map((s) => s.name)).toEqual(['uav_count', 'time_budget_s', 'objective', 'return_to_takeoff', 'range_m', 'detection_classes', 'takeoff', 'legacy_bound']);
  });
  it('reads kinds, defaults, units and ranges', () => {
    expect(by('uav_count')).toMatchObject({ kind: 'integer', defaultValue: 1, min: 1, max: 64, description: 'drones that share the work' });
    expect(rangeText(by('uav_count'))).toBe('[1, 64]');
    expect(by('time_budget_s').unit).toBe('s');
    expect(rangeText(by('time_budget_s'))).toBe('(0, 3600]');
    expect(rangeText(by('legacy_bound'))).toBe('[0, 1)');
    expect(by('objective')).toMatchObject({ kind: 'enum', choices: ['min_sum', 'min_max'] });
    expect(by('range_m')).toMatchObject({ kind: 'number_list', unit: 'm', min: 0, exclusiveMin: true });
    expect(by('detection_classes').kind).toBe('integer_list');
    expect(defaultText(by('detection_classes'))).toBe('6');
    expect(by('takeoff')).toMatchObject({ kind: 'vec3_list', vec3Style: 'object' });
    expect(rangeText(by('takeoff'))).toBe('');
  });
  it("keeps the server's x-order, inputs without one after, in their order", () => {
    const s = fieldsFromProcess({
      inputs: {
        a_last: { 'x-order': 2, schema: { type: 'number' } },
        z_first: { 'x-order': 0, schema: { type: 'number' } },
        unordered: { schema: { type: 'number' } },
        m_middle: { 'x-order': 1, schema: { type: 'number' } },
        bad: { 'x-order': 'x', schema: { type: 'number' } },
      },
    });
    expect(s.map((f) => f.name)).toEqual(['z_first', 'm_middle', 'a_last', 'unordered', 'bad']);
  });
  it('accepts the array form of inputs and array-style vec3', () => {
    const s = fieldsFromProcess({ inputs: [{ id: 'home', schema: { type: 'array', minItems: 3, maxItems: 3, items: { type: 'number' } } }] });
    expect(s[0]).toMatchObject({ name: 'home', kind: 'vec3', vec3Style: 'array' });
    expect(parseField(s[0], '1,2,3')).toEqual({ value: [1, 2, 3] });
  });
  it('survives malformed descriptions', () => {
    expect(fieldsFromProcess(undefined)).toEqual([]);
    expect(fieldsFromProcess({ inputs: 'x' })).toEqual([]);
    expect(fieldFromInput('a', null).kind).toBe('string');
  });

  it('parses and validates values with messages', () => {
    expect(parseField(by('uav_count'), '3')).toEqual({ value: 3 });
    expect(parseField(by('uav_count'), '')).toEqual({});
    expect(parseField(by('uav_count'), '0').error).toBe('must be in [1, 64]');
    expect(parseField(by('uav_count'), '2.5').error).toMatch(/whole number/);
    expect(parseField(by('time_budget_s'), '0').error).toBe('must be in (0, 3600] s');
    expect(parseField(by('time_budget_s'), '3600')).toEqual({ value: 3600 });
    expect(parseField(by('time_budget_s'), '1e3')).toEqual({ value: 1000 });
    expect(parseField(by('time_budget_s'), '5s').error).toMatch(/not a number/);
    expect(parseField(by('legacy_bound'), '1').error).toBe('must be in [0, 1)');
    expect(parseField(by('objective'), 'min_sum')).toEqual({ value: 'min_sum' });
    expect(parseField(by('objective'), 'min_max')).toEqual({});
    expect(parseField(by('objective'), 'fast').error).toMatch(/one of/);
    expect(parseField(by('return_to_takeoff'), false)).toEqual({ value: false });
    expect(parseField(by('return_to_takeoff'), true)).toEqual({});
    expect(parseField(by('range_m'), '450,400, 450')).toEqual({ value: [450, 400, 450] });
    expect(parseField(by('range_m'), '450,0').error).toMatch(/\(0, 10000000\]/);
    expect(parseField(by('takeoff'), '84900,447500,0;85100,447400,0')).toEqual({
      value: [
        { x: 84900, y: 447500, z: 0 },
        { x: 85100, y: 447400, z: 0 },
      ],
    });
    expect(parseField(by('takeoff'), '1,2').error).toMatch(/three numbers/);
    expect(parseField(by('uav_count'), '99999999999999999999').error).toMatch(/too large/);
  });

  it('collects inputs and errors by name', () => {
    const r = collectInputs(specs, { uav_count: '3', time_budget_s: '-1', objective: 'min_max', return_to_takeoff: true, range_m: '' });
    expect(r.inputs).toEqual({ uav_count: 3 });
    expect(r.errors).toEqual({ time_budget_s: 'must be in (0, 3600] s' });
  });

  it('renders labelled fields with default, unit, range and an error line', () => {
    const div = document.createElement('div');
    const f = renderFields(div, specs, { uav_count: 3, takeoff: [{ x: 1, y: 2, z: 3 }] });
    const input = div.querySelector<HTMLInputElement>('#param-time_budget_s')!;
    expect(input.placeholder).toBe('5');
    expect(div.querySelector('label[for="param-time_budget_s"]')!.textContent).toBe('time_budget_s');
    expect(div.querySelector('#param-time_budget_s-hint')!.textContent).toBe('unit s · default 5 · range (0, 3600]');
    expect(div.querySelector<HTMLInputElement>('#param-uav_count')!.value).toBe('3');
    expect(div.querySelector<HTMLInputElement>('#param-takeoff')!.value).toBe('1,2,3');
    expect(input.getAttribute('aria-describedby')).toContain('param-time_budget_s-error');
    input.value = '0';
    input.dispatchEvent(new Event('change'));
    expect(div.querySelector('#param-time_budget_s-error')!.textContent).toBe('must be in (0, 3600] s');
    expect(input.getAttribute('aria-invalid')).toBe('true');
    const raw = f.read();
    expect(raw.return_to_takeoff).toBe(true);
    expect(raw.objective).toBe('min_max');
    f.showErrors({ uav_count: 'server says no' });
    expect(div.querySelector('#param-uav_count-error')!.textContent).toBe('server says no');
  });
});

describe('vantaged process description shapes', () => {
  it('edits the structured alternative of a oneOf vec3 list and skips labels', () => {
    const vec3 = { oneOf: [{ type: 'object', properties: { x: { type: 'number' }, y: { type: 'number' }, z: { type: 'number' } } }, { type: 'array', minItems: 3, maxItems: 3, items: { type: 'number' } }] };
    const specs = fieldsFromProcess({
      inputs: {
        scenes: { schema: { type: 'array' } },
        labels: { schema: { type: 'object', additionalProperties: { type: 'string' } } },
        takeoff: { schema: { oneOf: [{ type: 'array', items: vec3 }, { type: 'string', description: '"x,y,z;x,y,z"' }], 'x-unit': 'm' } },
      },
    });
    expect(specs.map((s) => s.name)).toEqual(['takeoff']);
    expect(specs[0]).toMatchObject({ kind: 'vec3_list', vec3Style: 'object', unit: 'm' });
    expect(parseField(specs[0], '1,2,3')).toEqual({ value: [{ x: 1, y: 2, z: 3 }] });
  });
});
