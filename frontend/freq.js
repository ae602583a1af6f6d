// Open-loop frequency response of a time-kind scenario: Bode plot (magnitude and phase on a
// shared log ω axis) and Nyquist plot, with the stability margins marked (lecture (3.18)):
// ω_P gain crossover with the phase margin φ_M, ω_Q phase crossover with the gain margin G_M.
// Current design solid, lecture design dashed.
import { t } from "./i18n.js";
import { h, fmt } from "./common.js";
import { plotConfig, drawPlot } from "./lab/plotkit.js";
import { renderRich } from "./lab/tex.js";

const PALETTE = ["#1f5fbf", "#8e44ad", "#138a9e", "#8c564b"];
const COLOR_P = "#2a9d3a";   // ω_P, φ_M
const COLOR_Q = "#e67e00";   // ω_Q, G_M
const CRIT = "#c0392b";      // −1, −180°, 0 dB
const FONT = "system-ui, 'Noto Sans CJK JP', 'Noto Sans JP', 'Hiragino Sans', 'Yu Gothic', sans-serif";
export const MARGIN_KEYS = ["w_gain_crossover", "phase_margin_deg", "w_phase_crossover", "gain_margin"];

/** The lecture's band: the colour at 25 % (in the stroke, not a group opacity). */
function bandColor(hex) {
  const m = /^#([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i.exec(hex);
  return m ? `rgba(${parseInt(m[1], 16)}, ${parseInt(m[2], 16)}, ${parseInt(m[3], 16)}, 0.25)` : hex;
}

const isNum = (x) => typeof x === "number" && Number.isFinite(x);

/** A value that means "infinite" on the wire: null (NaN/inf are sent as null), Infinity, "inf". */
function isInfinite(v) {
  return v === null || v === Infinity || v === -Infinity || (typeof v === "string" && /^[-+]?inf/i.test(v));
}

/** magnitude_db / phase_deg as [{key, y}]: a plain list (one open loop) or {name: list}. */
export function seriesOf(f, field) {
  const v = f ? f[field] : null;
  if (Array.isArray(v)) return v.length ? [{ key: "L", y: v }] : [];
  if (v && typeof v === "object") return Object.entries(v).filter(([, y]) => Array.isArray(y) && y.length).map(([key, y]) => ({ key, y }));
  return [];
}

/** Whether a frequency object carries an open loop this view can draw. */
export function hasOpenLoop(f) {
  return !!(f && Array.isArray(f.omega) && f.omega.length > 1 && seriesOf(f, "magnitude_db").length);
}

/** Margins of a run (or its reference): frequency.margins, else design.margins, else null. */
export function marginsOf(run) {
  if (!run) return null;
  const m = (run.frequency && run.frequency.margins) || (run.design && run.design.margins) || null;
  return m && typeof m === "object" ? m : null;
}

/** Linear interpolation of ys over log ω; null outside the data. */
function interpLog(omega, ys, w) {
  if (!isNum(w) || w <= 0 || !Array.isArray(ys) || !Array.isArray(omega)) return null;
  const n = Math.min(omega.length, ys.length);
  for (let i = 0; i + 1 < n; i++) {
    const a = omega[i]; const b = omega[i + 1];
    if (!(a > 0 && b > 0)) continue;
    if ((a <= w && w <= b) || (b <= w && w <= a)) {
      if (!isNum(ys[i]) || !isNum(ys[i + 1])) return null;
      const f = a === b ? 0 : (Math.log(w) - Math.log(a)) / (Math.log(b) - Math.log(a));
      return ys[i] + f * (ys[i + 1] - ys[i]);
    }
  }
  return null;
}

/** Margin value → text; key present with null = does not exist = ∞ (margins), "—" (ω). */
export function fmtMargin(key, m) {
  if (!m || !(key in m)) return "—";
  const v = m[key];
  if (key === "gain_margin") {
    if (isInfinite(v)) return "∞";
    if (!isNum(v)) return "—";
    return v > 0 ? `${fmt(v)} (${fmt(20 * Math.log10(v))} dB)` : fmt(v);
  }
  if (key === "phase_margin_deg") {
    if (isInfinite(v)) return "∞";
    return isNum(v) ? `${fmt(v)}°` : "—";
  }
  return isNum(v) ? `${fmt(v)} rad/s` : "—";
}

function marginLabel(key) {
  return t(`margin.${key}`);
}

