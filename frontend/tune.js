// Live tuning transport: WS /ws/tune with latest-wins, reconnect with backoff,
// and POST /api/scenarios/{id}/run as a fallback when the websocket is unavailable.

const CONNECT_TIMEOUT_MS = 2500;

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
    this.pending = null;      // newest request not yet sent
    this.awaiting = null;     // newest request sent over ws, not yet answered
    this.httpBusy = false;
    this.httpPending = null;
    this.reconnectTimer = null;
    this.connectTimer = null;
    this.closed = false;
    this.connect();
  }

  url() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    return `${proto}//${location.host}/ws/tune`;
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
    this.ws = ws;
    this.connectTimer = setTimeout(() => {
      // slow to open: do not keep the student waiting, compute over HTTP meanwhile
      if (!this.open && this.pending) this.viaHttp(this.takePending());
    }, CONNECT_TIMEOUT_MS);
    ws.onopen = () => {
      clearTimeout(this.connectTimer);
      this.open = true;
      this.failures = 0;
      this.onTransport("ws");
      if (this.pending) this.send(this.takePending());
    };
    ws.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch (_) { return; }
      if (this.awaiting && typeof msg.seq === "number" && msg.seq >= this.awaiting.seq
          && msg.type !== "superseded") {
        this.awaiting = null;
      }
      this.onMessage(msg);
    };
    ws.onerror = () => { /* onclose follows */ };
    ws.onclose = () => {
      clearTimeout(this.connectTimer);
      const wasOpen = this.open;
      this.open = false;
      this.ws = null;
      if (!wasOpen) this.failures += 1;
      // a request that was sent but never answered: redo it over HTTP
      const lost = this.awaiting;
      this.awaiting = null;
      if (lost && !this.pending) this.pending = lost;
      this.failed();
    };
  }

  failed() {
    this.onTransport("http");
    if (this.pending) this.viaHttp(this.takePending());
    if (this.closed) return;
    const delay = Math.min(10000, 500 * 2 ** Math.min(this.failures, 5));
    this.reconnectTimer = setTimeout(() => this.connect(), delay);
  }

  takePending() {
    const p = this.pending;
    this.pending = null;
    return p;
  }

  /** Send the newest request; older unsent ones are dropped (latest wins). */
  send(msg) {
    if (this.open && this.ws && this.ws.readyState === WebSocket.OPEN) {
      try {
        this.ws.send(JSON.stringify(msg));
        this.awaiting = msg;
        return;
      } catch (_) { /* fall through */ }
    }
    if (this.ws && !this.open && this.failures === 0) {
      this.pending = msg; // still connecting: send on open
      return;
    }
    this.viaHttp(msg);
  }

  async viaHttp(msg) {
    if (!msg) return;
    if (this.httpBusy) { this.httpPending = msg; return; }
    this.httpBusy = true;
    try {
      const { scenario, seq, type, ...body } = msg;
      let res;
      try {
        res = await fetch(`/api/scenarios/${encodeURIComponent(scenario)}/run`, {
          method: "POST",
          headers: { "Content-Type": "application/json" },
          body: JSON.stringify(body),
        });
      } catch (e) {
        this.onMessage({ type: "error", seq, detail: String(e.message || e), network: true });
        return;
      }
      let data = null;
      try { data = await res.json(); } catch (_) { data = null; }
      if (res.ok) this.onMessage({ type: "result", seq, ...data });
      else this.onMessage({ type: "error", seq, status: res.status, detail: data && data.detail !== undefined ? data.detail : `${res.status} ${res.statusText}` });
    } finally {
      this.httpBusy = false;
      if (this.httpPending) {
        const next = this.httpPending;
        this.httpPending = null;
        this.viaHttp(next);
      }
    }
  }
}
