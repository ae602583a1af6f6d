// Plotly figures: one plot per signal panel (shared time axis), or Bode plots.
//
// Two reference styles:
//  - "dashed" (the hardware page): current solid, reference dashed and faded;
//  - "band" (the scenario page): the current run is a thin line drawn on top; the lecture's
//    settings are a wide light band drawn under it, so at the lecture's values the lecture
//    curve shows as a halo around the current one. Dash keeps the lecture's own meaning
//    (solid / dashed / dotted as the lecture's figure draws that signal), colour names the
//    signal. Pinned runs are thin lines with a marker symbol per pin. Rise (10–90 %) and
//    settling (±2 %) markers sit on the output.
// Only the plots whose figure changed are redrawn, in place (lab/plotkit.js drawPlot).
import { t, tr } from "./i18n.js";
import { h, fmt } from "./common.js";
import { seriesOf } from "./freq.js";
import { FONT, PALETTE, plotConfig, drawPlot, moveTraces, isStale, isNarrow } from "./lab/plotkit.js";
import { panelLabel, panelUnit, curveLabel } from "./lab/labels.js";
import { plotlyText, renderRich } from "./lab/tex.js";

const REF_COLOR = "#333333";
const PANEL_HEIGHT = { main: 275, calibration: 300, surface: 420 };
// a surface of σ_min spans many decades: coloured by log₁₀, zero clipped to this floor
const SURFACE_LOG_FLOOR = -12;
const OTHER_HEIGHT = 165;
const CURRENT_DASH = { solid: "solid", dashed: "dashdot", dotted: "dot" };
const BAND_DASH = { solid: "solid", dashed: "dash", dotted: "dot" };
export const PIN_SYMBOLS = ["circle-open", "square-open", "diamond-open", "triangle-up-open", "x-thin-open", "star-open"];
export const PIN_GLYPHS = ["○", "□", "◇", "△", "×", "☆"];
const MARK_COLOR = "#3b3b3b";

/** #rrggbb + alpha → rgba(): a band's transparency in its stroke, not in a group opacity
 * (which would make the browser paint the trace offscreen on every frame). */
export function withAlpha(hex, a) {
  const m = /^#([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i.exec(hex);
  if (!m) return hex;
  return `rgba(${parseInt(m[1], 16)}, ${parseInt(m[2], 16)}, ${parseInt(m[3], 16)}, ${a})`;
}

function sameArray(a, b) {
  if (!a || !b || a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
  return true;
}

/** Linear interpolation of ys at x (xs increasing); null outside. */
function interp(xs, ys, x) {
  if (!xs || !ys || !xs.length) return null;
  let lo = 0; let hi = xs.length - 1;
  if (x < xs[lo] || x > xs[hi]) return null;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (xs[mid] <= x) lo = mid; else hi = mid; }
  const a = ys[lo]; const b = ys[hi];
  if (a === null || b === null) return null;
  const f = xs[hi] === xs[lo] ? 0 : (x - xs[lo]) / (xs[hi] - xs[lo]);
  return a + f * (b - a);
}

/**
 * Rise (10 % and 90 % of each step) and settling points of the output, from the run's
 * per-step metrics: [{kind: "rise"|"settle", t, y, step}] (at most 8 steps).
 */
