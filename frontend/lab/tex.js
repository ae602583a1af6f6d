// The lecture's plain notation inside running text ("C_0 = 1/(T_f s + 1) (5.24)、T_f = 0.5 s")
// → text and math segments, each math segment converted to TeX and typeset with KaTeX.
//
// A math segment is a run of symbols, numbers, operators, brackets (and commas inside
// brackets) that holds at least one mark of a formula: a subscript or superscript, a Greek
// letter, a relation or an operator, or a function application such as C(s). Japanese
// text, English words and equation/figure references ("(5.24)", "fig. 5.13") end a run.
// Pure: no DOM except renderRich/texNode; no eval.

import { fmt } from "../common.js";

const GREEK_NAMES = {
  alpha: "\\alpha", beta: "\\beta", gamma: "\\gamma", delta: "\\delta", epsilon: "\\varepsilon",
  zeta: "\\zeta", eta: "\\eta", theta: "\\theta", kappa: "\\kappa", lambda: "\\lambda", mu: "\\mu",
  nu: "\\nu", xi: "\\xi", rho: "\\rho", sigma: "\\sigma", tau: "\\tau", phi: "\\phi", chi: "\\chi",
  psi: "\\psi", omega: "\\omega", Gamma: "\\Gamma", Delta: "\\Delta", Theta: "\\Theta",
  Lambda: "\\Lambda", Sigma: "\\Sigma", Phi: "\\Phi", Psi: "\\Psi", Omega: "\\Omega",
};
const GREEK_CHARS = {
  "α": "\\alpha", "β": "\\beta", "γ": "\\gamma", "δ": "\\delta", "ε": "\\varepsilon", "ζ": "\\zeta",
  "η": "\\eta", "θ": "\\theta", "κ": "\\kappa", "λ": "\\lambda", "μ": "\\mu", "µ": "\\mu", "ν": "\\nu",
  "ξ": "\\xi", "π": "\\pi", "ρ": "\\rho", "σ": "\\sigma", "τ": "\\tau", "φ": "\\varphi", "ϕ": "\\phi",
  "χ": "\\chi", "ψ": "\\psi", "ω": "\\omega", "Γ": "\\Gamma", "Δ": "\\Delta", "Θ": "\\Theta",
  "Λ": "\\Lambda", "Σ": "\\Sigma", "Φ": "\\Phi", "Ψ": "\\Psi", "Ω": "\\Omega",
};
const FUNCTIONS = {
  min: "\\min", max: "\\max", sin: "\\sin", cos: "\\cos", tan: "\\tan", exp: "\\exp", log: "\\log",
  ln: "\\ln", arg: "\\arg", det: "\\det", lim: "\\lim", sgn: "\\operatorname{sgn}",
  sat: "\\operatorname{sat}", dz: "\\operatorname{dz}", Re: "\\operatorname{Re}", Im: "\\operatorname{Im}",
};
// units that may follow a number inside a formula ("T_f = 0.5 s" → 0.5\,\mathrm{s})
const UNITS = new Set(["s", "ms", "m", "mm", "cm", "V", "mV", "rad", "Hz", "deg", "dB", "%", "kΩ", "Ω",
  "µF", "μF", "F", "A", "mA", "min", "h", "N", "kg", "g"]);
// two-letter English words that are never a product of two symbols
const SHORT_WORDS = new Set(["of", "to", "by", "is", "at", "as", "in", "on", "or", "an", "up", "if", "be",
  "no", "it", "so", "we", "do", "us", "ok", "vs", "and", "the"]);
const OPS = {
  "=": "=", "+": "+", "-": "-", "\u2212": "-", "*": "\\cdot ", "/": "/", "\u00b7": "\\cdot ",
  "\u00d7": "\\times ", "<": "<", ">": ">", "\u2264": "\\le ", "\u2265": "\\ge ", "\u2248": "\\approx ",
  "\u00b1": "\\pm ", "\u2260": "\\ne ", "\u2192": "\\to ", "|": "|", "\u2243": "\\simeq ",
};
const STRONG_OPS = new Set(["=", "<", ">", "\u2264", "\u2265", "\u2248", "\u00b1", "\u2260", "/", "\u00b7",
  "\u00d7", "*", "\u2192", "\u2243", "+"]);
