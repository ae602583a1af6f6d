// Names, units and notes of a scenario's metrics, design values, panels, choices and presets:
// the server's labels when it sends them (metric_info, design_info, panel_info, choice_labels,
// metric_notes_i18n), else the page's own dictionary (i18n/scenario.js), else a symbol
// typeset from the key. Every function answers in the current language.
import { t, tr, has, getLang } from "../i18n.js";

const GREEK = { alpha: "\\alpha", beta: "\\beta", gamma: "\\gamma", delta: "\\delta", zeta: "\\zeta",
  theta: "\\theta", lambda: "\\lambda", mu: "\\mu", rho: "\\rho", sigma: "\\sigma", tau: "\\tau",
  phi: "\\varphi", omega: "\\omega", eta: "\\eta", kappa: "\\kappa", psi: "\\psi" };

/** A label: {text} (rich plain notation, typeset by lab/tex.js) and/or {tex} (exact TeX). */
function label(text, tex = null) {
  return { text, tex };
}

// ---------------------------------------------------------------- metrics

/** Name of a metric (string, plain notation allowed). */
export function metricLabel(detail, key) {
  const info = detail && detail.metric_info && detail.metric_info[key];
  if (info && info.label) return tr(info.label);
  if (has(`metric.${key}`)) return t(`metric.${key}`);
  const cond = /^condition_(\d+)_(\d+)$/.exec(key);
  if (cond) return t("metric.condition", { eq: `(${cond[1]}.${cond[2]})` });
  return key;
}

function signalUnit(detail, name) {
  const s = ((detail && detail.signal_info) || []).find((x) => x.name === name);
  return s ? s.unit : "";
}

/** Unit of a metric ("" for none). */
export function metricUnit(detail, key) {
  const info = detail && detail.metric_info && detail.metric_info[key];
  if (info && typeof info.unit === "string") return shownUnit(info.unit);
  const y = signalUnit(detail, detail && detail.output_signal);
  const u = signalUnit(detail, detail && detail.input_signal);
  switch (key) {
    case "overshoot_pct": case "undershoot_pct": case "saturated_fraction": return "%";
    case "rise_time": case "settling_time": case "recovery_time": return "s";
    case "steady_state_error": case "max_abs_error": case "disturbance_peak":
    case "disturbance_peak_signed": case "final_error": return y;
    case "iae": return y ? `${y}·s` : "";
    case "ise": return y ? `${y}²·s` : "";
    case "max_abs_u": return u;
    case "phase_margin_deg": return "°";
    default: return key.endsWith("_deg") ? "°" : key.startsWith("w_") ? "rad/s" : "";
  }
}

/** How a metric's value is shown: {scale, unit} (a fraction as %), from metric_info's display. */
export function metricDisplay(detail, key) {
  const info = detail && detail.metric_info && detail.metric_info[key];
  if (info && info.display && typeof info.display.scale === "number") return { scale: info.display.scale, unit: shownUnit(info.display.unit || "") };
  if (key === "saturated_fraction" && !(info && info.unit)) return { scale: 100, unit: "%" };
  return { scale: 1, unit: metricUnit(detail, key) };
}

/** A unit as shown: deg → °. */
export function shownUnit(u) {
  if (!u) return "";
  return u === "deg" ? "°" : u;
}

/** The note of a metric in the current language (metric_notes_i18n, else a known English note). */
export function metricNote(result, key) {
  const i18n = result && result.metric_notes_i18n && result.metric_notes_i18n[key];
  if (i18n) return tr(i18n);
  const raw = result && result.metric_notes && result.metric_notes[key];
  return raw ? translateNote(raw) : "";
}

const NOTE_PATTERNS = [
  [/^reference is not piecewise constant$/, "note.notStepwise"],
  [/^last step at t=([\d.e+-]+) s cut short by the end of the run, not measured$/, "note.lastStepCut"],
  [/^a closed-loop pole of the sampled loop lies outside \|z\| < 1$/, "note.sampledUnstable"],
  [/^simulation diverged at t=([\d.e+-]+) s$/, "note.diverged"],
  [/^step at t=([\d.e+-]+) s: did not reach 90 % of the step within the segment$/, "note.notRisen"],
  [/^step at t=([\d.e+-]+) s: did not settle within ±2 % before the next step$/, "note.notSettled"],
];

/** An English server note in the current language (when its pattern is known). */
export function translateNote(text) {
  if (getLang() === "en") return text;
  for (const [re, key] of NOTE_PATTERNS) {
    const m = re.exec(text);
    if (m) return t(key, { t: m[1] });
  }
  return text;
}

// ---------------------------------------------------------------- design values

/** TeX of a design key that is a lecture symbol: F_1, T11, omega_P, A_tilde, T_y_v0_0. */
export function keyTex(key) {
  let m = /^([A-Za-z])_tilde$/.exec(key);
  if (m) return `\\tilde{${m[1]}}`;
  m = /^T_y_([a-z])(\d)_0$/.exec(key);
  if (m) return `T_{y,${m[1]}_${m[2]}}(0)`;
  m = /^([A-Za-z]|[a-z]+)_([A-Za-z0-9]+)(_deg)?$/.exec(key);
  if (m && (m[1].length === 1 || m[1] in GREEK)) {
    const base = m[1] in GREEK ? GREEK[m[1]] : m[1];
    const sub = m[2].length === 1 ? m[2] : /^\d+$/.test(m[2]) || /^[A-Z]$/.test(m[2]) ? `{${m[2]}}` : `{\\mathrm{${m[2]}}}`;
    return `${base}_${sub}`;
  }
  m = /^([A-Za-z])(\d+)$/.exec(key);
  if (m) return m[2].length === 1 ? `${m[1]}_${m[2]}` : `${m[1]}_{${m[2]}}`;
  if (/^[A-Za-z]$/.test(key)) return key;
  if (key in GREEK) return GREEK[key];
  return null;
}

