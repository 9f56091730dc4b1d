import { describe, expect, it } from 'vitest';
import { backoffMs, isFinalEvent, ResumeTracker, SseParser, watchJobEvents } from '../../src/sse';

describe('SseParser', () => {
  it('parses ids, data, comments and multi-line data', () => {
    const p = new SseParser();
    const out = p.feed(': keep-alive\n\nid: 1\ndata: {"a":1}\n\nid: 2\nevent: job\ndata: x\ndata: y\n\n');
    expect(out).toEqual([
      { id: '1', event: 'message', data: '{"a":1}', retry: undefined },
      { id: '2', event: 'job', data: 'x\ny', retry: undefined },
    ]);
  });
  it('joins events split across chunks anywhere, CRLF split included', () => {
    const text = 'id: 7\r\ndata: {"seq":7}\r\n\r\nid: 8\rdata: z\r\r';
    for (let cut = 0; cut <= text.length; cut++) {
      const p = new SseParser();
      const out = [...p.feed(text.slice(0, cut)), ...p.feed(text.slice(cut))];
      expect(out.map((m) => [m.id, m.data])).toEqual([
        ['7', '{"seq":7}'],
        ['8', 'z'],
      ]);
    }
  });
  it('dispatches nothing for a block without data and keeps the last id', () => {
    const p = new SseParser();
    expect(p.feed('id: 5\n\n')).toEqual([]);
    expect(p.lastEventId).toBe('5');
    expect(p.feed('data: a\n\n')[0].id).toBe('5');
  });
  it('ignores ids with NUL, reads retry, ignores unknown fields and a truncated tail', () => {
    const p = new SseParser();
    const out = p.feed('id: 3\0\nretry: 1500\nfoo: bar\ndata\n\nid: 9\ndata: never finished');
    expect(out).toEqual([{ id: '', event: 'message', data: '', retry: 1500 }]);
  });
});

describe('ResumeTracker', () => {
  it('accepts only increasing seqs and sends Last-Event-ID', () => {
    const t = new ResumeTracker();
    expect(t.headers()['Last-Event-ID']).toBeUndefined();
    expect(t.accept('1')).toBe(true);
    expect(t.accept('2')).toBe(true);
    expect(t.accept('2')).toBe(false);
    expect(t.accept('1')).toBe(false);
    expect(t.accept('')).toBe(false);
    expect(t.accept('x')).toBe(false);
    expect(t.accept('4')).toBe(true);
    expect(t.headers()['Last-Event-ID']).toBe('4');
  });
  it('backs off by doubling to 8 s unless the server said retry', () => {
    expect([0, 1, 2, 3, 4, 5, 10].map((a) => backoffMs(a))).toEqual([250, 500, 1000, 2000, 4000, 8000, 8000]);
    expect(backoffMs(3, 100)).toBe(100);
  });
});

function stream(text: string): Response {
  return new Response(
    new ReadableStream({
      start(c) {
        c.enqueue(new TextEncoder().encode(text));
        c.close();
      },
    }),
    { status: 200, headers: { 'Content-Type': 'text/event-stream' } },
  );
}

const ev = (seq: number, extra = '{"progress":{"stage":"route","fraction":0.5}}') =>
  `id: ${seq}\ndata: ${JSON.stringify({ seq, ...JSON.parse(extra) })}\n\n`;

describe('watchJobEvents', () => {
  it('resumes after a dropped connection with Last-Event-ID and delivers each event once', async () => {
    const sent: (string | null)[] = [];
    const answers = [
      stream(ev(1) + ev(2)),
      // The server replays one event too many: it must be dropped.
      stream(ev(2) + ev(3) + ev(4, '{"state":{"state":"JOB_STATE_SUCCEEDED"}}')),
    ];
    const fetchImpl = (async (_url: string, init: RequestInit) => {
      sent.push(new Headers(init.headers).get('Last-Event-ID'));
      return answers.shift() as Response;
    }) as unknown as typeof fetch;
    const got: number[] = [];
    const last = await watchJobEvents('/jobs/j/events', { onEvent: (_e, seq) => got.push(seq) }, new AbortController().signal, {
      fetchImpl,
      sleep: async () => {},
      token: 't',
    });
    expect(got).toEqual([1, 2, 3, 4]);
    expect(sent).toEqual([null, '2']);
    expect(last).toBe(4);
  });
  it('stops on a 4xx answer and when isDone says the job ended', async () => {
    let calls = 0;
    const notFound = (async () => {
      calls++;
      return new Response('{"title":"Not Found"}', { status: 404 });
    }) as unknown as typeof fetch;
    await watchJobEvents('/x', { onEvent: () => {} }, new AbortController().signal, { fetchImpl: notFound, sleep: async () => {} });
    expect(calls).toBe(1);
    calls = 0;
    const empty = (async () => {
      calls++;
      return stream(': keep-alive\n\n');
    }) as unknown as typeof fetch;
    await watchJobEvents('/x', { onEvent: () => {} }, new AbortController().signal, {
      fetchImpl: empty,
      sleep: async () => {},
      isDone: async () => calls >= 2,
    });
    expect(calls).toBe(2);
  });
  it('knows the final event', () => {
    expect(isFinalEvent({ state: { state: 'JOB_STATE_FAILED' } })).toBe(true);
    expect(isFinalEvent({ state: { state: 'JOB_STATE_RUNNING' } })).toBe(false);
    expect(isFinalEvent({ progress: {} })).toBe(false);
  });
});
