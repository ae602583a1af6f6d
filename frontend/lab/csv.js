// Every trace of a run as CSV: the run's time and signals, then the lecture reference's, then
// each pinned run's, side by side (a shorter group leaves its cells empty). Comment lines
// (#) say what was run: scenario, figure, parameters, plant settings, units.

function cell(v) {
  if (v === null || v === undefined) return "";
  if (typeof v === "number") return Number.isFinite(v) ? String(v) : "";
  const s = String(v);
  return /[",\n#]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
}

/**
 * CSV text. groups: [{prefix, t, signals: {name: [...]}}] (prefix "" for the run itself,
 * "lecture:", "pin1:" …); meta: [[key, value], ...] comment lines; units: {name: unit}.
 */
export function tracesCsv(groups, meta = [], units = {}) {
  const lines = meta.map(([k, v]) => `# ${k}: ${typeof v === "string" ? v : JSON.stringify(v)}`);
  const cols = [];
  for (const g of groups) {
    if (!g || !Array.isArray(g.t)) continue;
    cols.push({ name: `${g.prefix}t`, data: g.t });
    for (const [name, data] of Object.entries(g.signals || {})) {
      if (Array.isArray(data)) cols.push({ name: `${g.prefix}${name}`, data });
    }
  }
  const unitLine = cols.map((c) => {
    const base = c.name.replace(/^[^:]*:/, "");
    return base === "t" ? "s" : units[base] || "";
  });
  lines.push(`# units: ${unitLine.join(",")}`);
  lines.push(cols.map((c) => cell(c.name)).join(","));
  const n = Math.max(0, ...cols.map((c) => c.data.length));
  for (let i = 0; i < n; i++) lines.push(cols.map((c) => cell(c.data[i])).join(","));
  return `${lines.join("\n")}\n`;
}

/** Parse tracesCsv's output (for tests and round trips): {header, rows, meta}. */
export function parseTracesCsv(text) {
  const meta = {};
  const rows = [];
  let header = null;
  for (const line of text.split("\n")) {
    if (!line) continue;
    if (line.startsWith("# ")) {
      const i = line.indexOf(": ");
      meta[line.slice(2, i)] = line.slice(i + 2);
      continue;
    }
    const cells = line.split(",");
    if (!header) header = cells; else rows.push(cells.map((c) => (c === "" ? null : Number(c))));
  }
  return { header, rows, meta };
}