const SUPERS = { "\u00b2": "2", "\u00b3": "3", "\u00b9": "1", "\u2070": "0", "\u2074": "4", "\u2075": "5",
  "\u2076": "6", "\u2077": "7", "\u2078": "8", "\u2079": "9", "\u207b": "-" };
const SUPER_RE = "[\u00b2\u00b3\u00b9\u2070\u2074-\u2079\u207b]";
const LETTER = "A-Za-z\u0391-\u03a9\u03b1-\u03c9\u03d5\u00b5";
// references that are text, not math: (5.24), (13.31)–style, fig. 5.13, figs. 12.2/12.3, ch. 6 …
const PROTECT = new RegExp([
  "\\(\\d+\\.\\d+[a-z]?\\)",
  "\\b(?:figs?|ch|ex|eq|sec|Fig|Ch|Ex)\\.\\s*\\d+(?:\\.\\d+)*(?:\\s*[/,]\\s*\\d+(?:\\.\\d+)+)*",
  "\\b(?:exercise|section|chapter|note|footnote|appendix)\\s+\\d+(?:\\.\\d+)*",
  "[\u56f3\u5f0f\u7bc0\u7ae0]\\s*\\d+(?:\\.\\d+)*",
  "\\d+(?:\\.\\d+)*\\s*[\u56f3\u5f0f\u7bc0\u7ae0]",
  "\\d+(?:st|nd|rd|th)\\b",
].join("|"), "g");

const TOKEN = new RegExp([
  `(?<ident>[${LETTER}][${LETTER}0-9]*(?:_(?:\\{[^{}]*\\}|[${LETTER}0-9]+))?(?:\\^(?:\\{[^{}]*\\}|[${LETTER}0-9]+))?${SUPER_RE}*[\u2032']?)`,
  "(?<num>\\d+(?:\\.\\d+)?(?:[eE][-+]?\\d+)?" + SUPER_RE + "*)",
  "(?<op>[=+\\-\u2212*/\u00b7\u00d7<>\u2264\u2265\u2248\u00b1\u2260\u2192|\u2243])",
  "(?<open>[(\\[{])",
  "(?<close>[)\\]}])",
  "(?<comma>,)",
  "(?<space> +)",
  "(?<pct>[%\u221e])",
].join("|"), "y");

/** Tokens of a text: [{k: kind, s: source}] with kinds ident/num/op/open/close/comma/space/pct/text. */
export function tokenize(text) {
  const out = [];
  const pushText = (s) => {
    if (!s) return;
    const last = out[out.length - 1];
    if (last && last.k === "text") last.s += s; else out.push({ k: "text", s });
  };
  let pos = 0;
  const protectedRanges = [];
  PROTECT.lastIndex = 0;
  for (let m; (m = PROTECT.exec(text));) protectedRanges.push([m.index, m.index + m[0].length]);
  let pi = 0;
  while (pos < text.length) {
    if (pi < protectedRanges.length && pos >= protectedRanges[pi][0]) {
      if (pos < protectedRanges[pi][1]) { pushText(text.slice(pos, protectedRanges[pi][1])); pos = protectedRanges[pi][1]; }
      pi += 1;
      continue;
    }
    TOKEN.lastIndex = pos;
    const m = TOKEN.exec(text);
    const limit = pi < protectedRanges.length ? protectedRanges[pi][0] : text.length;
    if (m && m.index === pos && pos + m[0].length <= limit) {
      const k = Object.keys(m.groups).find((g) => m.groups[g] !== undefined);
      // an identifier glued to a preceding letter run (e.g. inside "Padé") is text
      out.push({ k, s: m[0] });
      pos += m[0].length;
    } else {
      pushText(text[pos]);
      pos += 1;
    }
  }
  return out;
}

