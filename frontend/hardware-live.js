// Live telemetry plot of the hardware page: y and r on top (a second measured signal, the
// pendulum's θ, on its own right-hand axis), the output u below, one Plotly figure fed with
// Plotly.extendTraces once per animation frame (sliding window).
import { t } from "./i18n.js";

export const WINDOW_S = 20;          // the plot keeps the last 20 s
const DISPLAY_DT = 0.005;            // at most 200 plotted samples per second and trace
const COLORS = { r: "#333333", y: "#1f5fbf", u: "#d62728", y1: "#2ca02c", y2: "#9467bd", y3: "#8c564b" };
const CONFIG = { responsive: true, displaylogo: false, modeBarButtonsToRemove: ["lasso2d", "select2d"] };
const NARROW = 560; // px: below, the plot's margins and height shrink (a phone)

/** Plotly's config: on a touch screen no toolbar (shown for good there, it covers the legend). */
function config() {
  return matchMedia("(hover: none), (max-width: 760px)").matches ? { ...CONFIG, displayModeBar: false } : CONFIG;
}

export class LivePlot {
  constructor(div) {
    this.div = div;
    this.pending = null;
    this.frame = 0;
    this.points = 0;
    this.labels = { y: "y", r: "r", u: "u" };
    this.units = { y: "", u: "" };
    this.extra = []; // further measured signals: "y1", ...
    this.stride = 1;
    this.maxPoints = 4000;
    this.duration = WINDOW_S;
    this.sliding = false;
    this.marks = [];
  }

  /**
   * Start a fresh plot for a run: dt [s], duration [s], labels/units per device signal,
   * extra: the measured signals after y ("y1", ...).
   */
  reset({ dt = 0.001, duration = WINDOW_S, labels, units, extra = [] } = {}) {
    if (labels) this.labels = labels;
    if (units) this.units = units;
    this.extra = extra;
    this.stride = Math.max(1, Math.round(DISPLAY_DT / dt));
    this.maxPoints = Math.ceil(WINDOW_S / (dt * this.stride)) + 2;
    this.duration = duration;
    this.sliding = duration > WINDOW_S;
    this.pending = null;
    this.points = 0;
    this.marks = [];
    this.lastT = undefined;
    return window.Plotly.react(this.div, this.traces(), this.layout(), config()).then(() => {
      this.div.dataset.points = "0";
    });
  }

  traces() {
    const line = (sig, extra = {}) => ({
      type: "scatter", mode: "lines", x: [], y: [], name: this.labels[sig], meta: { signal: sig },
      line: { color: COLORS[sig], width: sig === "r" ? 1.8 : 2.2, ...extra },
      hovertemplate: `${this.labels[sig]}<br>t=%{x:.3f} s<br>%{y:.4g}<extra></extra>`,
    });
    // an open-loop run's reference is its input (u = r): drawn once, as the output u
    const rIsU = this.labels.r === this.labels.u;
    return [{ ...line("r", { dash: "dot" }), visible: !rIsU }, line("y"),
      { ...line("u"), xaxis: "x", yaxis: "y2" },
      ...this.extra.map((sig) => ({ ...line(sig), yaxis: "y3" }))];
  }

  get traceIndices() {
    return [0, 1, 2, ...this.extra.map((_, i) => 3 + i)];
  }

