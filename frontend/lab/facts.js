// The lecture's facts of a scenario, evaluated on the run they describe.
//
// A fact is compared with a run only when that run is the one it talks about: the same
// preset (the fact's `preset`, "ideal" unless it says otherwise or its key carries
// "@preset") with no realism field changed by hand, and a stable design when the fact
// `requires_stable` (by default: a fact about a step-response metric). Otherwise the
// fact says why it is not compared instead of "as in the lecture".
import { t, tr } from "../i18n.js";
import { h, fmt, fmtPoles, fmtValue } from "../common.js";
import { renderRich, texNode, matrixTex, isNumericArray } from "./tex.js";
import { presetLabel, presetNoteFacts, sourceText } from "./labels.js";

export function lookup(obj, path) {
  return path.split(".").reduce((o, k) => (o && typeof o === "object" ? o[k] : undefined), obj);
}

/** Fact keys (sims/facts.py): abs(inner) | inner; inner = path[/path][@preset]. */
export function parseFactKey(key) {
  let inner = (key || "").trim();
  let absolute = false;
  if (inner.startsWith("abs(") && inner.endsWith(")")) { inner = inner.slice(4, -1); absolute = true; }
  const [body, preset] = inner.split("@");
  return { paths: body.split("/").map((p) => p.trim()).filter(Boolean), preset: (preset || "").trim(), absolute };
}

export function factComputed(r, parsed) {
  const values = parsed.paths.map((p) => lookup(r, p));
  if (values.some((v) => v === undefined)) return undefined;
  let v = values[0];
  if (values.length === 2) {
    if (values.some((x) => typeof x !== "number")) return null;
    v = values[1] !== 0 ? values[0] / values[1] : null;
  }
  if (parsed.absolute) v = typeof v === "number" ? Math.abs(v) : null;
  return v;
}

const FACT_EDGE = 1e-12; // as sims/facts.py: a float at the very edge of its tolerance holds

export function factHolds(f, now) {
  const tol = typeof f.tolerance === "number" ? f.tolerance : 0;
  const slack = tol + FACT_EDGE * Math.max(1, Math.abs(f.value));
  if (f.relation === "\u220b") {
    if (!Array.isArray(now)) return false;
    return now.some((z) => {
      const [re, im] = Array.isArray(z) ? z : [z, 0];
      return typeof re === "number" && Math.hypot(re - f.value, (im || 0)) <= slack;
    });
  }
  if (typeof now !== "number" || !Number.isFinite(now)) return false;
  switch (f.relation) {
    case "<=": return now <= f.value;
    case ">=": return now >= f.value;
    case "<": return now < f.value;
    case ">": return now > f.value;
    default: return Math.abs(now - f.value) <= slack;
  }
}

/** A computed value as shown: a set of poles, yes/no, a number, or a typeset vector/matrix. */
function factShown(now, f) {
  if (Array.isArray(now) && now.length && now.every((z) => Array.isArray(z) && z.length === 2)
      && (f.relation === "\u220b" || /poles|zeros/.test(f.key || ""))) {
    return `{${fmtPoles(now).join(", ")}}`;
  }
  if (typeof now === "boolean") return now ? t("yes") : t("no");
  if (typeof now === "number") return fmt(now);
  // a vector or matrix (the mode decomposition's X, a gain row): as the design table shows it
  if (isNumericArray(now)) return texNode(matrixTex(now), fmtValue(now));
  return fmtValue(now);
}

// one digit more than the lecture prints, at least the usual three
function factDigits(printed) {
  if (typeof printed !== "string") return 3;
  const digits = printed.replace(/[^0-9]/g, "").replace(/^0+/, "");
  return Math.min(8, Math.max(3, digits.length + 1));
}

const UNIT_SHOWN = { deg: "\u00b0" };
const REL_KEY = { "\u2248": "approx", "<=": "le", ">=": "ge", "<": "lt", ">": "gt", "\u220b": "contains" };

/** The preset a fact is about: its own `preset`, the key's "@preset", else the lecture's model. */
export function factPreset(f) {
  if (typeof f.preset === "string" && f.preset) return f.preset;
  const parsed = parseFactKey(f.key);
  return parsed.preset || "ideal";
}

/** Whether a fact only holds for a stable design (the server says; else: a step metric). */
export function factRequiresStable(f) {
  if (typeof f.requires_stable === "boolean") return f.requires_stable;
  const parsed = parseFactKey(f.key);
  return parsed.paths.some((p) => p.startsWith("metrics.") && p !== "metrics.stable");
}

/**
 * Whether the fact is compared with this run: "yes", "preset" (another preset or hand-set
 * realism), "unstable" (the design is unstable and the fact needs a stable one).
 */
export function factApplies(f, run, ctx) {
  const want = factPreset(f);
  const have = ctx.preset || "ideal";
  if (want !== have || (ctx.plantChanged && want === have)) return "preset";
  const stable = run && run.metrics ? run.metrics.stable : undefined;
  if (stable === false && factRequiresStable(f)) return "unstable";
  return "yes";
}

/**
 * Fill `ul` with the facts of `detail` evaluated on run `r`.
 * ctx: {preset, plantChanged, onPreset(name)} — onPreset switches the page's preset.
 */
