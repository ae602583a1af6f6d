// The plotly layer every plot of the lab pages shares: one configuration (no plotly toolbar,
// nothing that talks to the network, the page's language), an in-place update that skips a
// plot whose figure did not change, and the export of several plots as one PNG/SVG figure.
import { getLang } from "../i18n.js";
import { plotlyText } from "./tex.js";

export const FONT = "system-ui, 'Noto Sans CJK JP', 'Noto Sans JP', 'Hiragino Sans', 'Yu Gothic', sans-serif";
export const PALETTE = ["#1f5fbf", "#d62728", "#2a9d3a", "#e67e00", "#8e44ad", "#8c564b", "#d6459b", "#138a9e", "#7f7f00"];

/** Whether the page runs on a touch screen (plots then leave dragging to the page scroll). */
export function isTouch() {
  return typeof window !== "undefined" && !!window.matchMedia && window.matchMedia("(pointer: coarse)").matches;
}

/** Whether the viewport is a phone's (the layout's breakpoint). */
export function isNarrow() {
  return typeof window !== "undefined" && !!window.matchMedia && window.matchMedia("(max-width: 760px)").matches;
}

// plotly's own strings the plots can show (no toolbar is shown; this covers what remains,
// e.g. the double-click hint and a toolbar a page may turn on)
const JA = {
  moduleType: "locale",
  name: "ja",
  dictionary: {
    Autoscale: "自動スケール", "Box Select": "矩形選択", "Click to enter Colorscale title": "カラースケールのタイトルを入力",
    "Compare data on hover": "ホバーでデータを比較", "Double-click on legend to isolate one trace": "凡例をダブルクリックで 1 本だけ表示",
    "Double-click to zoom back out": "ダブルクリックで元の範囲に戻す", "Download plot as a PNG": "PNG で保存", "Download plot": "図を保存",
    "Lasso Select": "投げ縄選択", "Pan": "移動", "Produced with Plotly.js": "Plotly.js で作成", "Reset axes": "軸を元に戻す",
    "Show closest data on hover": "ホバーで最も近いデータを表示", "Snapshot succeeded": "保存しました",
    "Sorry, there was a problem downloading your snapshot!": "保存できませんでした", "Taking snapshot - this may take a few seconds": "保存しています…",
    "Toggle Spike Lines": "スパイク線の切り替え", "Toggle show closest data on hover": "ホバー表示の切り替え", Zoom: "ズーム",
    "Zoom in": "拡大", "Zoom out": "縮小", "Reset view": "表示を元に戻す", "Edit in Chart Studio": "編集",
    "Share chart...": "共有", "Share chart": "共有",
  },
  format: { decimal: ".", thousands: ",", days: ["日", "月", "火", "水", "木", "金", "土"],
    shortDays: ["日", "月", "火", "水", "木", "金", "土"],
    months: ["1月", "2月", "3月", "4月", "5月", "6月", "7月", "8月", "9月", "10月", "11月", "12月"],
    shortMonths: ["1月", "2月", "3月", "4月", "5月", "6月", "7月", "8月", "9月", "10月", "11月", "12月"],
    date: "%Y/%m/%d" },
};

let localeRegistered = false;

function registerLocale() {
  if (localeRegistered || !window.Plotly || typeof window.Plotly.register !== "function") return;
  try { window.Plotly.register(JA); } catch (_) { /* an old plotly: English tooltips */ }
  localeRegistered = true;
}

/** The configuration of every plot: no toolbar, no cloud, no link, no tips; the page's language. */
export function plotConfig(extra = {}) {
  registerLocale();
  return {
    responsive: true,
    displayModeBar: false,
    displaylogo: false,
    showSendToCloud: false,
    plotlyServerURL: "",
    showTips: false,
    scrollZoom: false,
    doubleClick: "reset",
    modeBarButtonsToRemove: ["sendChartToCloud", "toImage", "lasso2d", "select2d", "autoScale2d"],
    locale: getLang() === "ja" ? "ja" : "en",
    ...extra,
  };
}

