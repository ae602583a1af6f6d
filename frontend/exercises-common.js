// Shared pieces of the exercise pages: text with $…$ TeX rendered by the vendored KaTeX,
// verdict badges, score formatting, variant names as TeX.
import { t, tr, has } from "./i18n.js";
import { h } from "./common.js";

const KATEX_OPTS = { throwOnError: false, strict: "ignore", trust: false, output: "htmlAndMathml" };

/** A span with the TeX rendered by KaTeX (the raw TeX as text if KaTeX is missing). */
export function texNode(tex, display = false, cls = "") {
  const span = h("span", { class: `tex${display ? " tex-display" : ""}${cls ? ` ${cls}` : ""}` });
  const katex = window.katex;
  if (katex && typeof katex.render === "function") {
    try {
      katex.render(String(tex), span, { ...KATEX_OPTS, displayMode: display });
    } catch (_) {
      span.textContent = tex;
    }
  } else {
    span.textContent = tex;
  }
  return span;
}

/** Split text into [{math: bool, display: bool, s}] at $$…$$ and $…$ (\$ is a dollar sign). */
export function splitMath(text) {
  const out = [];
  let buf = "";
  let i = 0;
  const s = String(text ?? "");
  while (i < s.length) {
    if (s[i] === "\\" && s[i + 1] === "$") { buf += "$"; i += 2; continue; }
    if (s[i] === "$") {
      const display = s[i + 1] === "$";
      const open = display ? 2 : 1;
      let j = i + open;
      let end = -1;
      while (j < s.length) {
        if (s[j] === "\\") { j += 2; continue; }
        if (s[j] === "$" && (!display || s[j + 1] === "$")) { end = j; break; }
        j += 1;
      }
      if (end > i + open - 1 && end !== -1) {
        if (buf) { out.push({ math: false, s: buf }); buf = ""; }
        out.push({ math: true, display, s: s.slice(i + open, end) });
        i = end + open;
        continue;
      }
    }
    buf += s[i];
    i += 1;
  }
  if (buf) out.push({ math: false, s: buf });
  return out;
}

/** Nodes of a text whose $…$ parts are TeX. */
export function mathText(text) {
  return splitMath(text).map((seg) => (seg.math ? texNode(seg.s, seg.display) : document.createTextNode(seg.s)));
}

/** An element holding a text with $…$ TeX. */
export function mathEl(tag, attrs, text) {
  return h(tag, attrs, ...mathText(text));
}

const GREEK = new Set(["alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota",
  "kappa", "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "phi", "chi", "psi", "omega",
  "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Phi", "Psi", "Omega"]);

function symbolTex(base) {
  if (base === "eps") return "\\varepsilon";
  if (GREEK.has(base)) return `\\${base}`;
  if (base.length > 1) return `\\mathrm{${base}}`;
  return base;
}

/** A variant name as TeX: omega_m → \omega_{m}, R1 → R_{1}, T_I → T_{I}, eps2 → \varepsilon_{2}. */
export function nameTex(name) {
  let m = /^([A-Za-z]+?)_?(\d+)$/.exec(name);
  if (m) return `${symbolTex(m[1])}_{${m[2]}}`;
  m = /^([A-Za-z]+)_([A-Za-z0-9]+)$/.exec(name);
  if (m) return `${symbolTex(m[1])}_{${symbolTex(m[2])}}`;
  return symbolTex(name);
}

/** A number as TeX (up to 6 significant digits). */
export function numberTex(x) {
  if (typeof x !== "number" || !Number.isFinite(x)) return String(x);
  let s = String(Number(x.toPrecision(6)));
  const m = /^(-?[\d.]+)e([+-]\d+)$/.exec(s);
  if (m) s = `${m[1]} \\times 10^{${Number(m[2])}}`;
  return s;
}

/** A score "0.5" (two decimals at most) or "—" for null. */
export function fmtScore(x) {
  if (x === null || x === undefined || !Number.isFinite(x)) return "—";
  return String(Math.round(x * 100) / 100);
}

