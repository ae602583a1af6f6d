// Parameter controls built from the API's param specs:
// float/int → slider + number input kept in sync; bool → checkbox; choice → select;
// poles → the list in words (the page's s-plane editor edits it: scenario.js);
// diag → one log slider + number per weight (0 at the slider's left end when allowed);
// vector/matrix → JSON text field.
import { getLang, t, tr, has } from "./i18n.js";
import { h, fmtShort, fmtPoles, inputValue } from "./common.js";
import { renderRich } from "./lab/tex.js";
import { choiceText, sourceText } from "./lab/labels.js";

const SLIDER_STEPS = 1000;

function same(a, b) {
  if (typeof a === "number" && typeof b === "number") {
    return a === b || Math.abs(a - b) <= 1e-12 * Math.max(Math.abs(a), Math.abs(b));
  }
  return JSON.stringify(a) === JSON.stringify(b);
}

function safeId(s) {
  return String(s).replace(/[^A-Za-z0-9_-]/g, "_");
}

/**
 * Human label of a choice value: the spec's choice_labels (server), choice.<param>.<value>,
 * then choice.<value>, else the value. `param` is a spec or a parameter name.
 */
export function choiceLabel(param, value) {
  if (param && typeof param === "object") return choiceText(param, value);
  const v = String(value);
  if (has(`choice.${param}.${v}`)) return t(`choice.${param}.${v}`);
  if (has(`choice.${v}`)) return t(`choice.${v}`);
  return v;
}

/** A pole list in words: "−5 (×2), −6.22 (×2)". */
export function polesText(poles) {
  return fmtPoles(poles, 4).join(", ");
}

/** A diagonal of weights in words: "0, 0, 0, 0, 1" ("0、0、0、0、1" in Japanese). */
export function diagText(values) {
  return values.map((v) => fmtShort(v)).join(getLang() === "ja" ? "、" : ", ");
}

/**
 * The weights of a `diag` parameter: per entry a slider (log between log_min and max, its
 * left end exactly 0 when min is 0) and a number box. onValue(list, live) on every change.
 */
function makeDiag(spec, sid, onValue) {
  const zeroEnd = spec.min === 0;
  const lo = zeroEnd ? (spec.log_min || spec.max * 1e-6) : spec.min;
  const log = spec.log && lo > 0;
  const value = [...spec.value];
  const span = zeroEnd ? SLIDER_STEPS - 1 : SLIDER_STEPS; // position 0 is "0" itself
  const toPos = (v) => {
    if (zeroEnd && v <= 0) return 0;
    const f = log ? (Math.log(v) - Math.log(lo)) / (Math.log(spec.max) - Math.log(lo)) : (v - lo) / (spec.max - lo);
    return (zeroEnd ? 1 : 0) + Math.round(Math.min(1, Math.max(0, f)) * span);
  };
  const fromPos = (p) => {
    p = Number(p);
    if (zeroEnd && p === 0) return 0;
    const f = (p - (zeroEnd ? 1 : 0)) / span;
    if (f <= 0) return lo;
    if (f >= 1) return spec.max;
    const v = log ? Math.exp(Math.log(lo) + f * (Math.log(spec.max) - Math.log(lo))) : lo + f * (spec.max - lo);
    return Number(v.toPrecision(3));
  };
  const boxes = [];
  const el = h("div", { class: "diag-ctrl", "data-testid": `diag-${sid}` });
  spec.value.forEach((v0, i) => {
    const entry = (spec.entries || [])[i] || String(i + 1);
    const name = h("span", { class: "diag-entry" });
    const slider = h("input", { type: "range", class: "slider", min: 0, max: SLIDER_STEPS, step: 1, "data-testid": `slider-${sid}-${i}` });
    const num = h("input", { type: "number", class: "num", step: "any", inputmode: "decimal", min: spec.min, max: spec.max, "data-testid": `param-${sid}-${i}` });
    slider.value = toPos(v0);
    num.value = inputValue(v0, false);
    slider.addEventListener("input", () => {
      value[i] = fromPos(slider.value);
      num.value = inputValue(value[i], false);
      num.setCustomValidity("");
      onValue([...value], true);
    });
    slider.addEventListener("change", () => onValue([...value], false));
    num.addEventListener("change", () => {
      const v = Number(num.value);
      if (num.value === "" || !Number.isFinite(v) || v < spec.min || v > spec.max) {
        num.setCustomValidity(t("params.outOfRange", { min: fmtShort(spec.min), max: fmtShort(spec.max), unit: "" }).trim());
        num.reportValidity();
        return;
      }
      num.setCustomValidity("");
      value[i] = v;
      slider.value = toPos(v);
      onValue([...value], false);
    });
    boxes.push({ slider, num, name, entry });
    el.append(h("div", { class: "param-ctrl diag-row" }, name, slider, num));
  });
  return {
    el,
    first: boxes.length ? boxes[0].num : null,
    set: (v) => {
      v.forEach((x, i) => { value[i] = x; if (boxes[i]) { boxes[i].slider.value = toPos(x); boxes[i].num.value = inputValue(x, false); } });
    },
    /** Accessible names and the entry symbols ("q_1 (q)") in the page's language. */
    refresh: (paramName) => {
      const sym = spec.name.toLowerCase(); // Q's entries are q_1 … q_n
      boxes.forEach((b, i) => {
        renderRich(b.name, `${sym}_${i + 1} (${b.entry})`);
        const what = `${paramName}: ${sym}_${i + 1} (${b.entry})`;
        b.slider.setAttribute("aria-label", `${what} (${t("params.range")} ${fmtShort(spec.min)}–${fmtShort(spec.max)})`);
        b.num.setAttribute("aria-label", what);
      });
    },
  };
}