function identParts(s) {
  const m = new RegExp(`^([${LETTER}][${LETTER}0-9]*)(?:_(\\{[^{}]*\\}|[${LETTER}0-9]+))?(?:\\^(\\{[^{}]*\\}|[${LETTER}0-9]+))?(${SUPER_RE}*)([\u2032']?)$`).exec(s);
  if (!m) return null;
  return { base: m[1], sub: m[2] || "", sup: m[3] || "", supers: m[4] || "", prime: m[5] || "" };
}

const isGreekChar = (c) => c in GREEK_CHARS;

/** "strong" (certainly a symbol), "weak" (a symbol in a formula) or "prose" (a word). */
export function identClass(s) {
  const p = identParts(s);
  if (!p) return "prose";
  const { base } = p;
  const lettersOnly = base.replace(/[0-9]/g, "");
  const symbolBase = lettersOnly.length === 1 || base in GREEK_NAMES || [...base].some(isGreekChar);
  if (p.sub || p.sup || p.supers || p.prime) {
    if (symbolBase) return "strong";
    // lecture symbols such as Kp, dz(u) stay symbols; snake_case keys are words
    return "prose";
  }
  if ([...base].some(isGreekChar) || base in GREEK_NAMES) return "strong";
  if (base in FUNCTIONS) return "weak";
  if (lettersOnly.length === 1) return "weak";
  if (base.length === 2 && /^[A-Za-z]{2}$/.test(base) && !SHORT_WORDS.has(base.toLowerCase())
      && !/^[A-Z]{2}$/.test(base)) return "weak";
  if (/^[A-Z]{2}$/.test(base) && !["PI", "PD", "IP", "OK", "AD", "DA"].includes(base)) return "weak";
  return "prose";
}

const MATHY = new Set(["ident", "num", "op", "open", "close", "comma", "space", "pct"]);

function isStrongToken(tok, next) {
  if (tok.k === "ident") {
    const c = identClass(tok.s);
    if (c === "strong") return true;
    // function application: C(s), L(s), dz(u)
    if (c === "weak" && next && next.k === "open" && next.s === "(") return true;
  }
  if (tok.k === "op" && STRONG_OPS.has(tok.s)) return true;
  if (tok.k === "pct" && tok.s === "\u221e") return true;
  return false;
}

function trimSpan(toks, a, b) {
  // drop edge spaces, commas and binary operators (a leading sign or relation may stay)
  const edge = (t) => t.k === "space" || t.k === "comma";
  let changed = true;
  while (changed && a < b) {
    changed = false;
    while (a < b && (edge(toks[a]) || (toks[a].k === "op" && ["/", "*", "\u00b7", "\u00d7", "=", "+"].includes(toks[a].s)))) { a += 1; changed = true; }
    while (a < b && (edge(toks[b - 1]) || (toks[b - 1].k === "op" && toks[b - 1].s !== "|"))) { b -= 1; changed = true; }
    // balance brackets: an unmatched one at an edge is dropped, one inside cuts the span
    const stack = [];
    let cut = null;
    for (let i = a; i < b; i++) {
      const t = toks[i];
      if (t.k === "open") stack.push(i);
      else if (t.k === "close") {
        if (stack.length) stack.pop();
        else { cut = { type: "close", i }; break; }
      }
    }
    if (!cut && stack.length) cut = { type: "open", i: stack[0] };
    if (cut) {
      const before = toks.slice(a, cut.i).every(edge);
      const after = toks.slice(cut.i + 1, b).every(edge);
      if (cut.type === "open") { if (before) a = cut.i + 1; else b = cut.i; }
      else if (after) b = cut.i; else a = cut.i + 1;
      changed = true;
    }
    // a span wrapped in one pair of brackets: the brackets stay text
    if (!changed && b - a > 2 && toks[a].k === "open" && toks[a].s === "(" && matchOf(toks, a, b) === b - 1) {
      a += 1; b -= 1; changed = true;
      continue;
    }
    // "|" must pair too
    const bars = toks.slice(a, b).filter((t) => t.k === "op" && t.s === "|").length;
    if (bars % 2 === 1) {
      if (toks[b - 1] && toks[b - 1].s === "|") b -= 1;
      else if (toks[a] && toks[a].s === "|") a += 1;
      else { const last = toks.slice(a, b).map((t) => t.s).lastIndexOf("|"); b = a + last; }
      changed = true;
    }
  }
  return [a, b];
}