export function stepMarks(result, detail) {
  const out = [];
  const steps = Array.isArray(result.steps) ? result.steps.slice(0, 8) : [];
  const tt = result.t;
  const y = result.signals && result.signals[detail.output_signal];
  const r = result.signals && result.signals[detail.reference_signal];
  if (!tt || !y || !r) return out;
  steps.forEach((s, k) => {
    if (typeof s.t_step !== "number" || typeof s.step_size !== "number" || !s.step_size) return;
    // the level before the step: the new level (the reference later in the segment) − the step
    const probe = s.t_step + (typeof s.settling_time === "number" ? s.settling_time : typeof s.rise_time === "number" ? s.rise_time : NaN);
    const rAfter = Number.isFinite(probe) ? interp(tt, r, probe) : null;
    if (rAfter === null) return;
    const base = rAfter - s.step_size;
    if (typeof s.rise_time === "number") {
      const l10 = base + 0.1 * s.step_size;
      let i = tt.findIndex((x) => x >= s.t_step);
      if (i < 0) return;
      for (; i < tt.length; i++) if (y[i] !== null && (y[i] - l10) * Math.sign(s.step_size) >= 0) break;
      if (i < tt.length) {
        let t10 = tt[i];
        if (i > 0 && y[i - 1] !== null && y[i] !== y[i - 1]) t10 = tt[i - 1] + (l10 - y[i - 1]) / (y[i] - y[i - 1]) * (tt[i] - tt[i - 1]);
        const t90 = t10 + s.rise_time;
        out.push({ kind: "rise", t: t10, y: l10, step: k, pct: 10 });
        out.push({ kind: "rise", t: t90, y: interp(tt, y, t90) ?? base + 0.9 * s.step_size, step: k, pct: 90, rise: s.rise_time });
      }
    }
    if (typeof s.settling_time === "number") {
      const ts = s.t_step + s.settling_time;
      const ys = interp(tt, y, ts);
      if (ys !== null) out.push({ kind: "settle", t: ts, y: ys, step: k, settle: s.settling_time });
    }
  });
  return out;
}

const SVGNS = "http://www.w3.org/2000/svg";
const SWATCH_GLYPH = { "circle-open": "○", "square-open": "□", "diamond-open": "◇", "triangle-up-open": "△", "x-thin-open": "×",
  "star-open": "☆", diamond: "◇", "line-ns": "|", "circle": "●" };

/** A small drawing of a trace's line (and marker) for the HTML legend. */
export function legendSwatch(tr) {
  const svg = document.createElementNS(SVGNS, "svg");
  svg.setAttribute("width", "30"); svg.setAttribute("height", "14"); svg.setAttribute("aria-hidden", "true");
  svg.setAttribute("class", "legend-swatch");
  const line = tr.line || {};
  const color = line.color || (tr.marker && tr.marker.color) || "#333";
  if (tr.mode !== "markers") {
    const l = document.createElementNS(SVGNS, "line");
    const w = Math.min(line.width || 2, 8);
    for (const [a, v] of [["x1", 1], ["y1", 7], ["x2", 29], ["y2", 7], ["stroke", color], ["stroke-width", w], ["opacity", tr.opacity ?? 1]]) l.setAttribute(a, String(v));
    const dash = { dash: "6 4", dot: "1.5 3", dashdot: "6 3 1.5 3", longdash: "9 4" }[line.dash];
    if (dash) l.setAttribute("stroke-dasharray", dash);
    svg.append(l);
  }
  const sym = tr.marker && tr.marker.symbol;
  if (sym && (tr.mode || "").includes("markers")) {
    const txt = document.createElementNS(SVGNS, "text");
    txt.setAttribute("x", "15"); txt.setAttribute("y", "11"); txt.setAttribute("text-anchor", "middle");
    txt.setAttribute("font-size", "11"); txt.setAttribute("fill", (tr.marker.line && tr.marker.line.color) || tr.marker.color || color);
    txt.textContent = SWATCH_GLYPH[sym] || "●";
    svg.append(txt);
  }
  return svg;
}

export class Plots {
  /**
   * container: #plots; detail: scenario detail from the API.
   * options: {referenceStyle: "dashed"|"band", markers: bool, pins: () => [{id, n, label, run}]}
   */
  constructor(container, detail, options = {}) {
    this.container = container;
    this.detail = detail;
    this.options = options;
    this.band = options.referenceStyle === "band";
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
    this.lastPanels = [];
    this.drawCount = 0;
    this.hiddenGroups = new Set();
    this.legends = new Map();
  }

  color(name) {
    if (!this.colors.has(name)) this.colors.set(name, PALETTE[this.colors.size % PALETTE.length]);
    return this.colors.get(name);
  }

  /** A signal's label (plain notation) in the current language. */
  rawLabel(name) {
    const info = this.info.get(name);
    if (!info && this.frequency) return curveLabel(this.detail, name);
    return info ? tr(info.label) || name : name;
  }

  /** A signal's label as plotly shows it (subscripts). */
  label(name) {
    return plotlyText(this.rawLabel(name));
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
    const out = order.map((key) => ({ key, title: key, signals: byPanel.get(key) }));
    if ((this.band || this.detail.kind === "static") && calibrationOf(result)) out.unshift({ key: "calibration", title: "calibration", signals: [], own: true });
    const surface = surfaceOf(this.detail, result);
    if (surface) out.unshift({ key: "surface", title: "surface", signals: [], own: true, field: surface.key });
    return out;
  }