export function scoreOf(score, max) {
  return `${fmtScore(score)} / ${fmtScore(max)}`;
}

const VERDICT_CLASS = {
  correct: "badge-ok", graded: "badge-ok", incorrect: "badge-bad", invalid: "badge-bad",
  partial: "badge-warn", unverified: "badge-warn", pending: "badge-info", received: "badge-info",
  self_check: "badge-info", error: "badge-bad",
};

/** A verdict badge (正解 / 不正解 / 部分点 / 要確認 / 採点待ち / 自己確認 …). */
export function verdictBadge(verdict, attrs = {}) {
  return h("span", { class: `badge ${VERDICT_CLASS[verdict] || "badge-info"}`, "data-verdict": verdict, ...attrs },
    t(`verdict.${verdict}`));
}

/** "演習 7.4" / "Exercise 7.4"; a paper's exercise "並列振子 演習 1" / "Parallel pendulum,
 * exercise 1" (short: "演習 1", in a list already grouped by the paper). */
export function exerciseLabel(ex, short = false) {
  if (ex.paper) {
    return short ? t("ex.label", { n: ex.number })
      : t("ex.label.paper", { paper: t(`paper.${ex.paper}.short`), n: ex.number });
  }
  return t("ex.label", { n: `${ex.chapter}.${ex.number}` });
}

/** The group of an exercise in lists: "chapter-7", or "paper-smc" for a paper's. */
export function exerciseGroup(ex) {
  return ex.paper ? `paper-${ex.paper}` : `chapter-${ex.chapter}`;
}

/** A group's short name ("第7章", "並列振子") and its title ("第7章 倒立振子系 (1)", the paper's). */
export function groupName(ex, long = false) {
  if (ex.paper) return t(long ? `paper.${ex.paper}` : `paper.${ex.paper}.short`);
  if (long && has(`chapter.${ex.chapter}`)) return t(`chapter.${ex.chapter}`);
  return t("chapter.n", { n: ex.chapter });
}

