// Server-Sent Events for GET /jobs/{id}/events, read with fetch so that the
// request can carry the bearer token (EventSource cannot set headers) and an
// explicit Last-Event-ID. The event `id:` is the job event's seq (issue 11:
// the same as WatchJob's seq); a reconnect sends the last one delivered, the
// server replays seq > Last-Event-ID, and the tracker drops anything at or
// below it so that no event is shown twice even if a server replays more.
import { get } from './proto';

export interface SseMessage {
  /** The `id:` field, or the last one seen before this event (WHATWG HTML 9.2.6). */
  id: string;
  event: string;
  data: string;
  retry?: number;
}

/**
 * Incremental parser of the text/event-stream format (WHATWG HTML sec.
 * 9.2.6 "Interpreting an event stream"): lines end in CRLF, LF or CR, a
 * blank line dispatches, `data` lines join with LF, lines starting with ':'
 * are comments (keep-alives), unknown fields are ignored.
 */
export class SseParser {
  private buffer = '';
  private data: string[] = [];
  private event = '';
  private lastId = '';
  private retry: number | undefined;
  private sawData = false;
  /** A CR ended the previous chunk: a LF starting this one belongs to it. */
  private pendingCr = false;

  feed(chunk: string): SseMessage[] {
    let text = chunk;
    if (this.pendingCr && text.startsWith('\n')) text = text.slice(1);
    this.pendingCr = false;
    this.buffer += text;
    const out: SseMessage[] = [];
    for (;;) {
      const m = /\r\n|\r|\n/.exec(this.buffer);
      if (!m) break;
      // A CR at the very end may be the first half of a CRLF.
      if (m[0] === '\r' && m.index === this.buffer.length - 1) {
        this.pendingCr = true;
      }
      const line = this.buffer.slice(0, m.index);
      this.buffer = this.buffer.slice(m.index + m[0].length);
      const msg = this.line(line);
      if (msg) out.push(msg);
    }
    return out;
  }

  get lastEventId(): string {
    return this.lastId;
  }

  private line(line: string): SseMessage | undefined {
    if (line === '') return this.dispatch();
    if (line.startsWith(':')) return undefined;
    const colon = line.indexOf(':');
    const field = colon < 0 ? line : line.slice(0, colon);
    let value = colon < 0 ? '' : line.slice(colon + 1);
    if (value.startsWith(' ')) value = value.slice(1);
    switch (field) {
      case 'data':
        this.data.push(value);
        this.sawData = true;
        break;
      case 'event':
        this.event = value;
        break;
      case 'id':
        if (!value.includes('\0')) this.lastId = value;
        break;
      case 'retry':
        if (/^\d+$/.test(value)) this.retry = Number(value);
        break;
      default:
        break;
    }
    return undefined;
  }

  private dispatch(): SseMessage | undefined {
    const had = this.sawData;
    const msg: SseMessage = {
      id: this.lastId,
      event: this.event || 'message',
      data: this.data.join('\n'),
      retry: this.retry,
    };
    this.data = [];
    this.event = '';
    this.sawData = false;
    this.retry = undefined;
    return had ? msg : undefined;
  }
}

const TERMINAL_STATES = new Set(['JOB_STATE_SUCCEEDED', 'JOB_STATE_FAILED', 'JOB_STATE_CANCELLED']);

/** True for the job's last event: a state change into a final state. */
export function isFinalEvent(ev: unknown): boolean {
  const st = get(ev, 'state');
  const s = get(st, 'state');
  return typeof s === 'string' && TERMINAL_STATES.has(s);
}

/**
 * What survives a reconnect: the last seq delivered. accept() is the one
 * place that decides whether an event is new.
 */
