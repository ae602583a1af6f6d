// Shared helpers: language toggle, number formatting, DOM building, fetch.
import { t, getLang, setLang, applyStatic } from "./i18n.js";

const MINUS = "\u2212";
const SUP = { "-": "\u207b", "0": "\u2070", "1": "\u00b9", "2": "\u00b2", "3": "\u00b3",
  "4": "\u2074", "5": "\u2075", "6": "\u2076", "7": "\u2077", "8": "\u2078", "9": "\u2079" };

/** A number for people: 3 significant digits, ×10ⁿ for very small/large, real minus sign. */
export function fmt(x, digits = 3, trim = false) {
  if (x === null || x === undefined) return "—";
  if (typeof x === "boolean") return String(x);
  if (typeof x !== "number" || !Number.isFinite(x)) return "—";
  if (x === 0) return "0";
  const ax = Math.abs(x);
  let s;
  if (ax < 1e-3 || ax >= 1e5) {
    let [m, e] = x.toExponential(digits - 1).split("e");
    if (trim && m.includes(".")) m = m.replace(/\.?0+$/, "");
    const exp = String(parseInt(e, 10)).split("").map((c) => SUP[c] || c).join("");
    s = `${m}\u00d710${exp}`;
  } else {
    s = x.toPrecision(digits);
    if (s.includes("e")) s = String(Number(s));
    else if (trim && s.includes(".")) s = s.replace(/\.?0+$/, "");
  }
  return s.replace(/^-/, MINUS);
}

/** A short number for hints: 4 significant digits, trailing zeros dropped. */
export function fmtShort(x) {
  return fmt(x, 4, true);
}

/** A value for an <input type=number>: short, exact enough, plain ASCII. */
export function inputValue(x, integer = false) {
  if (typeof x !== "number" || !Number.isFinite(x)) return "";
  if (x === 0) return "0";
  if (integer) return String(Math.round(x));
  if (Math.abs(x) < 1e-4 || Math.abs(x) >= 1e7) return x.toExponential(4).replace(/\.?0+e/, "e").replace("e+", "e");
  return String(Number(x.toPrecision(5)));
}

/** Poles [[re, im], ...] → ["−2.00 (×2)", "−1.00 ± 2.00j"]. */
export function fmtPoles(poles, digits = 3) {
  if (!Array.isArray(poles)) return [];
  const scale = Math.max(1e-300, ...poles.map(([re, im]) => Math.hypot(re, im)));
  const tol = 1e-6 * scale;
  const items = [];
  const used = new Array(poles.length).fill(false);
  for (let i = 0; i < poles.length; i++) {
    if (used[i]) continue;
    used[i] = true;
    const [re, im] = poles[i];
    if (Math.abs(im) <= tol) {
      items.push({ text: fmt(re, digits), key: `r${fmt(re, digits)}` });
      continue;
    }
    // find the conjugate partner
    let j = -1;
    for (let k = i + 1; k < poles.length; k++) {
      if (!used[k] && Math.abs(poles[k][0] - re) <= tol && Math.abs(poles[k][1] + im) <= tol) { j = k; break; }
    }
    if (j >= 0) {
      used[j] = true;
      items.push({ text: `${fmt(re, digits)} \u00b1 ${fmt(Math.abs(im), digits)}j`, key: `c${fmt(re, digits)}${fmt(Math.abs(im), digits)}` });
    } else {
      const sign = im < 0 ? MINUS : "+";
      items.push({ text: `${fmt(re, digits)} ${sign} ${fmt(Math.abs(im), digits)}j`, key: `x${fmt(re, digits)}${fmt(im, digits)}` });
    }
  }
  // group repeated poles: "−2.00 (×2)"
  const out = [];
  for (const it of items) {
    const prev = out.find((o) => o.key === it.key);
    if (prev) prev.n += 1; else out.push({ ...it, n: 1 });
  }
  return out.map((o) => (o.n > 1 ? `${o.text} (\u00d7${o.n})` : o.text));
}

/** Polynomial coefficients (highest power first) in s: [0.25, 1, 1] → "0.250 s² + s + 1". */
export function fmtPoly(coefs, v = "s") {
  if (!Array.isArray(coefs) || !coefs.length) return "";
  const n = coefs.length - 1;
  const terms = [];
  coefs.forEach((c, i) => {
    if (c === 0 || c === null) return;
    const p = n - i;
    const ac = Math.abs(c);
    const coef = p > 0 && Math.abs(ac - 1) < 1e-12 ? "" : fmt(ac, 4, true);
    const pow = p === 0 ? "" : p === 1 ? v : `${v}${String(p).split("").map((d) => SUP[d]).join("")}`;
    const body = [coef, pow].filter(Boolean).join(" ");
    terms.push({ neg: c < 0, body });
  });
  if (!terms.length) return "0";
  return terms.map((tm, i) => (i === 0 ? (tm.neg ? MINUS : "") + tm.body : `${tm.neg ? ` ${MINUS} ` : " + "}${tm.body}`)).join("");
}

/** Matrix / vector / scalar → text. */
export function fmtValue(v) {
  if (v === null || v === undefined) return "—";
  if (typeof v === "number") return fmt(v);
  if (typeof v === "boolean") return v ? "true" : "false";
  if (typeof v === "string") return v;
  if (Array.isArray(v)) {
    if (v.every((x) => typeof x === "number" || x === null)) return `[${v.map((x) => fmt(x)).join(", ")}]`;
    if (v.every((x) => Array.isArray(x))) return `[${v.map((row) => row.map((x) => fmt(x)).join(", ")).join("; ")}]`;
    return `[${v.map((x) => fmtValue(x)).join(", ")}]`;
  }
  if (typeof v === "object") return Object.entries(v).map(([k, x]) => `${k}: ${fmtValue(x)}`).join(", ");
  return String(v);
}

/** Small element builder: h("div", {class: "x", "data-testid": "y"}, child, "text"). */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k === "class") el.className = v;
    else if (k === "text") el.textContent = v;
    else if (k.startsWith("on") && typeof v === "function") el.addEventListener(k.slice(2), v);
    else if (v === true) el.setAttribute(k, "");
    else el.setAttribute(k, String(v));
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

export async function fetchJSON(url, opts) {
  const res = await fetch(url, opts);
  let body = null;
  try { body = await res.json(); } catch (_) { body = null; }
  if (!res.ok) {
    const err = new Error(`${res.status} ${res.statusText}`);
    err.status = res.status;
    err.body = body;
    throw err;
  }
  return body;
}

/** Wire the language toggle button; onChange re-renders the dynamic parts. */
export function setupLang(onChange) {
  setLang(getLang());
  const btn = document.querySelector('[data-testid="lang-toggle"]');
  const paint = () => {
    applyStatic();
    if (btn) {
      btn.textContent = t("lang.toggle");
      btn.setAttribute("aria-label", t("lang.toggle.aria"));
      btn.setAttribute("lang", getLang() === "ja" ? "en" : "ja");
    }
  };
  paint();
  if (btn) {
    btn.addEventListener("click", () => {
      setLang(getLang() === "ja" ? "en" : "ja");
      paint();
      if (onChange) onChange(getLang());
    });
  }
}
