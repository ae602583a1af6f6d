// The UI strings of the Control Lab frontend, Japanese first, one dictionary per area
// (i18n/*.js); lecture texts (titles, labels, facts) come from the API as {ja, en}.

import common from "./i18n/common.js";
import exercises from "./i18n/exercises.js";
import hardware from "./i18n/hardware.js";
import index from "./i18n/index.js";
import scenario from "./i18n/scenario.js";

export const LANGS = ["ja", "en"];
const STORAGE_KEY = "controlLab.lang";

const AREAS = [common, index, scenario, exercises, hardware];

/** Every string by language: the areas merged (a key belongs to exactly one area). */
export const STRINGS = Object.fromEntries(LANGS.map((lang) => [
  lang, Object.assign({}, ...AREAS.map((area) => area[lang])),
]));

let current = null;

export function getLang() {
  if (current) return current;
  let saved = null;
  try { saved = localStorage.getItem(STORAGE_KEY); } catch (_) { /* private mode */ }
  current = LANGS.includes(saved) ? saved : "ja";
  return current;
}

export function setLang(lang) {
  current = LANGS.includes(lang) ? lang : "ja";
  try { localStorage.setItem(STORAGE_KEY, current); } catch (_) { /* ignore */ }
  document.documentElement.lang = current;
  return current;
}

/** UI string by key, with {name} placeholders filled from vars. */
export function t(key, vars = {}) {
  const lang = getLang();
  let s = STRINGS[lang][key];
  if (s === undefined) s = STRINGS.ja[key];
  if (s === undefined) return key;
  return s.replace(/\{(\w+)\}/g, (m, k) => (k in vars ? String(vars[k]) : m));
}

/** Whether a UI string exists (for optional keys such as chapter names). */
export function has(key) {
  return key in STRINGS[getLang()] || key in STRINGS.ja;
}

/** A lecture text {ja, en} (or a plain string) in the current language. */
export function tr(text) {
  if (text == null) return "";
  if (typeof text === "string") return text;
  return text[getLang()] ?? text.ja ?? text.en ?? "";
}

/** Fill every element carrying data-i18n (text) / data-i18n-aria (aria-label). */
export function applyStatic(root = document) {
  root.querySelectorAll("[data-i18n]").forEach((el) => { el.textContent = t(el.dataset.i18n); });
  root.querySelectorAll("[data-i18n-aria]").forEach((el) => {
    el.setAttribute("aria-label", t(el.dataset.i18nAria));
  });
  root.querySelectorAll("[data-i18n-placeholder]").forEach((el) => {
    el.setAttribute("placeholder", t(el.dataset.i18nPlaceholder));
  });
}