function pmText(pm) { return `φ<sub>M</sub> = ${fmt(pm)}°`; }
function gmText(gm) { return `G<sub>M</sub> = ${fmt(gm)} (${fmt(20 * Math.log10(gm))} dB)`; }

export class FrequencyView {
  /** section: the (hidden) section element holding #plot-bode and #plot-nyquist. */
  constructor(section, detail) {
    this.section = section;
    this.detail = detail;
    this.bode = section.querySelector("[data-testid=plot-bode]");
    this.nyquist = section.querySelector("[data-testid=plot-nyquist]");
    this.shown = false;
  }

  /** Draw (or hide) the section for a run result; resolves when both plots are drawn. */
  async draw(result, seq) {
    const f = result.frequency;
    if (this.detail.kind === "frequency" || !hasOpenLoop(f)) {
      if (this.shown) {
        window.Plotly.purge(this.bode);
        window.Plotly.purge(this.nyquist);
        delete this.bode.__lab;
        delete this.nyquist.__lab;
      }
      this.shown = false;
      this.section.hidden = true;
      return;
    }
    const ref = result.reference && hasOpenLoop(result.reference.frequency) ? result.reference.frequency : null;
    const cur = { f, m: marginsOf(result) };
    const lec = ref ? { f: ref, m: marginsOf(result.reference) } : null;
    this.section.hidden = false;
    this.shown = true;
    this.bode.setAttribute("aria-label", `${t("freq.bode")}: ${this.summary(cur.m)}`);
    this.nyquist.setAttribute("aria-label", `${t("freq.nyquist")}: ${this.summary(cur.m)}`);
    const config = plotConfig();
    await Promise.all([
      drawPlot(this.bode, this.bodeTraces(cur, lec), this.bodeLayout(cur, lec), config),
      drawPlot(this.nyquist, this.nyquistTraces(cur, lec), this.nyquistLayout(cur, lec), config),
    ]);
    for (const el of [this.bode, this.nyquist, this.section]) el.setAttribute("data-seq", String(seq));
  }

  summary(m) {
    return MARGIN_KEYS.map((k) => `${marginLabel(k)} ${fmtMargin(k, m)}`).join(", ");
  }

  // ------------------------------------------------------------ Bode

  bodeTraces(cur, lec) {
    const out = [];
    const mags = seriesOf(cur.f, "magnitude_db");
    const multi = mags.length > 1;
    const refMag = lec ? new Map(seriesOf(lec.f, "magnitude_db").map((s) => [s.key, s.y])) : new Map();
    const refPh = lec ? new Map(seriesOf(lec.f, "phase_deg").map((s) => [s.key, s.y])) : new Map();
    const phases = new Map(seriesOf(cur.f, "phase_deg").map((s) => [s.key, s.y]));
    const lectureSuffix = t("plots.lectureSuffix");
    mags.forEach((s, i) => {
      const color = PALETTE[i % PALETTE.length];
      const name = multi ? s.key : t("freq.openLoop");
      const parts = [["magnitude", "y", s.y, refMag.get(s.key), "dB"]];
      if (phases.has(s.key)) parts.push(["phase", "y2", phases.get(s.key), refPh.get(s.key), "°"]);
      for (const [part, yaxis, y, refY, unit] of parts) {
        if (refY) {
          out.push({ type: "scatter", mode: "lines", x: lec.f.omega, y: refY, xaxis: "x", yaxis,
            name: name + lectureSuffix, legendgroup: `${s.key}-ref`, showlegend: false,
            line: { color: bandColor(color), width: 7 }, meta: { signal: s.key, part, role: "reference" },
            hovertemplate: `${name}${lectureSuffix}<br>ω=%{x:.3g} rad/s<br>%{y:.3g} ${unit}<extra></extra>` });
        }
        out.push({ type: "scatter", mode: "lines", x: cur.f.omega, y, xaxis: "x", yaxis,
          name, legendgroup: s.key, showlegend: false, line: { color, width: 2.2 },
          meta: { signal: s.key, part, role: "current" },
          hovertemplate: `${name}<br>ω=%{x:.3g} rad/s<br>%{y:.3g} ${unit}<extra></extra>` });
      }
    });
    return out;
  }