/** A layout's interaction settings for this device: touch → no drag zoom (the page scrolls). */
export function interaction(layout) {
  if (!isTouch()) return layout;
  const fix = (ax) => (ax ? { ...ax, fixedrange: true } : ax);
  const out = { ...layout, dragmode: false };
  for (const k of Object.keys(layout)) if (/^[xy]axis\d*$/.test(k)) out[k] = fix(layout[k]);
  return out;
}

// ---------------------------------------------------------------- in-place update

function sameArray(a, b) {
  if (a === b) return true;
  if (!a || !b || a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
  return true;
}

const DATA_KEYS = ["x", "y", "customdata", "text"];

function sameTraces(prev, next) {
  if (!prev || prev.length !== next.length) return false;
  for (let i = 0; i < next.length; i++) {
    const a = prev[i]; const b = next[i];
    for (const k of DATA_KEYS) if (!sameArray(a[k], b[k])) return false;
    if (a.__style !== b.__style) return false;
  }
  return true;
}

function styleKey(tr) {
  const { x, y, customdata, text, ...rest } = tr;
  return JSON.stringify(rest);
}

/**
 * Draw traces/layout into div in place (Plotly.react); resolves to true when drawn, false when
 * the figure equals the one already drawn (nothing is touched then).
 */
export async function drawPlot(div, traces, layout, config) {
  const keyed = traces.map((tr) => ({ ...tr, __style: styleKey(tr) }));
  const layoutKey = JSON.stringify(layout);
  const configKey = JSON.stringify(config);
  const last = div.__lab;
  if (last && !last.stale && last.layoutKey === layoutKey && last.configKey === configKey && sameTraces(last.traces, keyed)) return false;
  div.__lab = { traces: keyed, layoutKey, configKey };
  const clean = keyed.map(({ __style, ...tr }) => tr);
  await window.Plotly.react(div, clean, interaction(layout), config);
  return true;
}

/** Forget what was drawn (the next drawPlot redraws). */
export function forget(div) {
  if (div) delete div.__lab;
}

/** Whether a plot was last updated by moveTraces and waits for its full redraw. */
export function isStale(div) {
  return !!(div && div.__lab && div.__lab.stale);
}

const r2 = (v) => Math.round(v * 100) / 100;

/**
 * The SVG path of a line in pixels, at most four points per pixel column (its first, lowest,
 * highest and last sample: what the column shows), gaps at null.
 */
export function linePath(xs, ys, xa, ya) {
  const parts = [];
  let pen = false;
  const n = Math.min(xs.length, ys.length);
  let col = NaN; let first = null; let lo = null; let hi = null; let last = null;
  const flush = () => {
    if (first === null) return;
    const pts = [first];
    const mid = lo[0] <= hi[0] ? [lo, hi] : [hi, lo];
    for (const p of mid) if (p !== first && p !== last) pts.push(p);
    if (last !== first) pts.push(last);
    for (const p of pts) { parts.push(`${pen ? "L" : "M"}${r2(p[1])},${r2(p[2])}`); pen = true; }
    first = lo = hi = last = null;
  };
  for (let i = 0; i < n; i++) {
    const x = xs[i]; const y = ys[i];
    if (x === null || y === null || x === undefined || y === undefined || !Number.isFinite(x) || !Number.isFinite(y)) {
      flush(); pen = false; col = NaN; continue;
    }
    const px = xa.c2p(x); const py = ya.c2p(y);
    const c = Math.floor(px);
    const p = [i, px, py];
    if (c !== col) { flush(); col = c; first = lo = hi = last = p; continue; }
    if (py < lo[2]) lo = p;
    if (py > hi[2]) hi = p;
    last = p;
  }
  flush();
  return parts.join("");
}

function within(arr, lo, hi) {
  for (const v of arr) if (v !== null && v !== undefined && (v < lo || v > hi)) return false;
  return true;
}

/**
 * The fast path of a continuous drag: when only the data of some traces changed, they stay
 * inside the drawn axis ranges and every trace keeps its style, move those traces' SVG
 * paths (and markers) to the new data in place, with the axes, legend and the other traces
 * untouched. Returns false (and changes nothing) when that is not the case: the caller
 * then redraws with drawPlot. A plot moved this way is marked stale; drawPlot redraws it
 * fully at the next call (when the drag pauses), which also brings hover up to date.
 */
export function moveTraces(div, traces, layout, config) {
  const last = div.__lab;
  const fl = div._fullLayout;
  if (!last || !fl || !fl.xaxis || !fl.yaxis || typeof fl.xaxis.c2p !== "function") return false;
  if (last.layoutKey !== JSON.stringify(layout) || last.configKey !== JSON.stringify(config)) return false;
  if (last.traces.length !== traces.length) return false;
  const keyed = traces.map((tr) => ({ ...tr, __style: styleKey(tr) }));
  const xa = fl.xaxis; const ya = fl.yaxis;
  const [x0, x1] = [Math.min(...xa.range), Math.max(...xa.range)];
  const [y0, y1] = [Math.min(...ya.range), Math.max(...ya.range)];
  const nodes = div.querySelectorAll(".scatterlayer .trace");
  const shown = keyed.map((tr, i) => [tr, i]).filter(([tr]) => tr.visible === undefined || tr.visible === true);
  if (nodes.length !== shown.length) return false;
  const jobs = [];
  for (let k = 0; k < shown.length; k++) {
    const [tr, i] = shown[k];
    const old = last.traces[i];
    if (old.__style !== tr.__style) return false;
    if (sameArray(old.x, tr.x) && sameArray(old.y, tr.y)) continue;
    if (tr.type !== "scatter" || !Array.isArray(tr.x) || !Array.isArray(tr.y)) return false;
    if (!within(tr.y, y0, y1) || !within(tr.x, x0, x1)) return false;
    const mode = tr.mode || "lines";
    const node = nodes[k];
    const lines = mode.includes("lines") ? node.querySelectorAll("path.js-line") : [];
    if (mode.includes("lines") && lines.length !== 1) return false;
    const points = mode.includes("markers") ? node.querySelectorAll("path.point") : [];
    if (mode.includes("markers") && (points.length !== tr.x.length || (tr.marker && tr.marker.maxdisplayed))) return false;
    jobs.push({ tr, i, line: lines[0], points });
  }
  for (const { tr, i, line, points } of jobs) {
    if (line) line.setAttribute("d", linePath(tr.x, tr.y, xa, ya));
    points.forEach((p, j) => {
      const x = tr.x[j]; const y = tr.y[j];
      if (x !== null && y !== null) p.setAttribute("transform", `translate(${xa.c2p(x).toFixed(2)},${ya.c2p(y).toFixed(2)})`);
    });
    if (div.data && div.data[i]) { div.data[i].x = tr.x; div.data[i].y = tr.y; }
  }
  div.__lab = { ...last, traces: keyed, stale: last.stale || jobs.length > 0 };
  return true;
}

// ---------------------------------------------------------------- export

function svgText(dataUrl) {
  const i = dataUrl.indexOf(",");
  const head = dataUrl.slice(0, i);
  const body = dataUrl.slice(i + 1);
  return head.includes(";base64") ? atob(body) : decodeURIComponent(body);
}

const XML_ESC = { "<": "&lt;", ">": "&gt;", "&": "&amp;", '"': "&quot;" };
const esc = (s) => String(s).replace(/[<>&"]/g, (c) => XML_ESC[c]);

/**
 * SVG text content of a text in the lecture's plain notation (XML-escaped): the formulas'
 * subscripts and superscripts as tspans (v_0 → v₀ set lower and smaller), Greek names as
 * letters, as the plots' own axis titles show them.
 */
export function svgRich(text) {
  return plotlyText(String(text)).replace(/"/g, "&quot;")
    .replace(/<sub>(.*?)<\/sub>/g, '<tspan baseline-shift="sub" font-size="75%">$1</tspan>')
    .replace(/<sup>(.*?)<\/sup>/g, '<tspan baseline-shift="super" font-size="75%">$1</tspan>');
}

/** Wrap text into lines of at most `max` characters (CJK counts double). */
function wrap(text, max) {
  const out = [];
  let line = "";
  let width = 0;
  for (const word of String(text).split(/(\s+)/)) {
    const w = [...word].reduce((n, c) => n + (c.charCodeAt(0) > 0x2e80 ? 2 : 1), 0);
    if (width + w > max && line.trim()) { out.push(line.trim()); line = ""; width = 0; }
    line += word; width += w;
  }
  if (line.trim()) out.push(line.trim());
  return out;
}

/**
 * One SVG document of several plots, under a header: title (with the figure number),
 * parameter lines (strings, or {text, plain: true} for text that is no notation) and a key
 * (texts in plain notation, their symbols set as in the plots) ([{label, color, width, dash, opacity}]).
 * plots: [{div, height}] in order. Resolves to {svg, width, height}.
 */
export async function figureSvg({ plots, title, lines = [], key = [], width = 1000 }) {
  const pad = 16;
  const parts = [];
  let y = pad + 20;
  parts.push(`<text x="${pad}" y="${y}" font-size="20" font-weight="700">${svgRich(title)}</text>`);
  y += 8;
  for (const line of lines) {
    // a line is plain notation, or {text, plain: true} taken as it is (a URL)
    const plain = typeof line === "object" && line !== null && line.plain;
    const text = typeof line === "object" && line !== null ? line.text : line;
    for (const l of wrap(text, Math.floor((width - 2 * pad) / 7.2))) {
      y += 19;
      parts.push(`<text x="${pad}" y="${y}" font-size="13" fill="#333">${plain ? esc(l) : svgRich(l)}</text>`);
    }
  }
  if (key.length) {
    y += 12;
    let x = pad;
    const row = [];
    for (const k of key) {
      const w = 44 + [...k.label].reduce((n, c) => n + (c.charCodeAt(0) > 0x2e80 ? 13 : 7.2), 0) + 18;
      if (x + w > width - pad && row.length) { y += 20; x = pad; }
      const dash = k.dash === "dash" ? ' stroke-dasharray="8 5"' : k.dash === "dot" ? ' stroke-dasharray="2 4"' : k.dash === "dashdot" ? ' stroke-dasharray="8 4 2 4"' : "";
      if (k.marker) parts.push(`<text x="${x + 10}" y="${y + 4}" font-size="13" fill="${esc(k.color || "#333")}">${esc(k.marker)}</text>`);
      else parts.push(`<line x1="${x}" y1="${y}" x2="${x + 36}" y2="${y}" stroke="${esc(k.color || "#333")}" stroke-width="${k.width || 2}"${dash} opacity="${k.opacity ?? 1}"/>`);
      parts.push(`<text x="${x + 42}" y="${y + 4}" font-size="13" fill="#333">${svgRich(k.label)}</text>`);
      row.push(k);
      x += w;
    }
    y += 10;
  }
  y += 6;
  for (const p of plots) {
    const h = Math.round(p.height || p.div.clientHeight || 300);
    const url = await window.Plotly.toImage(p.div, { format: "svg", width, height: h });
    const inner = svgText(url).replace(/^<\?xml[^>]*>\s*/, "");
    // nest the plot's svg at its place (an <svg> inside an <svg> is positioned by x/y)
    parts.push(inner.replace(/^<svg\b/, `<svg x="0" y="${y}"`));
    y += h;
  }
  const height = Math.ceil(y + pad);
  const svg = `<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="${width}" height="${height}" viewBox="0 0 ${width} ${height}" font-family="${esc(FONT)}">`
    + `<rect x="0" y="0" width="${width}" height="${height}" fill="#ffffff"/>${parts.join("")}</svg>`;
  return { svg, width, height };
}

/** The same figure as a PNG blob (scale × the SVG size). */
export async function figurePng(spec, scale = 2) {
  const { svg, width, height } = await figureSvg(spec);
  const url = URL.createObjectURL(new Blob([svg], { type: "image/svg+xml" }));
  try {
    const img = new Image();
    await new Promise((resolve, reject) => { img.onload = resolve; img.onerror = () => reject(new Error("svg image")); img.src = url; });
    const canvas = document.createElement("canvas");
    canvas.width = Math.round(width * scale);
    canvas.height = Math.round(height * scale);
    const ctx = canvas.getContext("2d");
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.scale(scale, scale);
    ctx.drawImage(img, 0, 0, width, height);
    return await new Promise((resolve) => canvas.toBlob(resolve, "image/png"));
  } finally {
    URL.revokeObjectURL(url);
  }
}

/** Save a blob as a file. */
export function saveBlob(blob, filename) {
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = filename;
  a.rel = "noopener";
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}
