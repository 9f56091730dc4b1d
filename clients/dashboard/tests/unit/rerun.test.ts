import { describe, expect, it } from 'vitest';
import { rerunForm, submittedParam } from '../../src/rerun';

// GET /jobs/{id} of a 3-drone route job (docs/rest.md, statusInfo).
const statusInfo = {
  jobID: 'job-1',
  processID: 'route',
  type: 'process',
  status: 'successful',
  progress: 100,
  scenes: ['scn-a'],
  labels: { work_order: 'wo-17' },
  inputs: {
    scenes: ['scn-a'],
    uav_count: 3,
    objective: 'min_max',
    takeoff: [
      { x: 84900, y: 447500, z: 0 },
      { x: 85100, y: 447400, z: 0 },
    ],
    range_m: [450, 400],
    seed: 7,
  },
};

describe('rerunForm', () => {
  it("refills the form from the server's inputs, not from this browser", () => {
    const f = rerunForm(statusInfo);
    expect(f.process).toBe('route');
    expect(f.inputs).toEqual(statusInfo.inputs);
    expect(f.labels).toEqual({ work_order: 'wo-17' });
    // A copy: editing the form does not change the statusInfo.
    f.inputs.uav_count = 4;
    expect(statusInfo.inputs.uav_count).toBe(3);
  });
  it('keeps the scenes when a server sends no inputs', () => {
    const { inputs, ...old } = statusInfo;
    void inputs;
    const f = rerunForm(old);
    expect(f.inputs).toEqual({ scenes: ['scn-a'] });
  });
  it('tolerates garbage', () => {
    expect(rerunForm(undefined)).toEqual({ process: '', inputs: { scenes: [] }, labels: {} });
    expect(rerunForm({ inputs: 'x', labels: ['y'], scenes: 'z' })).toEqual({ process: '', inputs: { scenes: [] }, labels: {} });
  });
});

describe('submittedParam', () => {
  it('is the submitted value, undefined when it was left at the default', () => {
    expect(submittedParam(statusInfo, 'uav_count')).toBe(3);
    expect(submittedParam(statusInfo, 'separation_m')).toBeUndefined();
    expect(submittedParam({}, 'uav_count')).toBeUndefined();
  });
});
