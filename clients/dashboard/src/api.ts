// The REST / OGC API - Processes face of vantaged (server/http/): same
// origin as the dashboard, bearer token from the settings. Errors are RFC
// 7807 problem details; ApiError carries them so that each view shows the
// server's own words where the action was taken.
import { get, str } from './proto';

export class ApiError extends Error {
  constructor(
    readonly status: number,
    readonly title: string,
    readonly detail: string,
    readonly problem: unknown,
  ) {
    super(detail ? `${title}: ${detail}` : title);
  }
  /** Per-field messages of a validation problem (`invalid-params`, RFC 7807 sec. 3 example), by param name. */
  fieldErrors(): Record<string, string> {
    const out: Record<string, string> = {};
    const list =
      get(this.problem, 'violations') ?? get(this.problem, 'invalid-params') ?? get(this.problem, 'errors');
    if (Array.isArray(list)) {
      for (const e of list) {
        // vantaged names the field of the params message ("repair.cell_size_m"
        // or "cell_size_m"); JSON pointers ("/inputs/cell_size_m") also occur.
        const raw = str(e, 'field') || str(e, 'name') || str(e, 'pointer');
        const name = raw.split(/[./]/).filter(Boolean).pop() ?? '';
        if (name) out[name] = str(e, 'reason') || str(e, 'description') || str(e, 'detail') || 'invalid';
      }
    }
    return out;
  }
}

/** An ApiError from a non-2xx answer: problem details when the body is JSON, else its text. */
export function problemFrom(status: number, statusText: string, body: string): ApiError {
  try {
    const p = JSON.parse(body) as unknown;
    return new ApiError(status, str(p, 'title') || statusText || `HTTP ${status}`, str(p, 'detail'), p);
  } catch {
    return new ApiError(status, statusText || `HTTP ${status}`, body.slice(0, 500), undefined);
  }
}

export interface Settings {
  token: string;
  tileUrl: string;
}

const SETTINGS_KEY = 'vantage.dashboard.settings';

export function loadSettings(): Settings {
  try {
    const s = JSON.parse(localStorage.getItem(SETTINGS_KEY) ?? '{}') as Partial<Settings>;
    return { token: s.token ?? '', tileUrl: s.tileUrl ?? '' };
  } catch {
    return { token: '', tileUrl: '' };
  }
}

export function saveSettings(s: Settings): void {
  localStorage.setItem(SETTINGS_KEY, JSON.stringify(s));
}

export class Api {
  constructor(
    private readonly base: string,
    private readonly settings: () => Settings,
  ) {}

  url(path: string): string {
    return `${this.base}${path}`;
  }

  headers(extra: Record<string, string> = {}): Record<string, string> {
    const h: Record<string, string> = { Accept: 'application/json', ...extra };
    const t = this.settings().token;
    if (t) h.Authorization = `Bearer ${t}`;
    return h;
  }

  async request(method: string, path: string, body?: unknown, extra: Record<string, string> = {}): Promise<Response> {
    const init: RequestInit = { method, headers: this.headers(extra) };
    if (body !== undefined) {
      init.body = JSON.stringify(body);
      (init.headers as Record<string, string>)['Content-Type'] = 'application/json';
    }
    const res = await fetch(this.url(path), init);
    if (!res.ok) throw problemFrom(res.status, res.statusText, await res.text());
    return res;
  }

  async json<T = unknown>(path: string): Promise<T> {
    return (await (await this.request('GET', path)).json()) as T;
  }

  async text(path: string): Promise<string> {
    return (await this.request('GET', path)).text();
  }

  processes(): Promise<unknown> {
    return this.json('/processes');
  }
  process(id: string): Promise<unknown> {
    return this.json(`/processes/${encodeURIComponent(id)}`);
  }