/** A local date-time for people. */
export function fmtTime(iso) {
  if (!iso) return "—";
  const d = new Date(iso);
  if (Number.isNaN(d.getTime())) return iso;
  const p = (n) => String(n).padStart(2, "0");
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())}`;
}

/** A message box (error or info) for a page's status area. */
export function messageBox(text, kind = "error", testid = "message") {
  return h("p", { class: kind === "error" ? "error-box" : "info-box", role: kind === "error" ? "alert" : "status",
    "data-testid": testid }, text);
}

const TEX_SYMBOLS = {
  alpha: "α", beta: "β", gamma: "γ", delta: "δ", epsilon: "ε", varepsilon: "ε", zeta: "ζ", eta: "η",
  theta: "θ", iota: "ι", kappa: "κ", lambda: "λ", mu: "μ", nu: "ν", xi: "ξ", pi: "π", rho: "ρ",
  sigma: "σ", tau: "τ", phi: "ϕ", varphi: "φ", chi: "χ", psi: "ψ", omega: "ω", Gamma: "Γ", Delta: "Δ",
  Theta: "Θ", Lambda: "Λ", Xi: "Ξ", Pi: "Π", Sigma: "Σ", Phi: "Φ", Psi: "Ψ", Omega: "Ω",
  infty: "∞", to: "→", rightarrow: "→", le: "≤", leq: "≤", ge: "≥", geq: "≥", neq: "≠", ne: "≠",
  simeq: "≃", approx: "≈", times: "×", cdot: "·", pm: "±", ldots: "…", cdots: "⋯", quad: " ", qquad: " ",
};
const TEX_ACCENTS = { bar: "\u0304", tilde: "\u0303", hat: "\u0302", dot: "\u0307", ddot: "\u0308", vec: "\u20d7" };
const SUB = { 0: "₀", 1: "₁", 2: "₂", 3: "₃", 4: "₄", 5: "₅", 6: "₆", 7: "₇", 8: "₈", 9: "₉", "+": "₊", "-": "₋",
  a: "ₐ", e: "ₑ", o: "ₒ", x: "ₓ", h: "ₕ", k: "ₖ", l: "ₗ", m: "ₘ", n: "ₙ", p: "ₚ", s: "ₛ", t: "ₜ", i: "ᵢ", j: "ⱼ", r: "ᵣ" };
const SUP = { 0: "⁰", 1: "¹", 2: "²", 3: "³", 4: "⁴", 5: "⁵", 6: "⁶", 7: "⁷", 8: "⁸", 9: "⁹", "+": "⁺", "-": "⁻", n: "ⁿ", T: "ᵀ" };

function scriptText(s, table, mark) {
  const chars = Array.from(s);
  return chars.every((c) => c in table) ? chars.map((c) => table[c]).join("") : `${mark}${chars.length > 1 ? `(${s})` : s}`;
}

/** A title's $…$ TeX as readable plain text (for <title>, tooltips): $F_\rho$ → Fρ, $\bar G_1(s)$ → Ḡ₁(s). */
export function texToText(text) {
  return splitMath(text).map((seg) => {
    if (!seg.math) return seg.s;
    let s = seg.s;
    for (let i = 0; i < 4; i += 1) { // innermost groups first
      s = s.replace(/\\frac\{([^{}]*)\}\{([^{}]*)\}/g, (m, a, b) => `${a.length > 1 ? `(${a})` : a}/${b.length > 1 ? `(${b})` : b}`);
      s = s.replace(/\\sqrt\{([^{}]*)\}/g, "√($1)");
      s = s.replace(/\\(bar|tilde|hat|dot|ddot|vec)\s*\{([^{}]*)\}/g, (m, acc, x) => `${x}${TEX_ACCENTS[acc]}`);
      s = s.replace(/\\(mathrm|text|mathit|mathbf|operatorname)\{([^{}]*)\}/g, "$2");
    }
    s = s.replace(/\\(bar|tilde|hat|dot|ddot|vec)\s*\\?([A-Za-z])/g, (m, acc, x) => `${x}${TEX_ACCENTS[acc]}`);
    s = s.replace(/\\([A-Za-z]+)/g, (m, name) => (name in TEX_SYMBOLS ? TEX_SYMBOLS[name] : name));
    s = s.replace(/_\{([^{}]*)\}|_(.)/g, (m, a, b) => scriptText(a ?? b, SUB, "_"));
    s = s.replace(/\^\{([^{}]*)\}|\^(.)/g, (m, a, b) => scriptText(a ?? b, SUP, "^"));
    return s.replace(/\\[,;!:]|\\ /g, " ").replace(/[{}]/g, "").replace(/\s+/g, " ").trim();
  }).join("");
}

/** A part's answer kind in words ("伝達関数", "matrix") — never the class name. */
export function kindLabel(kind) {
  const key = `kind.${kind}`;
  const s = t(key);
  return s === key ? t("kind.other") : s;
}

/** "図 3.4, 3.5" / "Fig. 3.4, 3.5" of a scenario summary ({id, figures}). */
export function figureLabel(sc) {
  const figs = sc.figures && sc.figures.length ? sc.figures : [String(sc.id).replace(/^fig/, "")];
  // a paper's figures (smc-fig2 …): their numbers, as the scenario list shows them
  return t("ex.scenarios.fig", { figs: figs.map((f) => (/^[a-z]+-fig(\d+)$/.exec(f) || [])[1] || f).join(", ") });
}

/** A link to a scenario page: "図 3.4, 3.5 title" (compact: the figures only, title as tooltip). */
export function scenarioLink(sc, attrs = {}, compact = false) {
  const title = sc.title ? texToText(tr(sc.title)) : "";
  return h("a", { href: `scenario.html?id=${encodeURIComponent(sc.id)}`, class: `scenario-chip${compact ? " compact" : ""}`,
    title: compact && title ? title : null, ...attrs },
  h("span", { class: "scenario-fig" }, figureLabel(sc)),
  !compact && title ? h("span", { class: "scenario-title" }, title) : null);
}