function matchOf(toks, a, b) {
  let depth = 0;
  for (let i = a; i < b; i++) {
    if (toks[i].k === "open") depth += 1;
    else if (toks[i].k === "close") { depth -= 1; if (depth === 0) return i; }
  }
  return -1;
}

/**
 * Segments of a text: [{type: "text", value}] and [{type: "math", value, tex}] in order.
 * Concatenating every value gives the text back.
 */
export function mathSegments(text) {
  const src = String(text ?? "");
  const toks = tokenize(src);
  const isMath = new Array(toks.length).fill(false);
  let i = 0;
  while (i < toks.length) {
    if (!MATHY.has(toks[i].k) || (toks[i].k === "ident" && identClass(toks[i].s) === "prose")) { i += 1; continue; }
    // grow a run; a comma only inside brackets
    let j = i;
    let depth = 0;
    while (j < toks.length) {
      const t = toks[j];
      if (!MATHY.has(t.k)) break;
      if (t.k === "ident" && identClass(t.s) === "prose" && !(j > i && isUnitAt(toks, j))) break;
      if (t.k === "comma" && depth <= 0) break;
      // "T (F_1 = 1/T)": a bracket after a space starts a new formula unless an operator leads to it
      if (t.k === "space" && depth <= 0 && j > i && toks[j + 1] && toks[j + 1].k === "open" && toks[j + 1].s === "(") {
        const prev = toks[j - 1];
        if (prev && (prev.k === "ident" || prev.k === "num" || prev.k === "close" || prev.k === "pct")) break;
      }
      if (t.k === "open") depth += 1;
      if (t.k === "close") depth -= 1;
      j += 1;
    }
    const [a, b] = trimSpan(toks, i, j);
    let strong = false;
    for (let k = a; k < b; k++) if (isStrongToken(toks[k], toks[k + 1])) { strong = true; break; }
    // a lone "+" or "/" between plain numbers (12.2/12.3, 3+4) is not enough
    const hasSymbol = toks.slice(a, b).some((t) => t.k === "ident" || t.s === "\u221e");
    if (b > a && strong && hasSymbol) for (let k = a; k < b; k++) isMath[k] = true;
    i = b > i && b < j ? b : Math.max(j, i + 1);
  }
  const out = [];
  let k = 0;
  while (k < toks.length) {
    const m = isMath[k];
    let e = k;
    while (e < toks.length && isMath[e] === m) e += 1;
    const part = toks.slice(k, e);
    const value = part.map((t) => t.s).join("");
    if (m) out.push({ type: "math", value, tex: toTex(part) });
    else if (out.length && out[out.length - 1].type === "text") out[out.length - 1].value += value;
    else out.push({ type: "text", value });
    k = e;
  }
  return out;
}

function isUnitAt(toks, j) {
  // a unit word right after "number space": 0.12 mm, 5 min
  const t = toks[j];
  return t.k === "ident" && UNITS.has(t.s) && toks[j - 1] && toks[j - 1].k === "space" && toks[j - 2] && toks[j - 2].k === "num";
}

function supersTex(s) {
  if (!s) return "";
  const digits = [...s].map((c) => SUPERS[c] ?? "").join("");
  return digits.length === 1 ? `^${digits}` : `^{${digits}}`;
}

function groupTex(g) {
  // a sub/superscript: {y,v0} → y,v0; "max" → \mathrm{max}; "f" → f; "10" → {10}
  let inner = g.startsWith("{") ? g.slice(1, -1) : g;
  if (!g.startsWith("{") && /^[A-Za-z]{2,}$/.test(inner) && !(inner in GREEK_NAMES)) inner = `\\mathrm{${inner}}`;
  else if (inner in GREEK_NAMES) inner = GREEK_NAMES[inner];
  else inner = [...inner].map((c) => GREEK_CHARS[c] ? `${GREEK_CHARS[c]} ` : c).join("").trim();
  return inner.length === 1 ? inner : `{${inner}}`;
}