  panelTitle(key) {
    if (this.frequency) return key === "main" ? t("plots.magnitude") : t("plots.phase");
    return panelLabel(this.detail, key);
  }

  ensureDivs(panels) {
    const keys = panels.map((p) => p.key).join(",");
    if (this.layoutKeys === keys) return;
    this.layoutKeys = keys;
    for (const div of this.divs.values()) if (window.Plotly) window.Plotly.purge(div);
    this.container.replaceChildren();
    this.divs.clear();
    this.legends = new Map();
    for (const p of panels) {
      const div = h("div", { class: `plot plot-${p.key}`, id: `plot-${p.key}`, "data-testid": `plot-${p.key}`, "data-seq": "-1", role: "img" });
      if (this.band) {
        const legend = h("div", { class: "plot-legend", "data-testid": `legend-${p.key}`, role: "group" });
        this.legends.set(p.key, legend);
        this.container.append(h("div", { class: `plot-wrap plot-wrap-${p.key}` }, legend, div));
      } else {
        this.container.append(div);
      }
      this.divs.set(p.key, div);
    }
  }

  /** The HTML legend of a panel (band mode): one button per legend group, toggling it. */
  renderLegend(panel, traces) {
    const box = this.legends && this.legends.get(panel.key);
    if (!box) return;
    const seen = new Map();
    for (const tr of traces) {
      if (tr.showlegend === false && !(tr.meta && tr.meta.keep)) continue;
      const g = tr.legendgroup || tr.name;
      if (!seen.has(g)) seen.set(g, tr);
    }
    const entries = [...seen.entries()].sort((a, b) => (a[1].legendrank || 0) - (b[1].legendrank || 0));
    const sig = `${panel.title}|${entries.map(([g, tr]) => `${g}:${(tr.meta || {}).legend}:${tr.visible}:${JSON.stringify(tr.line || {})}:${JSON.stringify((tr.marker || {}).symbol || "")}`).join("|")}`;
    if (box.dataset.sig === sig) return;
    box.dataset.sig = sig;
    box.setAttribute("aria-label", t("plots.legend", { panel: this.panelTitle(panel.title) }));
    box.replaceChildren(...entries.map(([g, tr]) => {
      const on = tr.visible !== "legendonly";
      const btn = h("button", { type: "button", class: `legend-item${on ? "" : " off"}`, "aria-pressed": String(on), "data-group": g,
        title: t(on ? "plots.legendHide" : "plots.legendShow") });
      btn.append(legendSwatch(tr), renderRich(h("span", { class: "legend-label" }), (tr.meta && tr.meta.legend) || tr.name));
      btn.addEventListener("click", () => {
        if (this.hiddenGroups.has(g)) this.hiddenGroups.delete(g); else this.hiddenGroups.add(g);
        if (this.lastResult) this.draw(this.lastResult, this.lastSeq);
      });
      return btn;
    }));
  }

  frequencyTraces(result, panel) {
    const ref = result.reference || null;
    const out = [];
    const f = result.frequency || {};
    const rf = ref && ref.frequency;
    const field = panel.key === "main" ? "magnitude_db" : "phase_deg";
    const unit = panel.key === "main" ? "dB" : "°";
    // magnitude_db / phase_deg: {name: [...]} or a plain list (one curve, key "L")
    const curBy = new Map(seriesOf(f, field).map((s) => [s.key, s.y]));
    const refBy = new Map(seriesOf(rf, field).map((s) => [s.key, s.y]));
    for (const n of panel.signals) {
      const color = this.color(n);
      const label = this.label(n);
      if (refBy.has(n)) {
        out.push({ type: "scatter", mode: "lines", x: rf.omega, y: refBy.get(n), name: label + t("plots.lectureSuffix"),
          legendgroup: `${n}-ref`, showlegend: this.band, opacity: this.band ? 1 : 0.6,
          line: this.band ? { color: withAlpha(color, 0.25), width: 7 } : { color, dash: "dash", width: 1.8 },
          meta: { signal: n, role: "reference", legend: this.rawLabel(n) + t("plots.lectureSuffix") }, legendrank: 200,
          hovertemplate: `${label}${t("plots.lectureSuffix")}<br>ω=%{x:.3g} rad/s<br>%{y:.3g} ${unit}<extra></extra>` });
      }
      out.push({ type: "scatter", mode: "lines", x: f.omega, y: curBy.get(n), name: label, legendgroup: n,
        line: { color, width: this.band ? 2.2 : 2.4 }, meta: { signal: n, role: "current", legend: this.rawLabel(n) }, legendrank: 100,
        hovertemplate: `${label}<br>ω=%{x:.3g} rad/s<br>%{y:.3g} ${unit}<extra></extra>` });
    }
    return out;
  }

