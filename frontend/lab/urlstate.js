// A page's parameters in its URL: ?id=fig5.14&T_f=2&plant.preset=apparatus&plant.dead_zone=0.1
//
// Only values that differ from the lecture's (or the preset's) are written. A burst of
// changes (a slider drag) is one history entry: the first change pushes, the following ones
// replace, until the burst ends (`commit`, or a pause). Back/forward call onRestore.

const BURST_MS = 900;

/** The query value of a parameter value. */
export function encodeValue(v) {
  if (typeof v === "boolean") return v ? "1" : "0";
  if (typeof v === "number") return String(v);
  if (typeof v === "string") return v;
  return JSON.stringify(v);
}

/** A query value back as the kind of spec: float/int → number, bool, choice, JSON. */
export function decodeValue(spec, raw) {
  if (raw === null || raw === undefined) return undefined;
  switch (spec.kind) {
    case "float": case "int": {
      if (raw.trim() === "") return undefined;
      const v = Number(raw);
      return Number.isFinite(v) ? v : undefined;
    }
    case "bool": return raw === "1" || raw === "true";
    case "choice": {
      const choices = (spec.choices || []).map((c) => (c && typeof c === "object" ? c.value : c));
      const found = choices.find((c) => String(c) === raw);
      return found === undefined ? undefined : found;
    }
    default:
      try { return JSON.parse(raw); } catch (_) { return undefined; }
  }
}

/**
 * The URL query of a page state. state: {id, params: {name: value}, preset, plant: {name: value}}
 * (only the changed values).
 */
export function stateQuery(state) {
  const q = new URLSearchParams();
  q.set("id", state.id);
  for (const [k, v] of Object.entries(state.params || {})) q.set(k, encodeValue(v));
  if (state.preset && state.preset !== "ideal") q.set("plant.preset", state.preset);
  for (const [k, v] of Object.entries(state.plant || {})) q.set(`plant.${k}`, encodeValue(v));
  return q.toString().replace(/%2F/g, "/").replace(/%2C/g, ",");
}

/**
 * Read a query for the given specs: {params: {name: value}, preset, plant: {name: value},
 * bad: [names]} — unknown names are ignored, undecodable values listed in `bad`.
 */
export function readQuery(search, specs, plantSpecs, presets) {
  const q = new URLSearchParams(search);
  const out = { params: {}, plant: {}, preset: "ideal", bad: [] };
  for (const spec of specs) {
    if (!q.has(spec.name)) continue;
    const v = decodeValue(spec, q.get(spec.name));
    if (v === undefined) out.bad.push(spec.name); else out.params[spec.name] = v;
  }
  const preset = q.get("plant.preset");
  if (preset && (preset === "ideal" || (presets && preset in presets))) out.preset = preset;
  else if (preset) out.bad.push("plant.preset");
  for (const spec of plantSpecs) {
    const key = `plant.${spec.name}`;
    if (!q.has(key)) continue;
    const v = decodeValue(spec, q.get(key));
    if (v === undefined) out.bad.push(key); else out.plant[spec.name] = v;
  }
  return out;
}

/** Keeps location in step with a page state and calls onRestore on back/forward. */
export class HistorySync {
  constructor(onRestore) {
    this.onRestore = onRestore;
    this.burstUntil = 0;
    this.timer = null;
    window.addEventListener("popstate", () => this.onRestore(location.search));
  }

  /** Write the state's query: a new history entry for a new burst, else replace. */
  write(state, { commit = false } = {}) {
    const query = `?${stateQuery(state)}`;
    if (query === location.search) { if (commit) this.burstUntil = 0; return; }
    const now = Date.now();
    const url = `${location.pathname}${query}${location.hash}`;
    if (now > this.burstUntil) history.pushState(null, "", url);
    else history.replaceState(null, "", url);
    this.burstUntil = commit ? 0 : now + BURST_MS;
  }

  /** End the current burst (the next change makes a new history entry). */
  commit() {
    this.burstUntil = 0;
  }
}
