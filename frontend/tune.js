// Live tuning transport: WS /ws/tune, with POST /api/scenarios/{id}/run as a fallback when the
// websocket is unavailable; reconnect with backoff.
//
// At most one request is in flight. A request sent while another is computing waits as the
// one queued request, and a newer one replaces it (latest wins): the server never has a
// backlog, and the next request leaves the moment the previous answer arrives (the page
// draws that answer while the server computes the next).

const CONNECT_TIMEOUT_MS = 2500;
// large results as zlib frames deflated by the server's workers (app/routers/tune.py),
// where the browser can inflate them natively
const DEFLATE = typeof DecompressionStream !== "undefined";

/**
 * A websocket message as an object: text is JSON; a binary frame is the message head as
 * JSON, a newline, then the zlib stream of the run response (the message's other fields).
 */
async function decode(data) {
  if (typeof data === "string") return JSON.parse(data);
  const bytes = new Uint8Array(data);
  const nl = bytes.indexOf(10);
  const head = JSON.parse(new TextDecoder().decode(bytes.subarray(0, nl)));
  const stream = new Blob([bytes.subarray(nl + 1)]).stream()
    .pipeThrough(new DecompressionStream("deflate"));
  return { ...head, ...JSON.parse(await new Response(stream).text()) };
}

export class Tuner {
  /**
   * onMessage(msg): {type: "result"|"error"|"superseded", seq, ...}
   * onTransport(state): "connecting" | "ws" | "http"
   */
  constructor(onMessage, onTransport) {
    this.onMessage = onMessage;
    this.onTransport = onTransport || (() => {});
    this.ws = null;
    this.open = false;
    this.failures = 0;
    this.inflight = null;      // the request being computed (sent or about to be)
    this.inflightVia = null;   // "ws" | "http" | "wait" (waiting for the socket to open)
    this.queued = null;        // the newest request waiting for the in-flight one
    this.reconnectTimer = null;
    this.connectTimer = null;
    this.closed = false;
    this.sent = 0;             // requests sent (for the slider benchmark)
    this.decoded = Promise.resolve(); // messages are handled in arrival order
    this.connect();
  }

  url() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    return `${proto}//${location.host}/ws/tune${DEFLATE ? "?compress=deflate" : ""}`;
  }

  connect() {
    if (this.closed || typeof WebSocket === "undefined") {
      this.onTransport("http");
      return;
    }
    clearTimeout(this.reconnectTimer);
    this.onTransport(this.failures ? "http" : "connecting");
    let ws;
    try {
      ws = new WebSocket(this.url());
    } catch (_) {
      this.failed();
      return;
    }
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    this.connectTimer = setTimeout(() => {
      // slow to open: do not keep the student waiting, compute over HTTP meanwhile
      if (!this.open && this.inflight && this.inflightVia === "wait") this.viaHttp(this.inflight);
    }, CONNECT_TIMEOUT_MS);
    ws.onopen = () => {
      clearTimeout(this.connectTimer);
      this.open = true;
      this.failures = 0;
      this.onTransport("ws");
      if (this.inflight && this.inflightVia === "wait") this.dispatch(this.inflight);
    };
    ws.onmessage = (ev) => {
      this.decoded = this.decoded.then(() => decode(ev.data)).then((msg) => {
        // the queued request leaves first: the server computes it while this answer is drawn
        if (msg.type !== "superseded") this.settle(msg.seq);
        this.onMessage(msg);
      }, () => { /* not a message: ignored */ })
        .catch((e) => setTimeout(() => { throw e; })); // reported, and the chain goes on
    };
    ws.onerror = () => { /* onclose follows */ };
    ws.onclose = () => {
      clearTimeout(this.connectTimer);
      const wasOpen = this.open;
      this.open = false;
      this.ws = null;
      if (!wasOpen) this.failures += 1;
      this.failed();
    };
  }

  failed() {
    this.onTransport("http");
    // a request sent over the socket and never answered, or waiting for it: redo over HTTP
    if (this.inflight && (this.inflightVia === "ws" || this.inflightVia === "wait")) this.viaHttp(this.inflight);
    if (this.closed) return;
    const delay = Math.min(10000, 500 * 2 ** Math.min(this.failures, 5));
    this.reconnectTimer = setTimeout(() => this.connect(), delay);
  }

  /** Whether a request is being computed. */
  busy() {
    return this.inflight !== null;
  }

  /** Send the newest request: now if nothing is in flight, else after the in-flight answer. */
  send(msg) {
    if (this.inflight) {
      this.queued = msg; // an older queued request is dropped (latest wins)
      return;
    }
    this.dispatch(msg);
  }

  dispatch(msg) {
    this.inflight = msg;
    if (this.open && this.ws && this.ws.readyState === WebSocket.OPEN) {
      try {
        this.ws.send(JSON.stringify(msg));
        this.inflightVia = "ws";
        this.sent += 1;
        return;
      } catch (_) { /* fall through */ }
    }
    if (this.ws && !this.open && this.failures === 0) {
      this.inflightVia = "wait"; // still connecting: sent on open (or over HTTP after a timeout)
      return;
    }
    this.viaHttp(msg);
  }

  /** The in-flight request (seq) was answered: send the queued one. */
  settle(seq) {
    if (!this.inflight) return;
    if (typeof seq === "number" && seq < this.inflight.seq) return; // an older answer
    this.inflight = null;
    this.inflightVia = null;
    if (this.queued) {
      const next = this.queued;
      this.queued = null;
      this.dispatch(next);
    }
  }

  async viaHttp(msg) {
    if (!msg) return;
    this.inflight = msg;
    this.inflightVia = "http";
    this.sent += 1;
    const { scenario, seq, type, ...body } = msg;
    let res;
    try {
      res = await fetch(`/api/scenarios/${encodeURIComponent(scenario)}/run`, {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify(body),
      });
    } catch (e) {
      if (this.inflight === msg) {
        this.onMessage({ type: "error", seq, detail: String(e.message || e), network: true });
        this.settle(seq);
      }
      return;
    }
    let data = null;
    try { data = await res.json(); } catch (_) { data = null; }
    if (this.inflight !== msg) return; // answered another way meanwhile
    this.settle(seq);
    if (res.ok) this.onMessage({ type: "result", seq, ...data });
    else this.onMessage({ type: "error", seq, status: res.status, detail: data && data.detail !== undefined ? data.detail : `${res.status} ${res.statusText}` });
  }
}