  traces(result, panel) {
    if (this.frequency) return this.frequencyTraces(result, panel);
    if (panel.key === "calibration") return this.calibrationTraces(result);
    if (panel.key === "surface") return this.surfaceTraces(result);
    const ref = result.reference || null;
    const refSig = this.detail.reference_signal;
    const out = [];
    const unitOf = (n) => (this.info.get(n) || {}).unit || "";
    const refs = [];
    const pins = [];
    const curs = [];
    const pinList = this.band && this.options.pins ? this.options.pins() : [];
    for (const n of panel.signals) {
      const info = this.info.get(n) || {};
      const color = this.color(n);
      const label = this.label(n);
      const raw = this.rawLabel(n);
      const unit = unitOf(n);
      const isR = n === refSig;
      const style = isR ? "dotted" : info.style || "solid";
      const cur = result.signals[n];
      const refY = ref && ref.signals ? ref.signals[n] : null;
      const refSame = isR && sameArray(refY, cur) && sameArray(ref.t, result.t);
      if (refY && !refSame) {
        if (this.band) {
          refs.push({ type: "scatter", mode: "lines", x: ref.t, y: refY, name: label + t("plots.lectureSuffix"),
            legendgroup: `${n}-ref`, showlegend: true, legendrank: 200,
            line: { color: withAlpha(color, isR ? 0.2 : 0.25), dash: BAND_DASH[style] || "solid", width: isR ? 5 : 7 },
            meta: { signal: n, role: "reference", legend: raw + t("plots.lectureSuffix") },
            hovertemplate: `${label}${t("plots.lectureSuffix")}<br>t=%{x:.3f} s<br>%{y:.4g} ${unit}<extra></extra>` });
        } else {
          refs.push({ type: "scatter", mode: "lines", x: ref.t, y: refY, name: label + t("plots.lectureSuffix"),
            legendgroup: n, showlegend: false, opacity: isR ? 0.45 : 0.55,
            line: { color, dash: style === "dotted" ? "dot" : "dash", width: isR ? 1.6 : 1.8 },
            meta: { signal: n, role: "reference" },
            hovertemplate: `${label}${t("plots.lectureSuffix")}<br>t=%{x:.3f} s<br>%{y:.4g} ${unit}<extra></extra>` });
        }
      }
      pinList.forEach((pin, k) => {
        const py = pin.run.signals && pin.run.signals[n];
        if (!py || (isR && sameArray(py, cur))) return;
        pins.push({ type: "scatter", mode: "lines+markers", x: pin.run.t, y: py,
          name: `${label} (${pin.label})`, legendgroup: `pin-${pin.id}`, legendrank: 300 + k,
          showlegend: true,
          line: { color, dash: BAND_DASH[style] || "solid", width: 1.3 },
          marker: { symbol: PIN_SYMBOLS[pin.n % PIN_SYMBOLS.length], size: 7, color, maxdisplayed: 14, line: { width: 1.4, color } },
          meta: { signal: n, role: "pin", pin: pin.id, legend: `${raw} (${pin.label})` },
          hovertemplate: `${label} (${pin.label})<br>t=%{x:.3f} s<br>%{y:.4g} ${unit}<extra></extra>` });
      });
      curs.push({ type: "scatter", mode: "lines", x: result.t, y: cur, name: label, legendgroup: n,
        line: { color, dash: (this.band ? BAND_DASH : CURRENT_DASH)[style] || "solid", width: isR ? 2 : (this.band ? 2.2 : 2.4) },
        meta: { signal: n, role: "current", legend: raw }, legendrank: 100,
        hovertemplate: `${label}<br>t=%{x:.3f} s<br>%{y:.4g} ${unit}<extra></extra>` });
    }
    // the lecture under, pins between, the current run on top
    out.push(...refs, ...pins, ...curs);
    if (this.band && this.options.markers && panel.signals.includes(this.detail.output_signal)) out.push(...this.markTraces(result));
    return out;
  }