  /** Shapes and annotations of one design's margins on the Bode plot. */
  bodeMarks(run, lecture, other = null) {
    const shapes = [];
    const notes = [];
    const m = run.m || {};
    const mag = seriesOf(run.f, "magnitude_db")[0];
    const ph = seriesOf(run.f, "phase_deg").find((s) => s.key === (mag && mag.key)) || seriesOf(run.f, "phase_deg")[0];
    const omega = run.f.omega;
    const vline = (w, color) => ({ type: "line", xref: "x", yref: "paper", x0: w, x1: w, y0: 0, y1: 1, layer: "below",
      line: { color, width: lecture ? 1.2 : 1.6, dash: lecture ? "dot" : "dash" }, opacity: lecture ? 0.55 : 0.9 });
    const wP = m.w_gain_crossover; const wQ = m.w_phase_crossover;
    // the lecture's line is left out where it would sit on the current one
    const om = (other && other.m) || {};
    const hidden = (w, key) => lecture && isNum(om[key]) && Math.abs(om[key] - w) <= 1e-3 * w;
    if (isNum(wP) && wP > 0) {
      if (!hidden(wP, "w_gain_crossover")) shapes.push(vline(wP, COLOR_P));
      if (!lecture) {
        notes.push({ x: Math.log10(wP), y: 1, xref: "x", yref: "paper", yanchor: "bottom", text: "ω<sub>P</sub>",
          showarrow: false, font: { color: COLOR_P, size: 12 } });
        const p = ph ? interpLog(omega, ph.y, wP) : null;
        const pm = m.phase_margin_deg;
        if (isNum(p) && isNum(pm)) {
          const crit = p - pm; // −180° (mod 360°) on the branch of the data
          shapes.push({ type: "line", xref: "x", yref: "y2", x0: wP, x1: wP, y0: crit, y1: p, line: { color: COLOR_P, width: 3 } });
          notes.push({ x: Math.log10(wP), y: p, xref: "x", yref: "y2", ax: Math.log10(wP), ay: crit, axref: "x", ayref: "y2",
            showarrow: true, arrowhead: 2, arrowsize: 1.1, arrowwidth: 2, arrowcolor: COLOR_P, text: "" });
          notes.push({ x: Math.log10(wP), y: (p + crit) / 2, xref: "x", yref: "y2", xanchor: "right", xshift: -6,
            text: pmText(pm), showarrow: false, font: { color: COLOR_P, size: 13 }, bgcolor: "rgba(255,255,255,0.85)" });
        }
      }
    }
    if (isNum(wQ) && wQ > 0) {
      if (!hidden(wQ, "w_phase_crossover")) shapes.push(vline(wQ, COLOR_Q));
      if (!lecture) {
        notes.push({ x: Math.log10(wQ), y: 1, xref: "x", yref: "paper", yanchor: "bottom", text: "ω<sub>Q</sub>",
          showarrow: false, font: { color: COLOR_Q, size: 12 } });
        const g = mag ? interpLog(omega, mag.y, wQ) : null;
        const gm = m.gain_margin;
        if (isNum(g) && isNum(gm) && gm > 0) {
          const top = g + 20 * Math.log10(gm); // 0 dB
          shapes.push({ type: "line", xref: "x", yref: "y", x0: wQ, x1: wQ, y0: g, y1: top, line: { color: COLOR_Q, width: 3 } });
          notes.push({ x: Math.log10(wQ), y: g, xref: "x", yref: "y", ax: Math.log10(wQ), ay: top, axref: "x", ayref: "y",
            showarrow: true, arrowhead: 2, arrowsize: 1.1, arrowwidth: 2, arrowcolor: COLOR_Q, text: "" });
          notes.push({ x: Math.log10(wQ), y: (g + top) / 2, xref: "x", yref: "y", xanchor: "left", xshift: 6,
            text: gmText(gm), showarrow: false, font: { color: COLOR_Q, size: 13 }, bgcolor: "rgba(255,255,255,0.85)" });
        }
      }
    }
    return { shapes, notes, crit: this.critLine(run, ph) };
  }

  /** The −180° line on the branch of the phase data (−180° − 360°k nearest the curve at ω_P). */
  critLine(run, ph) {
    const m = run.m || {};
    if (ph && isNum(m.w_gain_crossover) && isNum(m.phase_margin_deg)) {
      const p = interpLog(run.f.omega, ph.y, m.w_gain_crossover);
      if (isNum(p)) return -180 + 360 * Math.round((p - m.phase_margin_deg + 180) / 360);
    }
    return -180;
  }