function identTex(s) {
  const p = identParts(s);
  if (!p) return s;
  let base;
  if (p.base in GREEK_NAMES) base = GREEK_NAMES[p.base];
  else if (p.base in FUNCTIONS && !p.sub) base = FUNCTIONS[p.base];
  else base = [...p.base].map((c) => (GREEK_CHARS[c] ? `${GREEK_CHARS[c]} ` : c)).join("").trim();
  let out = base;
  if (p.sub) out += `_${groupTex(p.sub)}`;
  if (p.sup) out += `^${groupTex(p.sup)}`;
  out += supersTex(p.supers);
  if (p.prime) out += "'";
  return out;
}

/** TeX of the tokens of one math segment. */
export function toTex(part) {
  const out = [];
  for (let i = 0; i < part.length; i++) {
    const t = part[i];
    const prev = part[i - 1];
    const prev2 = part[i - 2];
    if (t.k === "ident" && prev && prev.k === "space" && prev2 && prev2.k === "num" && UNITS.has(t.s)) {
      // a unit after a number, possibly compound: m/(V·s)
      let unit = t.s;
      let j = i + 1;
      while (j + 1 < part.length && part[j].k === "op" && ["/", "\u00b7"].includes(part[j].s)) {
        const nx = part[j + 1];
        if (nx.k === "ident" && UNITS.has(nx.s)) { unit += part[j].s + nx.s; j += 2; continue; }
        if (nx.k === "open") {
          let k = j + 2; let inner = "";
          while (k < part.length && part[k].k !== "close" && (part[k].k === "ident" ? UNITS.has(part[k].s) : (part[k].k === "op" && part[k].s === "\u00b7"))) { inner += part[k].s; k += 1; }
          if (k < part.length && part[k].k === "close" && inner) { unit += `${part[j].s}(${inner})`; j = k + 1; continue; }
        }
        break;
      }
      if (out.length && out[out.length - 1] === " ") out.pop();
      out.push(`\\,\\mathrm{${unit.replace(/\u00b7/g, "\\cdot ").replace(/%/g, "\\%").replace(/Ω/g, "\\Omega ").replace(/[µμ]/g, "\\mu ")}}`);
      i = j - 1;
      continue;
    }
    switch (t.k) {
      case "ident": out.push(identTex(t.s)); break;
      case "num": out.push(t.s.replace(/[\u00b2\u00b3\u00b9\u2070\u2074-\u2079\u207b]+$/, (m) => supersTex(m))); break;
      case "op": out.push(OPS[t.s] ?? t.s); break;
      case "open": out.push(t.s === "{" ? "\\{" : t.s); break;
      case "close": out.push(t.s === "}" ? "\\}" : t.s); break;
      case "comma": out.push(",\\,"); break;
      case "space": out.push(" "); break;
      case "pct": out.push(t.s === "%" ? "\\%" : "\\infty "); break;
      default: out.push(t.s.replace(/[\\{}$&#^_%~]/g, (c) => `\\${c}`));
    }
  }
  // a space between two symbols is a product: keep a thin space only where TeX would glue
  // letters into one (k Ts): nothing to do, TeX juxtaposes them as a product already
  return out.join("").replace(/ {2,}/g, " ").trim();
}

/** The text for plotly (its own small HTML): r_f → r<sub>f</sub>, x² as is; HTML escaped. */
export function plotlyText(text) {
  const esc = (s) => s.replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;");
  return mathSegments(text).map((seg) => {
    if (seg.type === "text") return esc(seg.value);
    return tokenize(seg.value).map((t) => {
      if (t.k !== "ident") return esc(t.s);
      const p = identParts(t.s);
      if (!p) return esc(t.s);
      const greek = (s) => (s in GREEK_NAMES ? GREEK_NAMES[s].replace(/^\\(var)?/, "") : s);
      const base = p.base in GREEK_NAMES ? unicodeGreek(p.base) : p.base;
      let s = esc(base);
      if (p.sub) s += `<sub>${esc(p.sub.replace(/^\{|\}$/g, ""))}</sub>`;
      if (p.sup) s += `<sup>${esc(greek(p.sup.replace(/^\{|\}$/g, "")))}</sup>`;
      return s + p.supers + p.prime;
    }).join("");
  }).join("");
}

function unicodeGreek(name) {
  const tex = GREEK_NAMES[name];
  const found = Object.entries(GREEK_CHARS).find(([, v]) => v === tex);
  return found ? found[0] : name;
}

// ---------------------------------------------------------------- numbers

const SUPER_DIGITS = { "\u207b": "-", "\u2070": "0", "\u00b9": "1", "\u00b2": "2", "\u00b3": "3", "\u2074": "4",
  "\u2075": "5", "\u2076": "6", "\u2077": "7", "\u2078": "8", "\u2079": "9" };

/** TeX of a number as the page prints it (4 digits): 1.5×10⁻³ → 1.5 \times 10^{-3}. */
export function numberTex(x) {
  return fmt(x, 4, true).replace(/\u2212/g, "-").replace(/\u00d710([\u207b\u2070-\u2079\u00b9\u00b2\u00b3]+)/,
    (m, e) => `\\times 10^{${[...e].map((c) => SUPER_DIGITS[c] ?? c).join("")}}`);
}

/** Whether v is a vector or matrix of numbers (null allowed), at most `max` rows. */
export function isNumericArray(v, max = 12) {
  if (!Array.isArray(v) || !v.length || v.length > max) return false;
  const num = (x) => typeof x === "number" || x === null;
  return v.every(num) || v.every((row) => Array.isArray(row) && row.length && row.every(num));
}

/** TeX of a vector (a row) or a matrix of numbers: a bracketed matrix. */
export function matrixTex(v) {
  const rows = v.every((x) => Array.isArray(x)) ? v : [v];
  return `\\begin{bmatrix}${rows.map((row) => row.map((x) => (typeof x === "number" ? numberTex(x) : "\\cdot")).join(" & ")).join(" \\\\ ")}\\end{bmatrix}`;
}

// ---------------------------------------------------------------- DOM

const htmlCache = new Map();

/** KaTeX HTML of a TeX string (cached), or null without KaTeX or on a parse error. */
export function texHtml(tex, display = false) {
  const katex = typeof window !== "undefined" ? window.katex : null;
  if (!katex || typeof katex.renderToString !== "function") return null;
  const key = `${display ? "D" : "i"}${tex}`;
  if (htmlCache.has(key)) return htmlCache.get(key);
  let html = null;
  try {
    html = katex.renderToString(tex, { throwOnError: true, displayMode: display, strict: "ignore", output: "htmlAndMathml" });
  } catch (_) {
    html = null;
  }
  if (htmlCache.size > 4000) htmlCache.clear();
  htmlCache.set(key, html);
  return html;
}

/** A span holding the typeset TeX (its plain source as a fallback and as the title). */
export function texNode(tex, plain = tex) {
  const span = document.createElement("span");
  span.className = "tex";
  const html = texHtml(tex);
  if (html) span.innerHTML = html; else span.textContent = plain;
  span.dataset.tex = tex;
  return span;
}

const segCache = new Map();

/** Fill el with text in which the plain-notation formulas are typeset. */
export function renderRich(el, text) {
  const src = String(text ?? "");
  let segs = segCache.get(src);
  if (!segs) {
    segs = mathSegments(src);
    if (segCache.size > 2000) segCache.clear();
    segCache.set(src, segs);
  }
  el.replaceChildren(...segs.map((s) => (s.type === "text" ? document.createTextNode(s.value) : texNode(s.tex, s.value))));
  return el;
}

/** A new element of `tag` with rich text. */
export function richNode(text, tag = "span", cls = "") {
  const el = document.createElement(tag);
  if (cls) el.className = cls;
  return renderRich(el, text);
}