  markTraces(result) {
    const marks = stepMarks(result, this.detail);
    if (!marks.length) return [];
    const rise = marks.filter((m) => m.kind === "rise");
    const settle = marks.filter((m) => m.kind === "settle");
    const out = [];
    if (rise.length) {
      out.push({ type: "scatter", mode: "markers", x: rise.map((m) => m.t), y: rise.map((m) => m.y),
        name: t("plots.mark.rise"), legendgroup: "marks-rise", legendrank: 400,
        customdata: rise.map((m) => (m.pct === 90 ? `${t("plots.mark.riseTime")} = ${fmt(m.rise)} s` : "10 %")),
        marker: { symbol: "diamond", size: 8, color: "#ffffff", line: { color: MARK_COLOR, width: 1.6 } },
        meta: { role: "rise", legend: t("plots.mark.rise") }, hovertemplate: `${t("plots.mark.rise")}<br>%{customdata}<br>t=%{x:.3f} s<extra></extra>` });
    }
    if (settle.length) {
      out.push({ type: "scatter", mode: "markers", x: settle.map((m) => m.t), y: settle.map((m) => m.y),
        name: t("plots.mark.settle"), legendgroup: "marks-settle", legendrank: 401,
        customdata: settle.map((m) => `${t("plots.mark.settleTime")} = ${fmt(m.settle)} s`),
        marker: { symbol: "line-ns", size: 14, color: MARK_COLOR, line: { color: MARK_COLOR, width: 2.2 } },
        meta: { role: "settle", legend: t("plots.mark.settle") }, hovertemplate: `${t("plots.mark.settle")}<br>%{customdata}<br>t=%{x:.3f} s<extra></extra>` });
    }
    return out;
  }

  /**
   * Texts of the calibration panel from the scenario's labels of design.calibration_curve
   * (fields: x, y, y_fit, y_lecture, axis_x, axis_y), each falling back to fig. 12.5's.
   */
  calibrationText() {
    const info = (this.detail.design_info || {}).calibration_curve || {};
    const f = info.fields || {};
    const text = (key, fallback) => (f[key] ? tr(f[key].label) : fallback);
    const axis = (key, fallback) => (f[key] ? `${tr(f[key].label)}${f[key].unit ? ` [${f[key].unit}]` : ""}` : fallback);
    const unit = (key, fallback) => (f[key] ? f[key].unit || "" : fallback);
    return {
      x: axis("axis_x", t("plots.calib.x")), y: axis("axis_y", t("plots.calib.y")),
      xUnit: unit("axis_x", "V"), yUnit: unit("axis_y", "m"),
      samples: text("y", t("plots.calib.samples")), fit: text("y_fit", t("plots.calib.fit")),
      lecture: text("y_lecture", t("plots.calib.lecture")),
      truth: text("y_true", t("plots.calib.truth")),
    };
  }