  layout() {
    const range = this.sliding ? undefined : [0, this.duration];
    const shapes = this.marks.map((m) => ({ type: "line", xref: "x", yref: "paper", x0: m.t, x1: m.t, y0: 0, y1: 1,
      line: { color: "#b3261e", width: 2, dash: "dash" } }));
    // the word left of its line: a run's end is at the right edge, where a centred word is cut
    const annotations = this.marks.map((m) => ({ x: m.t, xref: "x", y: 1, yref: "paper", yanchor: "bottom",
      xanchor: "right", text: t(m.key), showarrow: false, font: { color: "#b3261e", size: 12 } }));
    const unit = (u) => (u ? ` [${u}]` : "");
    const narrow = (this.div.clientWidth || 1000) < NARROW;
    return {
      height: narrow ? 360 : 420,
      // a right-hand axis (θ) needs room for its ticks and title
      margin: narrow ? { l: 58, r: this.extra.length ? 52 : 8, t: 30, b: 42 }
        : { l: 78, r: this.extra.length ? 72 : 14, t: 30, b: 44 },
      font: { family: "system-ui, 'Noto Sans CJK JP', 'Noto Sans JP', 'Hiragino Sans', 'Yu Gothic', sans-serif", size: 13 },
      xaxis: { title: { text: t("plots.time"), standoff: 4 }, range, autorange: !range, zeroline: false, gridcolor: "#e6e6e6", anchor: "y2" },
      yaxis: { domain: [0.42, 1], title: { text: `${t("panel.main")}${unit(this.units.y)}`, font: { size: 13 } }, gridcolor: "#e6e6e6", zerolinecolor: "#bbb", exponentformat: "power" },
      yaxis2: { domain: [0, 0.32], title: { text: `${t("hw.live.output")}${unit(this.units.u)}`, font: { size: 13 } }, gridcolor: "#e6e6e6", zerolinecolor: "#999", exponentformat: "power" },
      ...(this.extra.length ? { yaxis3: { overlaying: "y", side: "right", showgrid: false, zeroline: false,
        title: { text: `${this.extra.map((s) => this.labels[s] || s).join(", ")}${unit(this.units[this.extra[0]])}`, font: { size: 12 } },
        exponentformat: "power" } } : {}),
      legend: { orientation: "h", x: 0, xanchor: "left", y: 1.0, yanchor: "bottom", font: { size: 12 } },
      hovermode: "closest",
      shapes, annotations,
      uirevision: "live",
      plot_bgcolor: "#ffffff", paper_bgcolor: "#ffffff",
    };
  }

  /** Queue one telemetry message (contiguous samples from seq_first). */
  push(msg) {
    const n = 3 + this.extra.length;
    const p = this.pending || (this.pending = { x: Array.from({ length: n }, () => []), y: Array.from({ length: n }, () => []) });
    const { t: ts, signals } = msg;
    const rows = [signals.r, signals.y, signals.u, ...this.extra.map((s) => signals[s] || [])];
    for (let i = 0; i < ts.length; i++) {
      if ((msg.seq_first + i) % this.stride !== 0) continue;
      for (let j = 0; j < n; j++) { p.x[j].push(ts[i]); p.y[j].push(rows[j][i] ?? null); }
    }
    this.lastT = ts.length ? ts[ts.length - 1] : this.lastT;
    this.schedule();
  }

  schedule() {
    if (!this.frame) this.frame = requestAnimationFrame(() => this.flush());
  }

  flush() {
    this.frame = 0;
    const p = this.pending;
    this.pending = null;
    if (!p || !p.x[0].length || !this.div.data) return;
    window.Plotly.extendTraces(this.div, p, this.traceIndices, this.maxPoints);
    this.points = Math.min(this.maxPoints, this.points + p.x[0].length);
    this.div.dataset.points = String(this.points);
  }

  /**
   * The run ended: mark the moment; the firmware holds the output at 0 outside RUNNING
   * (no telemetry then), so the u trace is drawn down to 0 at the stop.
   */
  end(key, dt) {
    this.flush();
    if (this.lastT === undefined || !this.div.data) return Promise.resolve();
    const tz = this.lastT + dt;
    this.marks.push({ t: this.lastT, key });
    window.Plotly.extendTraces(this.div, { x: [[tz]], y: [[0]] }, [2], this.maxPoints);
    this.points = Math.min(this.maxPoints, this.points + 1);
    this.div.dataset.points = String(this.points);
    return window.Plotly.relayout(this.div, { shapes: this.layout().shapes, annotations: this.layout().annotations });
  }

  /** Language changed: names and axis titles. */
  relabel(labels) {
    if (labels) this.labels = labels;
    if (!this.div.data) return;
    window.Plotly.restyle(this.div, { name: [this.labels.r, this.labels.y, this.labels.u, ...this.extra.map((s) => this.labels[s] || s)] },
      this.traceIndices);
    const l = this.layout();
    window.Plotly.relayout(this.div, { "xaxis.title.text": l.xaxis.title.text, "yaxis.title.text": l.yaxis.title.text,
      "yaxis2.title.text": l.yaxis2.title.text, annotations: l.annotations,
      ...(l.yaxis3 ? { "yaxis3.title.text": l.yaxis3.title.text } : {}) });
  }
}