  bodeLayout(cur, lec) {
    const marks = this.bodeMarks(cur, false);
    const lecMarks = lec ? this.bodeMarks(lec, true, cur) : { shapes: [], notes: [] };
    const hasPhase = seriesOf(cur.f, "phase_deg").length > 0;
    const phases = [...seriesOf(cur.f, "phase_deg"), ...(lec ? seriesOf(lec.f, "phase_deg") : [])]
      .flatMap((s) => s.y).filter(isNum);
    const span = phases.length ? Math.max(...phases) - Math.min(...phases) : 0;
    const dtick = span <= 200 ? 30 : span <= 300 ? 45 : span <= 900 ? 90 : undefined;
    const guide = (yref, y) => ({ type: "line", xref: "paper", x0: 0, x1: 1, yref, y0: y, y1: y, layer: "below",
      line: { color: CRIT, width: 1, dash: "dot" }, opacity: 0.7 });
    const shapes = [guide("y", 0), ...lecMarks.shapes, ...marks.shapes];
    if (hasPhase) shapes.unshift(guide("y2", marks.crit));
    const axisFont = { size: 13 };
    return {
      height: 430,
      margin: { l: 70, r: 16, t: 26, b: 46 },
      font: { family: FONT, size: 13 },
      showlegend: false,
      xaxis: { type: "log", anchor: hasPhase ? "y2" : "y", title: { text: t("plots.omega") }, ticklabeloverflow: "allow",
        exponentformat: "power", gridcolor: "#e6e6e6", automargin: false },
      yaxis: { domain: hasPhase ? [0.55, 1] : [0, 1], title: { text: t("plots.magnitude"), font: axisFont },
        gridcolor: "#e6e6e6", zeroline: false },
      yaxis2: hasPhase ? { domain: [0, 0.45], title: { text: t("plots.phase"), font: axisFont }, gridcolor: "#e6e6e6",
        zeroline: false, dtick, tick0: dtick ? -180 : undefined } : undefined,
      shapes,
      annotations: [...lecMarks.notes, ...marks.notes],
      hovermode: "closest",
      uirevision: `${this.detail.id}-bode`,
      plot_bgcolor: "#ffffff",
      paper_bgcolor: "#ffffff",
    };
  }

  // ------------------------------------------------------------ Nyquist

  nyquistPoint(run, w) {
    if (!Array.isArray(run.f.re) || !Array.isArray(run.f.im)) return null;
    const re = interpLog(run.f.omega, run.f.re, w);
    const im = interpLog(run.f.omega, run.f.im, w);
    return isNum(re) && isNum(im) ? [re, im] : null;
  }

  nyquistTraces(cur, lec) {
    const out = [];
    const n = 181;
    const cx = []; const cy = [];
    for (let i = 0; i < n; i++) { const a = (2 * Math.PI * i) / (n - 1); cx.push(Math.cos(a)); cy.push(Math.sin(a)); }
    out.push({ type: "scatter", mode: "lines", x: cx, y: cy, hoverinfo: "skip", name: t("freq.unitCircle"),
      line: { color: "#9aa6b8", width: 1, dash: "dot" }, meta: { role: "unit-circle" } });
    const lectureSuffix = t("plots.lectureSuffix");
    const name = t("freq.openLoop");
    const locus = (run, role) => ({
      type: "scatter", mode: "lines", x: run.f.re, y: run.f.im, customdata: run.f.omega,
      name: role === "reference" ? name + lectureSuffix : name,
      line: { color: role === "reference" ? bandColor(PALETTE[0]) : PALETTE[0], width: role === "reference" ? 7 : 2.2 },
      meta: { signal: "L", part: "nyquist", role },
      hovertemplate: `${role === "reference" ? name + lectureSuffix : name}<br>ω=%{customdata:.3g} rad/s<br>Re=%{x:.3g}, Im=%{y:.3g}<extra></extra>`,
    });
    if (lec && Array.isArray(lec.f.re) && Array.isArray(lec.f.im)) out.push(locus(lec, "reference"));
    if (Array.isArray(cur.f.re) && Array.isArray(cur.f.im)) out.push(locus(cur, "current"));
    out.push({ type: "scatter", mode: "markers+text", x: [-1], y: [0], text: ["−1"], textposition: "bottom left",
      textfont: { color: CRIT, size: 13 }, marker: { symbol: "x-thin", size: 13, line: { color: CRIT, width: 3 } },
      name: t("freq.critical"), meta: { role: "critical" }, hovertemplate: `${t("freq.critical")} (−1, 0)<extra></extra>` });
    const marks = (run, role) => {
      const m = run.m || {};
      for (const [key, color, label] of [["w_gain_crossover", COLOR_P, "ω<sub>P</sub>"], ["w_phase_crossover", COLOR_Q, "ω<sub>Q</sub>"]]) {
        const p = isNum(m[key]) ? this.nyquistPoint(run, m[key]) : null;
        if (!p) continue;
        const ref = role === "reference";
        out.push({ type: "scatter", mode: ref ? "markers" : "markers+text", x: [p[0]], y: [p[1]], text: [label],
          textposition: "top left", textfont: { color, size: 13 },
          marker: ref ? { size: 9, color: "rgba(0,0,0,0)", line: { color, width: 1.5 } } : { size: 10, color, line: { color: "#fff", width: 1 } },
          opacity: ref ? 0.7 : 1, name: label, meta: { role: `${role}-${key}` },
          hovertemplate: `${label}${ref ? lectureSuffix : ""} = ${fmt(m[key])} rad/s<br>(%{x:.3g}, %{y:.3g})<extra></extra>` });
      }
    };
    if (lec) marks(lec, "reference");
    marks(cur, "current");
    return out;
  }