  /** POST /processes/{id}/execution (async): the new job's id, from Location or the statusInfo body. */
  async execute(processId: string, inputs: Record<string, unknown>, labels?: Record<string, string>): Promise<string> {
    const body: Record<string, unknown> = { inputs };
    if (labels && Object.keys(labels).length) body.labels = labels;
    const res = await this.request('POST', `/processes/${encodeURIComponent(processId)}/execution`, body, {
      Prefer: 'respond-async',
    });
    const loc = res.headers.get('Location') ?? '';
    const m = /\/jobs\/([^/?#]+)/.exec(loc);
    if (m) return decodeURIComponent(m[1]);
    const info = (await res.json().catch(() => ({}))) as unknown;
    const id = str(info, 'jobID') || str(info, 'id');
    if (!id) throw new ApiError(res.status, 'no job id', 'the answer had neither Location nor jobID', info);
    return id;
  }

  jobs(query: URLSearchParams): Promise<unknown> {
    const q = query.toString();
    return this.json(`/jobs${q ? `?${q}` : ''}`);
  }
  job(id: string): Promise<unknown> {
    return this.json(`/jobs/${encodeURIComponent(id)}`);
  }
  results(id: string): Promise<unknown> {
    return this.json(`/jobs/${encodeURIComponent(id)}/results`);
  }
  /** DELETE /jobs/{id}: dismisses a running job, deletes an ended one (issue 11). */
  async dismiss(id: string): Promise<void> {
    await this.request('DELETE', `/jobs/${encodeURIComponent(id)}`);
  }
  mission(id: string, uav: number): Promise<unknown> {
    return this.json(`/jobs/${encodeURIComponent(id)}/missions/${uav}?f=json`);
  }
  missionUrl(id: string, uav: number, format: string): string {
    return this.url(`/jobs/${encodeURIComponent(id)}/missions/${uav}?f=${encodeURIComponent(format)}`);
  }
  artifactUrl(id: string, name: string): string {
    return this.url(`/jobs/${encodeURIComponent(id)}/artifacts/${name.split('/').map(encodeURIComponent).join('/')}`);
  }
  eventsUrl(id: string): string {
    return this.url(`/jobs/${encodeURIComponent(id)}/events`);
  }
  scenes(): Promise<unknown> {
    return this.json('/scenes');
  }
  /** GET /scenes/{id}/footprints: a GeoJSON FeatureCollection in the scene CRS (docs/rest.md). */
  footprints(id: string): Promise<unknown> {
    return this.json(`/scenes/${encodeURIComponent(id)}/footprints`);
  }
  async deleteScene(id: string): Promise<void> {
    await this.request('DELETE', `/scenes/${encodeURIComponent(id)}`);
  }

  /**
   * POST /scenes with the file as the streamed body. XMLHttpRequest, not
   * fetch: only XHR reports upload progress in browsers (fetch upload
   * streams need HTTP/2 and report nothing). Resolves with the Scene.
   */
  uploadScene(
    file: Blob,
    meta: { kind: string; crs: string; format?: string; name: string; idempotencyKey?: string },
    onProgress: (sent: number, total: number) => void,
    signal?: AbortSignal,
  ): Promise<unknown> {
    // file_name: vantaged infers the format from its extension (SceneMetadata).
    const q = new URLSearchParams({ kind: meta.kind, crs: meta.crs, name: meta.name });
    if (file instanceof File && file.name) q.set('file_name', file.name);
    if (meta.format) q.set('format', meta.format);
    return new Promise((resolve, reject) => {
      const xhr = new XMLHttpRequest();
      xhr.open('POST', this.url(`/scenes?${q.toString()}`));
      for (const [k, v] of Object.entries(this.headers())) xhr.setRequestHeader(k, v);
      xhr.setRequestHeader('Content-Type', 'application/octet-stream');
      if (meta.idempotencyKey) xhr.setRequestHeader('Idempotency-Key', meta.idempotencyKey);
      xhr.upload.onprogress = (e) => onProgress(e.loaded, e.lengthComputable ? e.total : file.size);
      xhr.onload = () => {
        if (xhr.status >= 200 && xhr.status < 300) {
          try {
            resolve(JSON.parse(xhr.responseText));
          } catch {
            reject(new ApiError(xhr.status, 'bad answer', 'the scene answer was not JSON', undefined));
          }
        } else {
          reject(problemFrom(xhr.status, xhr.statusText, xhr.responseText));
        }
      };
      xhr.onerror = () => reject(new ApiError(0, 'network error', 'the upload connection failed', undefined));
      xhr.onabort = () => reject(new ApiError(0, 'cancelled', 'the upload was cancelled', undefined));
      signal?.addEventListener('abort', () => xhr.abort());
      xhr.send(file);
    });
  }
}

/** The OGC statusInfo status of a job (accepted, running, successful, failed, dismissed). */
export function jobStatus(info: unknown): string {
  const s = str(info, 'status');
  if (s) return s;
  const state = str(info, 'state');
  const map: Record<string, string> = {
    JOB_STATE_QUEUED: 'accepted',
    JOB_STATE_RUNNING: 'running',
    JOB_STATE_SUCCEEDED: 'successful',
    JOB_STATE_FAILED: 'failed',
    JOB_STATE_CANCELLED: 'dismissed',
  };
  return map[state] ?? state.toLowerCase();
}

export const FINAL_STATUSES = new Set(['successful', 'failed', 'dismissed']);
