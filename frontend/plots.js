// Plotly figures: one plot per signal panel (shared time axis), or Bode plots.
// Current design: the signal's own style, full colour. Lecture reference: dashed, faded.
import { t, tr } from "./i18n.js";
import { h } from "./common.js";
import { seriesOf } from "./freq.js";

const PALETTE = ["#1f5fbf", "#d62728", "#2a9d3a", "#e67e00", "#8e44ad", "#8c564b", "#d6459b", "#138a9e", "#7f7f00"];
const REF_COLOR = "#333333";
const PANEL_HEIGHT = { main: 275 };
const OTHER_HEIGHT = 165;
const CONFIG = {
  responsive: true,
  displaylogo: false,
  modeBarButtonsToRemove: ["lasso2d", "select2d", "autoScale2d"],
  toImageButtonOptions: { format: "png", scale: 2 },
};
const CURRENT_DASH = { solid: "solid", dashed: "dashdot", dotted: "dot" };

function sameArray(a, b) {
  if (!a || !b || a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
  return true;
}

function panelName(key) {
  const k = `panel.${key}`;
  const s = t(k);
  return s === k ? key : s;
}

export class Plots {
  /** container: #plots; detail: scenario detail from the API. */
  constructor(container, detail) {
    this.container = container;
    this.detail = detail;
    this.frequency = detail.kind === "frequency";
    this.info = new Map((detail.signal_info || []).map((s) => [s.name, s]));
    this.colors = new Map();
    let i = 0;
    for (const s of detail.signal_info || []) {
      if (s.name === detail.reference_signal) this.colors.set(s.name, REF_COLOR);
      else this.colors.set(s.name, PALETTE[i++ % PALETTE.length]);
    }
    this.divs = new Map();
    this.syncing = false;
  }

  color(name) {
    if (!this.colors.has(name)) this.colors.set(name, PALETTE[this.colors.size % PALETTE.length]);
    return this.colors.get(name);
  }

  label(name) {
    const info = this.info.get(name);
    return info ? tr(info.label) || name : name;
  }

  /** Panels in order of first appearance: [{key, signals: [...]}]. */
  panels(result) {
    if (this.frequency) {
      const f = result.frequency || {};
      const out = [{ key: "main", title: "magnitude", signals: seriesOf(f, "magnitude_db").map((s) => s.key) }];
      const ph = seriesOf(f, "phase_deg");
      if (ph.length) out.push({ key: "phase", title: "phase", signals: ph.map((s) => s.key) });
      return out;
    }
    const names = Object.keys(result.signals || {});
    const order = [];
    const byPanel = new Map();
    const add = (panel, name) => {
      if (!byPanel.has(panel)) { byPanel.set(panel, []); order.push(panel); }
      byPanel.get(panel).push(name);
    };
    for (const s of this.detail.signal_info || []) if (names.includes(s.name)) add(s.panel || "main", s.name);
    for (const n of names) if (!this.info.has(n)) add("other", n);
    return order.map((key) => ({ key, title: key, signals: byPanel.get(key) }));
  }

  ensureDivs(panels) {
    const keys = panels.map((p) => p.key).join(",");
    if (this.layoutKeys === keys) return;
    this.layoutKeys = keys;
    for (const div of this.divs.values()) if (window.Plotly) window.Plotly.purge(div);
    this.container.replaceChildren();
    this.divs.clear();
    for (const p of panels) {
      const div = h("div", { class: `plot plot-${p.key}`, id: `plot-${p.key}`, "data-testid": `plot-${p.key}`, "data-seq": "-1", role: "img" });
      this.container.append(div);
      this.divs.set(p.key, div);
    }
  }

  traces(result, panel) {
    const ref = result.reference || null;
    const refSig = this.detail.reference_signal;
    const out = [];
    const unitOf = (n) => (this.info.get(n) || {}).unit || "";
    if (this.frequency) {
      const f = result.frequency || {};
      const rf = ref && ref.frequency;
      const field = panel.key === "main" ? "magnitude_db" : "phase_deg";
      const unit = panel.key === "main" ? "dB" : "deg";
      // magnitude_db / phase_deg: {name: [...]} or a plain list (one curve, key "L")
      const curBy = new Map(seriesOf(f, field).map((s) => [s.key, s.y]));
      const refBy = new Map(seriesOf(rf, field).map((s) => [s.key, s.y]));
      for (const n of panel.signals) {
        const color = this.color(n);
        const label = this.label(n);
        if (refBy.has(n)) {
          out.push({ type: "scatter", mode: "lines", x: rf.omega, y: refBy.get(n), name: label + t("plots.lectureSuffix"),
            legendgroup: n, showlegend: false, opacity: 0.6, line: { color, dash: "dash", width: 1.8 },
            meta: { signal: n, role: "reference" },
            hovertemplate: `${label}${t("plots.lectureSuffix")}<br>ω=%{x:.3g} rad/s<br>%{y:.3g} ${unit}<extra></extra>` });
        }
        out.push({ type: "scatter", mode: "lines", x: f.omega, y: curBy.get(n), name: label, legendgroup: n,
          line: { color, width: 2.4 }, meta: { signal: n, role: "current" },
          hovertemplate: `${label}<br>ω=%{x:.3g} rad/s<br>%{y:.3g} ${unit}<extra></extra>` });
      }
      return out;
    }
    for (const n of panel.signals) {
      const info = this.info.get(n) || {};
      const color = this.color(n);
      const label = this.label(n);
      const unit = unitOf(n);
      const isR = n === refSig;
      const style = isR ? "dotted" : info.style || "solid";
      const cur = result.signals[n];
      const refY = ref && ref.signals ? ref.signals[n] : null;
      if (refY && !(isR && sameArray(refY, cur) && sameArray(ref.t, result.t))) {
        out.push({ type: "scatter", mode: "lines", x: ref.t, y: refY, name: label + t("plots.lectureSuffix"),
          legendgroup: n, showlegend: false, opacity: isR ? 0.45 : 0.55,
          line: { color, dash: style === "dotted" ? "dot" : "dash", width: isR ? 1.6 : 1.8 },
          meta: { signal: n, role: "reference" },
          hovertemplate: `${label}${t("plots.lectureSuffix")}<br>t=%{x:.3f} s<br>%{y:.4g} ${unit}<extra></extra>` });
      }
      out.push({ type: "scatter", mode: "lines", x: result.t, y: cur, name: label, legendgroup: n,
        line: { color, dash: CURRENT_DASH[style] || "solid", width: isR ? 2 : 2.4 },
        meta: { signal: n, role: "current" },
        hovertemplate: `${label}<br>t=%{x:.3f} s<br>%{y:.4g} ${unit}<extra></extra>` });
    }
    return out;
  }

  layout(result, panel, isLast) {
    const units = [...new Set(panel.signals.map((n) => (this.info.get(n) || {}).unit).filter(Boolean))];
    let ytitle;
    let xaxis;
    if (this.frequency) {
      ytitle = panel.key === "main" ? t("plots.magnitude") : t("plots.phase");
      xaxis = { type: "log", title: { text: isLast ? t("plots.omega") : "" }, exponentformat: "power" };
    } else {
      ytitle = `${panelName(panel.title)}${units.length ? ` [${units.join(", ")}]` : ""}`;
      xaxis = { title: { text: isLast ? t("plots.time") : "", standoff: 4 }, zeroline: false };
    }
    const shapes = [];
    if (!this.frequency && result.diverged_at !== null && result.diverged_at !== undefined) {
      shapes.push({ type: "line", xref: "x", yref: "paper", x0: result.diverged_at, x1: result.diverged_at, y0: 0, y1: 1,
        line: { color: "#c0392b", width: 2, dash: "dot" } });
    }
    const diverged = !this.frequency && result.diverged_at !== null && result.diverged_at !== undefined;
    const yaxis = { title: { text: ytitle, font: { size: 13 } }, exponentformat: "power", gridcolor: "#e6e6e6", zerolinecolor: "#bbb" };
    if (diverged && result.reference && result.reference.signals) {
      // keep the lecture's scale: the diverging curve leaves the plot instead of flattening the rest
      let lo = Infinity; let hi = -Infinity;
      for (const n of panel.signals) {
        for (const v of result.reference.signals[n] || []) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      }
      if (Number.isFinite(lo) && Number.isFinite(hi)) {
        const pad = Math.max(hi - lo, Math.abs(hi), Math.abs(lo), 1e-12) * 0.5;
        yaxis.range = [lo - pad, hi + pad];
        yaxis.autorange = false;
      }
    }
    return {
      height: PANEL_HEIGHT[panel.key] || OTHER_HEIGHT,
      margin: { l: 78, r: 14, t: 26, b: isLast ? 44 : 26 },
      font: { family: "system-ui, 'Noto Sans CJK JP', 'Noto Sans JP', 'Hiragino Sans', 'Yu Gothic', sans-serif", size: 13 },
      xaxis: { ...xaxis, automargin: false, gridcolor: "#e6e6e6" },
      yaxis,
      legend: { orientation: "h", x: 0, xanchor: "left", y: 1.0, yanchor: "bottom", font: { size: 12 }, bgcolor: "rgba(255,255,255,0)" },
      hovermode: "closest",
      uirevision: `${this.detail.id}-${panel.key}-${diverged ? "diverged" : "ok"}`,
      shapes,
      plot_bgcolor: "#ffffff",
      paper_bgcolor: "#ffffff",
    };
  }

  /** Draw a result; resolves when every plot is drawn. */
  async draw(result, seq) {
    const panels = this.panels(result);
    this.ensureDivs(panels);
    const jobs = panels.map((p, i) => {
      const div = this.divs.get(p.key);
      div.setAttribute("aria-label", `${panelName(p.title)}: ${p.signals.map((n) => this.label(n)).join(", ")}`);
      return window.Plotly.react(div, this.traces(result, p), this.layout(result, p, i === panels.length - 1), CONFIG)
        .then(() => this.hookSync(div));
    });
    await Promise.all(jobs);
    for (const div of this.divs.values()) div.setAttribute("data-seq", String(seq));
    this.container.setAttribute("data-seq", String(seq));
  }

  /** Zooming the time (or ω) axis of one plot zooms all of them. */
  hookSync(div) {
    if (div.dataset.synced) return;
    div.dataset.synced = "1";
    div.on("plotly_relayout", (ev) => {
      if (this.syncing) return;
      const upd = {};
      if ("xaxis.range[0]" in ev) { upd["xaxis.range"] = [ev["xaxis.range[0]"], ev["xaxis.range[1]"]]; }
      else if (ev["xaxis.range"]) upd["xaxis.range"] = ev["xaxis.range"];
      else if (ev["xaxis.autorange"]) upd["xaxis.autorange"] = true;
      if (!Object.keys(upd).length) return;
      this.syncing = true;
      const others = [...this.divs.values()].filter((d) => d !== div);
      Promise.all(others.map((d) => window.Plotly.relayout(d, upd))).finally(() => { this.syncing = false; });
    });
  }
}