/** Label of a design value: {text, tex} (tex: the symbol), or null when only the key is known. */
export function designLabel(detail, key) {
  const info = detail && detail.design_info && detail.design_info[key];
  if (info && (info.label || info.tex)) return label(info.label ? tr(info.label) : "", info.tex || null);
  const tex = keyTex(key);
  if (has(`design.${key}`)) return label(t(`design.${key}`));
  if (tex) return label("", tex);
  return null;
}

export function designUnit(detail, key) {
  const info = detail && detail.design_info && detail.design_info[key];
  if (info && typeof info.unit === "string") return shownUnit(info.unit);
  return key.endsWith("_deg") ? "°" : "";
}

/** Whether a design value is shown in the table. */
export function designHidden(detail, key, value) {
  const info = detail && detail.design_info && detail.design_info[key];
  if (info) return !!info.hidden || info.kind === "curve" || info.kind === "surface"; // drawn, not tabled
  if (key.endsWith("_i18n")) return true; // shown through the English key's row
  if (key === "samples" || key === "calibration_curve") return true;
  // a raw record (an object of long arrays) is not a design value to read
  if (value && typeof value === "object" && !Array.isArray(value)) {
    return Object.values(value).some((v) => Array.isArray(v) && v.length > 12);
  }
  return Array.isArray(value) && value.length > 12 && value.every((x) => typeof x === "number");
}

// ---------------------------------------------------------------- panels, choices, presets

/** Name of a plot panel. */
export function panelLabel(detail, key) {
  const info = detail && detail.panel_info && detail.panel_info[key];
  if (info && info.label) return tr(info.label);
  if (has(`panel.${key}`)) return t(`panel.${key}`);
  return key;
}

/** Unit of a panel: panel_info's, else the units of its signals. */
export function panelUnit(detail, key, signals, unitOf) {
  const info = detail && detail.panel_info && detail.panel_info[key];
  if (info && typeof info.unit === "string") return info.unit;
  return [...new Set(signals.map(unitOf).filter(Boolean))].join(", ");
}

/** Label of a choice value of a parameter spec. */
export function choiceText(spec, value) {
  const v = String(value);
  const labels = spec && spec.choice_labels;
  if (labels && labels[v]) return tr(labels[v]);
  if (has(`choice.${spec.name}.${v}`)) return t(`choice.${spec.name}.${v}`);
  if (has(`choice.${v}`)) return t(`choice.${v}`);
  return v;
}

/** Name of a preset. */
export function presetLabel(detail, name) {
  const labels = detail && detail.preset_labels;
  if (labels && labels[name]) return tr(labels[name]);
  const key = `preset.${name}`;
  return has(key) ? t(key) : name;
}

/** The note of a preset (why it differs from the lecture), "" for none. */
export function presetNote(detail, name) {
  const notes = detail && detail.preset_notes;
  if (notes && notes[name]) return tr(notes[name]);
  return "";
}

/** The fact ids a preset's note explains (the lecture claims that fail under it). */
export function presetNoteFacts(detail, name) {
  const note = detail && detail.preset_notes && detail.preset_notes[name];
  return note && Array.isArray(note.facts) ? note.facts : [];
}

/** Whether a design value describes the simulated response (meaningless when unstable). */
export function designSimulated(detail, key) {
  const info = detail && detail.design_info && detail.design_info[key];
  return !!(info && info.simulated);
}

/** Label of a curve of a frequency-kind run (frequency_info), else the key. */
export function curveLabel(detail, key) {
  const info = detail && detail.frequency_info && detail.frequency_info[key];
  return info && info.label ? tr(info.label) : key;
}

/** The method of a scenario in words (method_label), "" when unknown. */
export function methodLabel(detail) {
  return detail && detail.method_label ? tr(detail.method_label) : "";
}

// ---------------------------------------------------------------- sources

const SOURCE_JA = [
  [/\b[fF]igs?\. /g, "図 "],
  [/\bsecs?\. (\d+(?:\.\d+)*)/g, "$1 節"],
  [/\btables? (\d+)/g, "表 $1"],
  [/\bch\. (\d+)\.(\d+)/g, "$1.$2 節"],
  [/\bch\. (\d+)/g, "第 $1 章"],
  [/\bex\. (\d+)/g, "演習 $1"],
  [/\bexercise (\d+)/g, "演習 $1"],
  [/\bsection (\d+)/g, "$1 節"],
  [/\bA\.(\d+)/g, "付録 A.$1"],
  [/ footnote (\d+)/g, " 脚注 $1"],
  [/ note (\d+)/g, " 注 $1"],
  [/^assumed: /, "仮定: "],
  [/^assumed$/, "仮定"],
  [/ not in the text/, " は本文にない"],
  [/compensated by /g, "補正 "],
  [/max error ≈ /g, "最大誤差 ≈ "],
  [/ step ≈ /g, " の刻み ≈ "],
  [/ of level/g, " (水位)"],
  [/k may have changed/g, "k が変わっている可能性"],
  [/\(carbon film\)/g, "(炭素皮膜抵抗)"],
  [/\(electrolytic\)/g, "(電解コンデンサ)"],
  [/ bit /g, " ビット "],
];

/** A source such as "(5.12), fig. 5.6" or "ch. 6 note 2" in the page's language. */
export function sourceText(src) {
  if (!src || getLang() !== "ja") return src || "";
  let s = String(src);
  for (const [re, rep] of SOURCE_JA) s = s.replace(re, rep);
  return s;
}
