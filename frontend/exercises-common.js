// Shared pieces of the exercise pages: text with $…$ TeX rendered by the vendored KaTeX,
// verdict badges, score formatting, variant names as TeX.
import { t } from "./i18n.js";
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

/** "演習 7.4" / "Exercise 7.4". */
export function exerciseLabel(ex) {
  return t("ex.label", { n: `${ex.chapter}.${ex.number}` });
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