  calibrationTraces(result) {
    const cur = calibrationOf(result);
    const txt = this.calibrationText();
    // the lecture's (12.2) at the fit's points when the run carries it, else the lecture run's fit
    const lectureCurve = Array.isArray(cur.y_lecture) ? { x_fit: cur.x_fit, y_fit: cur.y_lecture } : null;
    const ref = lectureCurve || (result.reference ? calibrationOf(result.reference) : null);
    const color = PALETTE[0];
    const out = [];
    const at = `x=%{x:.3f}${txt.xUnit ? ` ${txt.xUnit}` : ""}<br>y=%{y:.4f}${txt.yUnit ? ` ${txt.yUnit}` : ""}<extra></extra>`;
    if (ref) {
      out.push({ type: "scatter", mode: "lines", x: ref.x_fit, y: ref.y_fit, name: plotlyText(txt.lecture),
        legendgroup: "calib-ref", line: { color: withAlpha(color, 0.25), width: 7 }, meta: { signal: "calibration", role: "reference", legend: txt.lecture },
        legendrank: 200, hovertemplate: `${plotlyText(txt.lecture)}<br>${at}` });
    }
    if (Array.isArray(cur.y_true)) {
      // the twin's own sensor, which the samples come from and the cubic approximates
      out.push({ type: "scatter", mode: "lines", x: cur.x_fit, y: cur.y_true, name: plotlyText(txt.truth),
        legendgroup: "calib-true", line: { color: "#555", width: 1.4, dash: "dot" }, meta: { signal: "truth", role: "current", legend: txt.truth },
        legendrank: 150, hovertemplate: `${plotlyText(txt.truth)}<br>${at}` });
    }
    out.push({ type: "scatter", mode: "markers", x: cur.x, y: cur.y, name: plotlyText(txt.samples), legendgroup: "calib-samples",
      marker: { symbol: "circle-open", size: 7, color: "#d62728", line: { width: 1.4 } }, meta: { signal: "samples", role: "current", legend: txt.samples },
      legendrank: 101, hovertemplate: `${plotlyText(txt.samples)}<br>${at}` });
    out.push({ type: "scatter", mode: "lines", x: cur.x_fit, y: cur.y_fit, name: plotlyText(txt.fit), legendgroup: "calib-fit",
      line: { color, width: 2.2 }, meta: { signal: "calibration", role: "current", legend: txt.fit }, legendrank: 100,
      hovertemplate: `${plotlyText(txt.fit)}<br>${at}` });
    return out;
  }

  /** Labels of a surface's axes (design_info fields x, y, z, zero_x), with units. */
  surfaceText() {
    const s = surfaceOf(this.detail, this.lastResult);
    const f = (s && s.info.fields) || {};
    const label = (k) => (f[k] ? tr(f[k].label) : k);
    const axis = (k) => `${label(k)}${f[k] && f[k].unit ? ` [${f[k].unit}]` : ""}`;
    return { x: axis("x"), y: axis("y"), z: label("z"), zTex: (f.z && f.z.tex) || "", zero: label("zero_x"),
      xUnit: (f.x && f.x.unit) || "", yUnit: (f.y && f.y.unit) || "" };
  }

  /** A surface (design kind "surface") as a heatmap of log₁₀ z, its zero set as dots. */
  surfaceTraces(result) {
    const s = surfaceOf(this.detail, result);
    if (!s) return [];
    const d = s.value;
    const txt = this.surfaceText();
    // the symbol of z (its TeX, \sigma_{min} → σ_min) names the colour bar: the label is long
    const zName = plotlyText(txt.zTex ? txt.zTex.replace(/\\/g, "").replace(/[{}]/g, "") : txt.z);
    const logZ = d.z.map((row) => row.map((v) => (typeof v === "number" && v > 0 ? Math.max(Math.log10(v), SURFACE_LOG_FLOOR) : SURFACE_LOG_FLOOR)));
    const at = `${plotlyText(txt.x)} = %{x:.3f}<br>${plotlyText(txt.y)} = %{y:.3f}`;
    const narrow = isNarrow();
    const out = [{ type: "heatmap", x: d.x, y: d.y, z: logZ, customdata: d.z, colorscale: "Viridis", zsmooth: false,
      name: plotlyText(txt.z), legendgroup: "surface", meta: { signal: "surface", role: "current", legend: txt.z }, legendrank: 100,
      colorbar: { title: { text: `log<sub>10</sub> ${zName}`, side: "right" }, thickness: narrow ? 10 : 14, len: 0.95, x: 1.0, xpad: 4,
        tickfont: { size: narrow ? 10 : 11 } },
      hovertemplate: `${at}<br>${zName} = %{customdata:.3g}<extra></extra>` }];
    if (Array.isArray(d.zero_x) && d.zero_x.length) {
      out.push({ type: "scatter", mode: "markers", x: d.zero_x, y: d.zero_y, name: plotlyText(txt.zero), legendgroup: "surface-zero",
        marker: { symbol: "circle", size: narrow ? 3 : 4, color: "#ff4d4d", line: { width: 0 } },
        meta: { signal: "surface-zero", role: "current", legend: txt.zero }, legendrank: 101,
        hovertemplate: `${plotlyText(txt.zero)}<br>${at}<extra></extra>` });
    }
    return out;
  }