export class ResumeTracker {
  lastSeq: number;
  constructor(afterSeq = 0) {
    this.lastSeq = afterSeq;
  }
  /** Headers of the next (re)connection. */
  headers(): Record<string, string> {
    const h: Record<string, string> = { Accept: 'text/event-stream' };
    if (this.lastSeq > 0) h['Last-Event-ID'] = String(this.lastSeq);
    return h;
  }
  /** True if the event with this id is new; it then becomes the last one. */
  accept(id: string): boolean {
    const seq = Number(id);
    if (!Number.isInteger(seq) || seq <= 0) return false;
    if (seq <= this.lastSeq) return false;
    this.lastSeq = seq;
    return true;
  }
}

/** Reconnect delay: the server's `retry:` if it sent one, else doubling from 250 ms to 8 s. */
export function backoffMs(attempt: number, serverRetry?: number): number {
  if (serverRetry !== undefined) return serverRetry;
  return Math.min(8000, 250 * 2 ** Math.max(0, attempt));
}

export interface WatchHandlers {
  onEvent: (ev: unknown, seq: number) => void;
  onStatus?: (status: 'connecting' | 'open' | 'reconnecting' | 'ended', detail?: string) => void;
}

export interface WatchOptions {
  token?: string;
  afterSeq?: number;
  fetchImpl?: typeof fetch;
  sleep?: (ms: number) => Promise<void>;
  maxAttempts?: number;
  /**
   * Asked when a connection ends cleanly without the final event (the job
   * may have ended before we connected with an up-to-date Last-Event-ID):
   * true stops watching.
   */
  isDone?: () => Promise<boolean>;
}

/**
 * Follows a job's events until its final event (or abort), reconnecting with
 * Last-Event-ID after a dropped connection. Resolves with the last seq.
 */
export async function watchJobEvents(
  url: string,
  handlers: WatchHandlers,
  signal: AbortSignal,
  opts: WatchOptions = {},
): Promise<number> {
  const tracker = new ResumeTracker(opts.afterSeq ?? 0);
  const doFetch = opts.fetchImpl ?? fetch.bind(globalThis);
  const sleep = opts.sleep ?? ((ms: number) => new Promise<void>((r) => setTimeout(r, ms)));
  const maxAttempts = opts.maxAttempts ?? 1000;
  let failures = 0;
  let serverRetry: number | undefined;
  while (!signal.aborted) {
    handlers.onStatus?.(failures === 0 ? 'connecting' : 'reconnecting');
    let finished = false;
    try {
      const headers = tracker.headers();
      if (opts.token) headers.Authorization = `Bearer ${opts.token}`;
      const res = await doFetch(url, { headers, signal, cache: 'no-store' });
      if (!res.ok || !res.body) {
        const text = await res.text().catch(() => '');
        // 4xx will not get better by retrying.
        if (res.status >= 400 && res.status < 500) {
          handlers.onStatus?.('ended', `HTTP ${res.status} ${text.slice(0, 200)}`);
          return tracker.lastSeq;
        }
        throw new Error(`HTTP ${res.status}`);
      }
      handlers.onStatus?.('open');
      const parser = new SseParser();
      const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        for (const msg of parser.feed(value)) {
          if (msg.retry !== undefined) serverRetry = msg.retry;
          if (!tracker.accept(msg.id)) continue;
          failures = 0;
          let ev: unknown;
          try {
            ev = JSON.parse(msg.data);
          } catch {
            continue;
          }
          handlers.onEvent(ev, tracker.lastSeq);
          if (isFinalEvent(ev)) finished = true;
        }
      }
    } catch (e) {
      if (signal.aborted) break;
      handlers.onStatus?.('reconnecting', String(e));
    }
    if (!finished && !signal.aborted && opts.isDone) {
      finished = await opts.isDone().catch(() => false);
    }
    if (finished) {
      handlers.onStatus?.('ended');
      return tracker.lastSeq;
    }
    if (signal.aborted) break;
    failures += 1;
    if (failures > maxAttempts) {
      handlers.onStatus?.('ended', 'gave up reconnecting');
      return tracker.lastSeq;
    }
    await sleep(backoffMs(failures - 1, serverRetry));
  }
  handlers.onStatus?.('ended', 'stopped');
  return tracker.lastSeq;
}