function unitText(u) {
  return u ? ` [${u}]` : "";
}

/**
 * Build one control. group: "params" | "plant" (plant controls get a "plant-" id prefix).
 * onChange(control, {live, commit}) is called with every accepted change; `commit` is true
 * when the change is finished (slider released, number typed, choice made), false while a
 * slider is being dragged or a number typed.
 */
export function makeControl(spec, group, onChange) {
  const prefix = group === "plant" ? "plant-" : "";
  const sid = prefix + safeId(spec.name);
  const ctl = {
    spec, group, name: spec.name, lecture: spec.value, value: spec.value,
    base: spec.value, // the value that counts as "unchanged" (lecture value, or preset value)
  };
  const row = h("div", { class: "param", id: `row-${sid}`, "data-testid": `row-${sid}`, "data-kind": spec.kind });
  const label = h("label", { class: "param-label", for: `num-${sid}` });
  const err = h("div", { class: "param-error", id: `err-${sid}`, "data-testid": `error-${sid}`, role: "alert", hidden: true });
  const hint = h("div", { class: "param-hint", id: `hint-${sid}` });
  ctl.el = row;
  ctl.err = err;

  const numeric = spec.kind === "float" || spec.kind === "int";
  const hasRange = numeric && Number.isFinite(spec.min) && Number.isFinite(spec.max) && spec.max > spec.min;
  const isLog = hasRange && spec.log && spec.min > 0;
  const directInt = spec.kind === "int" && hasRange && spec.max - spec.min <= SLIDER_STEPS;

  let slider = null;
  let input = null;
  let resetBtn = null;

  const toPos = (v) => {
    if (directInt) return v;
    const f = isLog ? (Math.log(v) - Math.log(spec.min)) / (Math.log(spec.max) - Math.log(spec.min))
      : (v - spec.min) / (spec.max - spec.min);
    return Math.round(Math.min(1, Math.max(0, f)) * SLIDER_STEPS);
  };
  const fromPos = (p) => {
    p = Number(p);
    if (directInt) return p;
    const f = p / SLIDER_STEPS;
    let v = isLog ? Math.exp(Math.log(spec.min) + f * (Math.log(spec.max) - Math.log(spec.min)))
      : spec.min + f * (spec.max - spec.min);
    if (p <= 0) return spec.min;
    if (p >= SLIDER_STEPS) return spec.max;
    v = spec.kind === "int" ? Math.round(v) : Number(v.toPrecision(3));
    return Math.min(spec.max, Math.max(spec.min, v));
  };

  const markChanged = () => {
    const changed = !same(ctl.value, ctl.base);
    row.classList.toggle("changed", changed);
    if (resetBtn) resetBtn.disabled = !changed;
  };

  ctl.setError = (msg) => {
    if (msg) {
      err.textContent = msg;
      err.hidden = false;
      row.classList.add("invalid");
      if (input) input.setAttribute("aria-invalid", "true");
    } else {
      err.textContent = "";
      err.hidden = true;
      row.classList.remove("invalid");
      if (input) input.removeAttribute("aria-invalid");
    }
    ctl.serverError = false;
  };

  const rangeMsg = () => t("params.outOfRange", { min: fmtShort(spec.min), max: fmtShort(spec.max), unit: spec.unit || "" }).trim();

  /** Client-side check of a typed number; returns [value, error]. */
  const check = (raw) => {
    if (raw === "" || raw === null) return [null, t("params.notNumber")];
    const v = Number(raw);
    if (!Number.isFinite(v)) return [null, t("params.notNumber")];
    if (spec.kind === "int" && !Number.isInteger(v)) return [null, t("params.notInteger")];
    if (Number.isFinite(spec.min) && v < spec.min) return [null, rangeMsg()];
    if (Number.isFinite(spec.max) && v > spec.max) return [null, rangeMsg()];
    return [v, null];
  };

  // drag: a slider moving (the page then asks for fewer points until it is let go);
  // typing in a number box is live too, but its value is final: not a drag
  const accept = (v, live, commit = !live, drag = live) => {
    ctl.value = v;
    ctl.setError(null);
    markChanged();
    onChange(ctl, { live, commit, drag });
  };

  if (numeric) {
    input = h("input", {
      type: "number", id: `num-${sid}`, name: sid, "data-testid": `param-${sid}`, class: "num",
      step: spec.kind === "int" ? "1" : "any", inputmode: spec.kind === "int" ? "numeric" : "decimal",
      min: Number.isFinite(spec.min) ? spec.min : null, max: Number.isFinite(spec.max) ? spec.max : null,
      "aria-describedby": `hint-${sid} err-${sid}`,
    });
    input.value = inputValue(spec.value, spec.kind === "int");
    input.addEventListener("input", () => {
      const [v, e] = check(input.value);
      if (e) { ctl.setError(e); return; }
      if (slider) slider.value = toPos(v);
      accept(v, true, false, false);
    });
    input.addEventListener("change", () => {
      const [v, e] = check(input.value);
      if (!e) onChange(ctl, { live: false, commit: true, repeat: v === ctl.value });
    });
    input.addEventListener("keydown", (ev) => {
      if (ev.key === "Escape") { ctl.set(ctl.value); ctl.setError(null); }
    });
    if (hasRange) {
      slider = h("input", {
        type: "range", id: `slider-${sid}`, "data-testid": `slider-${sid}`, class: "slider",
        min: directInt ? spec.min : 0, max: directInt ? spec.max : SLIDER_STEPS, step: 1,
        "aria-describedby": `hint-${sid}`,
      });
      slider.value = toPos(spec.value);
      slider.addEventListener("input", () => {
        const v = fromPos(slider.value);
        input.value = inputValue(v, spec.kind === "int");
        accept(v, true);
      });
      slider.addEventListener("change", () => onChange(ctl, { live: false, commit: true, repeat: true }));
    }
    resetBtn = h("button", { type: "button", class: "reset-btn", "data-testid": `reset-${sid}` });
    resetBtn.addEventListener("click", () => { ctl.set(ctl.base); onChange(ctl, { live: false, commit: true }); });
    row.append(label, h("div", { class: "param-ctrl" }, slider, input, resetBtn), hint, err);
    ctl.set = (v) => {
      ctl.value = v;
      input.value = inputValue(v, spec.kind === "int");
      if (slider) slider.value = toPos(v);
      ctl.setError(null);
      markChanged();
    };
  } else if (spec.kind === "bool") {
    input = h("input", { type: "checkbox", id: `num-${sid}`, "data-testid": `param-${sid}`, class: "check", "aria-describedby": `hint-${sid}` });
    input.checked = !!spec.value;
    input.addEventListener("change", () => accept(input.checked, false));
    label.classList.add("check-label");
    row.append(h("div", { class: "param-ctrl check-row" }, input, label), hint, err);
    ctl.set = (v) => { ctl.value = !!v; input.checked = !!v; ctl.setError(null); markChanged(); };
  } else if (spec.kind === "choice") {
    input = h("select", { id: `num-${sid}`, "data-testid": `param-${sid}`, "aria-describedby": `hint-${sid}` });
    ctl.fillChoices = () => {
      input.replaceChildren();
      for (const c of spec.choices || []) {
        const value = typeof c === "object" && c !== null ? c.value : c;
        const text = typeof c === "object" && c !== null && c.label ? tr(c.label) : choiceLabel(spec, value);
        // no title: the wire value (`pade1`, `half_rule`) is an internal key, the text says it
        input.append(h("option", { value: String(value) }, text));
      }
      input.value = String(ctl.value);
    };
    ctl.fillChoices();
    input.addEventListener("change", () => {
      const found = (spec.choices || []).map((c) => (typeof c === "object" && c !== null ? c.value : c))
        .find((c) => String(c) === input.value);
      accept(found ?? input.value, false);
    });
    row.append(label, h("div", { class: "param-ctrl" }, input), hint, err);
    ctl.set = (v) => { ctl.value = v; input.value = String(v); ctl.setError(null); markChanged(); };
  } else if (spec.kind === "poles") {
    // edited on the page's s-plane (drag, or type in its table); here the value in words
    input = h("output", { id: `num-${sid}`, "data-testid": `param-${sid}`, class: "poles-text", "aria-describedby": `hint-${sid} err-${sid}` });
    const paint = () => { input.textContent = polesText(ctl.value); };
    resetBtn = h("button", { type: "button", class: "reset-btn", "data-testid": `reset-${sid}` });
    resetBtn.addEventListener("click", () => { ctl.set(ctl.base); onChange(ctl, { live: false, commit: true }); });
    row.append(label, h("div", { class: "param-ctrl" }, input, resetBtn), hint, err);
    ctl.set = (v) => { ctl.value = v; paint(); ctl.setError(null); markChanged(); if (ctl.onSet) ctl.onSet(v); };
    /** A value from the editor: `live` while dragging, final on release or a typed value. */
    ctl.edit = (v, live) => { ctl.value = v; paint(); accept(v, live); };
    paint();
  } else if (spec.kind === "diag") {
    const diag = makeDiag(spec, sid, (v, live) => accept(v, live));
    input = diag.first;
    resetBtn = h("button", { type: "button", class: "reset-btn", "data-testid": `reset-${sid}` });
    resetBtn.addEventListener("click", () => { ctl.set(ctl.base); onChange(ctl, { live: false, commit: true }); });
    row.append(label, diag.el, h("div", { class: "param-ctrl" }, resetBtn), hint, err);
    ctl.set = (v) => { ctl.value = v; diag.set(v); ctl.setError(null); markChanged(); };
    ctl.refreshEntries = diag.refresh;
  } else {
    // vector, matrix: JSON text
    input = h("input", { type: "text", id: `num-${sid}`, "data-testid": `param-${sid}`, class: "json", spellcheck: "false", "aria-describedby": `hint-${sid} err-${sid}` });
    input.value = JSON.stringify(spec.value);
    input.addEventListener("change", () => {
      let v;
      try { v = JSON.parse(input.value); } catch (_) { ctl.setError(t("params.badJson")); return; }
      if (!Array.isArray(v) && typeof v !== "number") { ctl.setError(t("params.badJson")); return; }
      accept(v, false);
    });
    resetBtn = h("button", { type: "button", class: "reset-btn", "data-testid": `reset-${sid}` });
    resetBtn.addEventListener("click", () => { ctl.set(ctl.base); onChange(ctl, { live: false, commit: true }); });
    row.append(label, h("div", { class: "param-ctrl" }, input, resetBtn), hint, err);
    ctl.set = (v) => { ctl.value = v; input.value = JSON.stringify(v); ctl.setError(null); markChanged(); };
  }
  ctl.input = input;
  ctl.slider = slider;

  /** (Re)write every language-dependent text of this control. */
  ctl.refreshLang = () => {
    const name = tr(spec.label) || spec.name;
    renderRich(label, name);
    if (spec.kind !== "bool" && spec.unit) label.append(h("span", { class: "param-unit" }, unitText(spec.unit)));
    if (slider) slider.setAttribute("aria-label", `${name} (${t("params.range")} ${fmtShort(spec.min)}–${fmtShort(spec.max)})`);
    const lectureText = spec.kind === "bool" ? (spec.value ? t("params.on") : t("params.off"))
      : numeric ? `${fmtShort(spec.value)}${spec.unit ? ` ${spec.unit}` : ""}`
        : spec.kind === "choice" ? choiceLabel(spec, spec.value)
          : spec.kind === "poles" ? polesText(spec.value)
            : spec.kind === "diag" ? diagText(spec.value) : JSON.stringify(spec.value);
    const parts = [`${t("params.lecture")}: ${lectureText}`];
    if (spec.kind === "diag") parts.push(`${t("params.range")} ${fmtShort(spec.min)} – ${fmtShort(spec.max)}${spec.log ? ` (${t("params.log")})` : ""}`);
    if (hasRange) parts.push(`${t("params.range")} ${fmtShort(spec.min)} – ${fmtShort(spec.max)}${isLog ? ` (${t("params.log")})` : ""}`);
    if (spec.source) parts.push(sourceText(spec.source));
    hint.textContent = parts.join(" · ");
    if (resetBtn) {
      resetBtn.textContent = `\u21ba ${t("params.reset")}`;
      resetBtn.title = t("params.reset.title", { v: lectureText });
      resetBtn.setAttribute("aria-label", `${name}: ${t("params.reset.title", { v: lectureText })}`);
    }
    row.title = "";
    if (ctl.fillChoices) ctl.fillChoices();
    if (ctl.refreshEntries) ctl.refreshEntries(name);
  };
  ctl.setBase = (v) => { ctl.base = v; markChanged(); };
  ctl.isChanged = () => !same(ctl.value, ctl.base);
  ctl.refreshLang();
  markChanged();
  return ctl;
}