  layout(result, panel, isLast) {
    const narrow = isNarrow();
    let ytitle;
    let xaxis;
    if (this.frequency) {
      ytitle = panel.key === "main" ? t("plots.magnitude") : t("plots.phase");
      xaxis = { type: "log", title: { text: isLast ? t("plots.omega") : "" }, exponentformat: "power" };
    } else if (panel.key === "calibration") {
      const txt = this.calibrationText();
      ytitle = plotlyText(txt.y);
      xaxis = { title: { text: plotlyText(txt.x) }, zeroline: false };
    } else if (panel.key === "surface") {
      const txt = this.surfaceText();
      ytitle = plotlyText(txt.y);
      xaxis = { title: { text: plotlyText(txt.x) }, zeroline: false, constrain: "domain" };
    } else {
      const unit = panelUnit(this.detail, panel.title, panel.signals, (n) => (this.info.get(n) || {}).unit);
      ytitle = `${plotlyText(panelLabel(this.detail, panel.title))}${unit ? ` [${unit}]` : ""}`;
      // no title standoff: plotly would measure every tick label to place the title
      xaxis = { title: { text: isLast || (this.band && narrow) ? t("plots.time") : "" }, zeroline: false };
    }
    const shapes = [];
    if (!this.frequency && !panel.own && result.diverged_at !== null && result.diverged_at !== undefined) {
      shapes.push({ type: "line", xref: "x", yref: "paper", x0: result.diverged_at, x1: result.diverged_at, y0: 0, y1: 1,
        line: { color: "#c0392b", width: 2, dash: "dot" } });
    }
    // a bound the law keeps (|v| ≤ a (10.16), |θ| ≤ a (10.4)): dashed at ±bound on its panel
    const bounds = (result.design && result.design.signal_bounds) || {};
    const bound = Math.max(0, ...(panel.signals || []).map((n) => (Number.isFinite(bounds[n]) ? bounds[n] : 0)));
    if (!this.frequency && bound > 0) {
      for (const y of [bound, -bound]) {
        shapes.push({ type: "line", xref: "paper", yref: "y", x0: 0, x1: 1, y0: y, y1: y, name: "signal-bound",
          line: { color: "#7f8c8d", width: 1.2, dash: "dash" } });
      }
    }
    const diverged = !this.frequency && result.diverged_at !== null && result.diverged_at !== undefined;
    const yaxis = { title: { text: ytitle, font: { size: narrow ? 12 : 13 } }, exponentformat: "power", gridcolor: "#e6e6e6", zerolinecolor: "#bbb" };
    if (diverged && result.reference && result.reference.signals && panel.key !== "calibration") {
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
    let height = PANEL_HEIGHT[panel.key] || OTHER_HEIGHT;
    if (this.band && narrow) height = panel.key === "main" ? 235 : panel.key === "calibration" ? 250 : panel.key === "surface" ? 360 : 165;
    return {
      height,
      margin: { l: narrow ? 58 : 78, r: narrow ? 8 : 14, t: this.band ? 8 : 26, b: isLast || (this.band && narrow) || panel.own ? 44 : 26 },
      font: { family: FONT, size: narrow ? 12 : 13 },
      // explicit types and no tick-label overflow check: plotly then neither scans the data
      // for the axis type nor measures every tick label on each redraw
      xaxis: { type: this.frequency ? "log" : "linear", ...xaxis, automargin: false, gridcolor: "#e6e6e6", ticklabeloverflow: "allow" },
      yaxis: { type: "linear", ...yaxis, ticklabeloverflow: "allow" },
      showlegend: !this.band,
      legend: { orientation: "h", x: 0, xanchor: "left", y: 1.0, yanchor: "bottom", font: { size: narrow ? 10.5 : 12 }, bgcolor: "rgba(255,255,255,0)",
        ...(narrow ? { itemwidth: 30, tracegroupgap: 4 } : {}) },
      hovermode: "closest",
      uirevision: `${this.detail.id}-${panel.key}-${diverged ? "diverged" : "ok"}`,
      shapes,
      plot_bgcolor: "#ffffff",
      paper_bgcolor: "#ffffff",
    };
  }

  /** Whether a plot waits for its full redraw after fast (drag) updates. */
  stale() {
    return [...this.divs.values()].some((d) => isStale(d));
  }

  /**
   * Draw a result; resolves when every plot is drawn. Only changed plots are redrawn.
   * opts.fast (during a drag): move the changed traces in place when the axes can stay.
   */
  async draw(result, seq, opts = {}) {
    const panels = this.panels(result);
    this.lastPanels = panels;
    this.ensureDivs(panels);
    const config = plotConfig();
    let drawn = 0;
    this.lastResult = result;
    this.lastSeq = seq;
    const jobs = panels.map((p, i) => {
      const div = this.divs.get(p.key);
      div.setAttribute("aria-label", `${this.panelTitle(p.title)}: ${p.signals.map((n) => this.rawLabel(n)).join(", ")}`);
      let traces = this.traces(result, p);
      if (this.band) {
        traces = traces.map((tr) => (this.hiddenGroups.has(tr.legendgroup || tr.name) ? { ...tr, visible: "legendonly" } : tr));
        this.renderLegend(p, traces);
        traces = traces.map((tr) => ({ ...tr, showlegend: false }));
      }
      const layout = this.layout(result, p, i === panels.length - 1);
      if (opts.fast && moveTraces(div, traces, layout, config)) { drawn += 1; return Promise.resolve(); }
      return drawPlot(div, traces, layout, config)
        .then((changed) => { if (changed) drawn += 1; if (!p.own) this.hookSync(div); });
    });
    await Promise.all(jobs);
    this.drawCount = drawn;
    for (const div of this.divs.values()) div.setAttribute("data-seq", String(seq));
    this.container.setAttribute("data-seq", String(seq));
    this.container.setAttribute("data-redrawn", String(drawn));
  }

  /** The plots in order, for an export: [{div, height}]. */
  plotDivs() {
    return this.lastPanels.map((p) => this.divs.get(p.key)).filter(Boolean).map((div) => ({ div, height: div.layout ? div.layout.height : div.clientHeight }));
  }

  /** Reset every time axis to autorange. */
  resetZoom() {
    for (const div of this.divs.values()) if (div.layout) window.Plotly.relayout(div, { "xaxis.autorange": true, "yaxis.autorange": true });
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
      const others = [...this.divs.entries()].filter(([k, d]) => d !== div && k !== "calibration" && k !== "surface").map(([, d]) => d);
      Promise.all(others.map((d) => window.Plotly.relayout(d, upd))).finally(() => { this.syncing = false; });
    });
  }
}