export function renderFacts(ul, detail, r, ctx) {
  ul.replaceChildren();
  for (const f of detail.facts || []) {
    const li = h("li", { "data-fact": f.id });
    li.append(renderRich(h("span", { class: "fact-text" }), tr(f.text)));
    const parsed = parseFactKey(f.key);
    const applies = r ? factApplies(f, r, ctx) : "yes";
    li.dataset.applies = applies;
    const scale = typeof f.printed_scale === "number" ? f.printed_scale : 1;
    const rawUnit = f.printed_unit || f.unit || "";
    const shownUnit = UNIT_SHOWN[rawUnit] || rawUnit;
    const unit = shownUnit ? ` ${shownUnit}` : "";
    if (f.value !== undefined && f.value !== null) {
      // the lecture's number as printed, in the unit it is printed in; or the criterion
      const rel = t(`facts.rel.${REL_KEY[f.relation] || "approx"}`, {
        v: f.printed !== undefined ? `${f.printed.replace(/^-/, "\u2212")}${unit}` : `${fmt(f.value / scale)}${unit}` });
      if (f.criterion) {
        li.append(renderRich(h("span", { class: "fact-value", "data-testid": `fact-${f.id}-criterion` }), tr(f.criterion)));
      } else {
        const tol = typeof f.tolerance === "number" && f.relation === "\u2248"
          ? ` (${t("facts.tolerance", { tol: `${fmt(f.tolerance / scale)}${unit}` })})` : "";
        li.append(h("span", { class: "fact-value", "data-testid": `fact-${f.id}-lecture` }, `${t("facts.lecture")}: ${rel}${tol}`));
      }
    }
    if (r && parsed.paths.length) {
      const now = factComputed(r, parsed);
      const numeric = f.value !== undefined && f.value !== null;
      if (applies === "preset") {
        const want = factPreset(f);
        li.append(h("span", { class: "badge badge-na", "data-testid": `fact-${f.id}-na` }, t("facts.na")));
        const hint = want === "ideal"
          ? t(ctx.plantChanged && (ctx.preset || "ideal") === "ideal" ? "facts.aboutIdealEdited" : "facts.aboutIdeal", { preset: presetLabel(detail, ctx.preset || "ideal") })
          : t("facts.withPreset", { preset: presetLabel(detail, want) });
        const span = h("span", { class: "fact-hint", "data-testid": `fact-${f.id}-why` }, hint);
        li.append(span);
        if (presetNoteFacts(detail, ctx.preset || "ideal").includes(f.id)) {
          li.append(h("span", { class: "fact-hint", "data-testid": `fact-${f.id}-note` }, t("facts.seePresetNote")));
        }
        if (ctx.onPreset && want !== (ctx.preset || "ideal")) {
          const btn = h("button", { type: "button", class: "small-btn fact-preset-btn", "data-testid": `fact-${f.id}-preset` },
            t("facts.switchPreset", { preset: presetLabel(detail, want) }));
          btn.addEventListener("click", () => ctx.onPreset(want));
          li.append(btn);
        }
      } else if (now !== undefined) {
        const shown = typeof now === "number" ? `${fmt(now / scale, factDigits(f.printed))}${unit}` : factShown(now, f);
        const after = `${typeof now !== "number" && f.relation === "\u220b" ? unit : ""}${!numeric && f.unit ? ` ${UNIT_SHOWN[f.unit] || f.unit}` : ""}`;
        li.append(h("span", { class: "fact-value", "data-testid": `fact-${f.id}-now` }, `${t("facts.now")}: `, shown, after));
        // an identified number: what the simulated apparatus really has, beside it
        const truth = f.truth ? factComputed(r, parseFactKey(f.truth)) : undefined;
        if (typeof truth === "number" && applies === "yes") {
          li.append(h("span", { class: "fact-value", "data-testid": `fact-${f.id}-truth` },
            `${t("facts.truth")}: ${fmt(truth / scale, factDigits(f.printed))}${unit}`));
        }
        if (numeric && applies === "unstable") {
          li.append(h("span", { class: "badge badge-na", "data-testid": `fact-${f.id}-na` }, t("facts.naUnstable")));
          li.append(h("span", { class: "fact-hint", "data-testid": `fact-${f.id}-why` }, t("facts.unstableWhy")));
        } else if (numeric) {
          const ok = now !== null && factHolds(f, now);
          const text = f.criterion ? (ok ? t("facts.criterionOk") : t("facts.criterionNg")) : (ok ? t("facts.ok") : t("facts.ng"));
          li.append(h("span", { class: `badge ${ok ? "badge-ok" : "badge-warn"}`, "data-testid": `fact-${f.id}-verdict` }, text));
        }
      }
    }
    if (f.known_gap) {
      li.append(renderRich(h("span", { class: "fact-hint", "data-testid": `fact-${f.id}-gap` }), `${t("facts.knownGap")}: ${tr(f.known_gap)}`));
    }
    if (f.source) li.append(h("span", { class: "fact-source" }, sourceText(f.source)));
    ul.append(li);
  }
}
