// "Re-run with changes": the job form refilled from what the job was
// submitted with, as the server keeps it (GET /jobs/{id}: statusInfo's
// `inputs`, vantage's extension, in the shape of an execute request), so it
// works for a job submitted from any browser, the CLI or another client.
import { arr, get, isObject, str } from './proto';

export interface RerunForm {
  /** The process (job type) to select. */
  process: string;
  /** The execute inputs: `scenes` and the params that were set. */
  inputs: Record<string, unknown>;
  labels: Record<string, string>;
}

/** The form's contents for re-running the job of `statusInfo`. */
export function rerunForm(statusInfo: unknown): RerunForm {
  const given = get(statusInfo, 'inputs');
  const inputs: Record<string, unknown> = isObject(given) ? { ...given } : {};
  // A server without the extension: at least the scenes.
  if (!Array.isArray(inputs.scenes)) inputs.scenes = arr(statusInfo, 'scenes').map(String);
  const labels: Record<string, string> = {};
  const l = get(statusInfo, 'labels');
  if (isObject(l)) for (const [k, v] of Object.entries(l)) labels[k] = String(v);
  return { process: str(statusInfo, 'processID'), inputs, labels };
}

/** A submitted param of the job of `statusInfo` (undefined: not set, the default applied). */
export function submittedParam(statusInfo: unknown, name: string): unknown {
  const given = get(statusInfo, 'inputs');
  return isObject(given) ? given[name] : undefined;
}