/**
 * The first design value of kind "surface" in a run ({x, y, z: [[...]]}, z[i][j] at y[i], x[j]):
 * {key, value, info}, or null.
 */
export function surfaceOf(detail, run) {
  const d = run && run.design;
  const info = (detail && detail.design_info) || {};
  if (!d) return null;
  for (const [key, entry] of Object.entries(info)) {
    const v = d[key];
    if (entry.kind === "surface" && v && Array.isArray(v.x) && Array.isArray(v.y) && Array.isArray(v.z)) return { key, value: v, info: entry };
  }
  return null;
}

/**
 * The calibration curve of a run (fig. 12.5: sensor voltage → level): design.calibration_curve
 * {x, y, x_fit, y_fit}, else built from design.samples and the fitted cubic's coefficients.
 */
export function calibrationOf(run) {
  const d = run && run.design;
  if (!d) return null;
  const c = d.calibration_curve;
  if (c && Array.isArray(c.x) && Array.isArray(c.y) && Array.isArray(c.x_fit) && Array.isArray(c.y_fit)) return c;
  const s = d.samples;
  const k = d.calibration_coefficients;
  if (!s || !Array.isArray(s.x) || !Array.isArray(s.y) || !Array.isArray(k) || !k.length) return null;
  const xs = s.x.filter((v) => typeof v === "number");
  if (!xs.length) return null;
  const lo = Math.min(...xs); const hi = Math.max(...xs);
  const xFit = []; const yFit = [];
  for (let i = 0; i <= 80; i++) {
    const x = lo + (hi - lo) * i / 80;
    xFit.push(x);
    yFit.push(k.reduce((acc, ci, p) => acc + ci * x ** p, 0)); // (12.2): y = c0 + c1 x + c2 x² + c3 x³
  }
  return { x: s.x, y: s.y, x_fit: xFit, y_fit: yFit };
}