  /** A view around −1: the unit circle and the loci where |L| ≤ 2.5, padded. */
  nyquistRange(cur, lec) {
    let x0 = -1.3; let x1 = 1.1; let y0 = -1.3; let y1 = 1.1;
    for (const run of [cur, lec]) {
      if (!run || !Array.isArray(run.f.re)) continue;
      const { re, im } = run.f;
      for (let i = 0; i < re.length; i++) {
        if (!isNum(re[i]) || !isNum(im[i]) || Math.hypot(re[i], im[i]) > 2.5) continue;
        x0 = Math.min(x0, re[i]); x1 = Math.max(x1, re[i]); y0 = Math.min(y0, im[i]); y1 = Math.max(y1, im[i]);
      }
    }
    const px = 0.08 * (x1 - x0); const py = 0.08 * (y1 - y0);
    return [[x0 - px, x1 + px], [y0 - py, y1 + py]];
  }

  nyquistLayout(cur, lec) {
    const [xr, yr] = this.nyquistRange(cur, lec);
    return {
      height: 430,
      margin: { l: 58, r: 12, t: 26, b: 46 },
      font: { family: FONT, size: 13 },
      showlegend: false,
      xaxis: { title: { text: t("freq.re") }, type: "linear", ticklabeloverflow: "allow", range: xr, zeroline: true, zerolinecolor: "#bbb",
        gridcolor: "#e6e6e6", constrain: "domain" },
      yaxis: { title: { text: t("freq.im"), font: { size: 13 } }, range: yr, scaleanchor: "x", scaleratio: 1,
        zeroline: true, zerolinecolor: "#bbb", gridcolor: "#e6e6e6", constrain: "domain" },
      hovermode: "closest",
      uirevision: `${this.detail.id}-nyquist`,
      plot_bgcolor: "#ffffff",
      paper_bgcolor: "#ffffff",
    };
  }
}

/** The margins table (current vs lecture); hidden when no margins are known. */
export function renderMarginsTable(panel, table, result) {
  const cur = marginsOf(result);
  const ref = marginsOf(result.reference);
  if (!cur && !ref) { panel.hidden = true; table.replaceChildren(); return false; }
  panel.hidden = false;
  const thead = h("thead", {}, h("tr", {},
    h("th", { scope: "col" }, t("metrics.name")),
    h("th", { scope: "col", class: "num" }, t("metrics.current")),
    h("th", { scope: "col", class: "num" }, t("metrics.lecture"))));
  const tbody = h("tbody");
  for (const k of MARGIN_KEYS) {
    const a = cur ? cur[k] : undefined; const b = ref ? ref[k] : undefined;
    const changed = isNum(a) && isNum(b) ? Math.abs(a - b) > 1e-3 * Math.max(Math.abs(a), Math.abs(b), 1e-12) : a !== b;
    const bad = (v) => (k === "gain_margin" && isNum(v) && v <= 1) || (k === "phase_margin_deg" && isNum(v) && v <= 0);
    tbody.append(h("tr", { "data-margin": k, class: changed ? "differs" : "" },
      renderRich(h("th", { scope: "row" }), t(`margin.${k}`)), // the symbols typeset, as in the design table
      h("td", { class: `num${bad(a) ? " margin-bad" : ""}`, "data-testid": `margin-${k}-current` }, fmtMargin(k, cur)),
      h("td", { class: `num${bad(b) ? " margin-bad" : ""}`, "data-testid": `margin-${k}-lecture` }, fmtMargin(k, ref))));
  }
  table.replaceChildren(thead, tbody);
  return true;
}
