// s-plane pole editor: the design's poles as markers (×) to drag with a mouse or a finger, a
// conjugate pair moving together (its mirror image follows), a real pole staying on the
// real axis; a side table to type exact values; observer poles (□, draggable when
// `observerEditable`) and the lecture's poles (faint ○, fixed). SVG, no dependency.
// With `designEditable: false` the design poles are a result (the LQR's, from Q and R):
// drawn as ●, listed in the table, not dragged.
//
//   const ed = new PoleEditor(el, { poles: [[-2, 2], [-2, -2], [-5, 0]], observer: [...],
//     lecture: [...], onChange: (poles, { which, final }) => ... });
//
// onChange gets the whole list of the edited set, [[re, im], ...], in the order given (a
// pair as [re, +im], [re, −im] where it was), `which` = "design" | "observer", and `final`
// = false while dragging, true on release, on a typed value and on a key press.
import { t } from "../i18n.js";
import { h, fmt } from "../common.js";

const NS = "http://www.w3.org/2000/svg";
const TOL = 1e-9;

function svg(tag, attrs = {}) {
  const el = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) if (v !== null && v !== undefined) el.setAttribute(k, String(v));
  return el;
}

/** Group a pole list into items: {kind: "real", re, idx: [i]} | {kind: "pair", re, im (> 0), idx: [i, j]}. */
export function groupPoles(poles) {
  const used = new Array(poles.length).fill(false);
  const items = [];
  const scale = Math.max(1, ...poles.map(([re, im]) => Math.hypot(re, im)));
  for (let i = 0; i < poles.length; i++) {
    if (used[i]) continue;
    used[i] = true;
    const [re, im] = poles[i];
    if (Math.abs(im) <= TOL * scale) { items.push({ kind: "real", re, im: 0, idx: [i] }); continue; }
    let j = -1;
    for (let k = i + 1; k < poles.length; k++) {
      if (!used[k] && Math.abs(poles[k][0] - re) <= 1e-6 * scale && Math.abs(poles[k][1] + im) <= 1e-6 * scale) { j = k; break; }
    }
    if (j >= 0) used[j] = true;
    // a complex pole without its partner gets one (a real system's poles come in pairs)
    items.push({ kind: "pair", re, im: Math.abs(im), idx: j >= 0 ? (im > 0 ? [i, j] : [j, i]) : [i, -1] });
  }
  return items;
}

/** The pole list of items, in the original order (a missing partner appended). */
export function ungroupPoles(items, n) {
  const out = new Array(n);
  const extra = [];
  for (const it of items) {
    if (it.kind === "real") out[it.idx[0]] = [it.re, 0];
    else {
      out[it.idx[0]] = [it.re, it.im];
      if (it.idx[1] >= 0) out[it.idx[1]] = [it.re, -it.im];
      else extra.push([it.re, -it.im]);
    }
  }
  return [...out.filter(Boolean), ...extra];
}

function niceStep(span) {
  const raw = span / 6;
  const p = 10 ** Math.floor(Math.log10(raw));
  const m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

export class PoleEditor {
  constructor(container, opts = {}) {
    this.container = container;
    this.onChange = opts.onChange || (() => {});
    this.width = opts.width || 420;
    this.height = opts.height || 320;
    this.observerEditable = !!opts.observerEditable;
    this.designEditable = opts.designEditable !== false;
    this.step = opts.step || null;
    this.sets = {
      design: groupPoles(opts.poles || []),
      observer: groupPoles(opts.observer || []),
    };
    this.counts = { design: (opts.poles || []).length, observer: (opts.observer || []).length };
    this.lecture = opts.lecture || [];
    this.drag = null;
    this.build();
    this.fitView();
    this.render();
  }

  // ------------------------------------------------------------ public

  /** The edited design poles, [[re, im], ...]. */
  get poles() { return ungroupPoles(this.sets.design, this.counts.design); }

  get observer() { return ungroupPoles(this.sets.observer, this.counts.observer); }

  setPoles(poles, which = "design") {
    this.sets[which] = groupPoles(poles);
    this.counts[which] = poles.length;
    if (!this.drag) this.fitView();
    this.render();
  }

  setLecture(poles) {
    this.lecture = poles || [];
    this.fitView();
    this.render();
  }

  // ------------------------------------------------------------ view

  /** Axis ranges holding every pole (and the imaginary axis), fixed while dragging. */
  fitView() {
    const all = [...this.poles, ...this.observer, ...this.lecture];
    let re0 = Math.min(-1, ...all.map((p) => p[0]));
    let re1 = Math.max(0.5, ...all.map((p) => p[0]));
    let im1 = Math.max(1, ...all.map((p) => Math.abs(p[1])));
    const padRe = 0.2 * (re1 - re0);
    re0 -= padRe; re1 = Math.max(re1 + padRe, 0.15 * (re1 - re0));
    im1 *= 1.25;
    // equal scales on both axes (angles and damping read right)
    const plotW = this.width - 56; const plotH = this.height - 40;
    const perPx = Math.max((re1 - re0) / plotW, (2 * im1) / plotH);
    const cx = (re0 + re1) / 2;
    this.view = { re0: cx - perPx * plotW / 2, re1: cx + perPx * plotW / 2, im0: -perPx * plotH / 2, im1: perPx * plotH / 2,
      left: 44, top: 10, w: plotW, h: plotH };
  }

  toPx(re, im) {
    const v = this.view;
    return [v.left + (re - v.re0) / (v.re1 - v.re0) * v.w, v.top + (v.im1 - im) / (v.im1 - v.im0) * v.h];
  }

  fromPx(x, y) {
    const v = this.view;
    return [v.re0 + (x - v.left) / v.w * (v.re1 - v.re0), v.im1 - (y - v.top) / v.h * (v.im1 - v.im0)];
  }

  build() {
    this.root = h("div", { class: "pole-editor", "data-testid": "pole-editor" });
    this.svg = svg("svg", { class: "pole-plane", viewBox: `0 0 ${this.width} ${this.height}`, width: this.width, height: this.height,
      role: "application", "aria-label": t("pole.drag"), "data-testid": "pole-plane" });
    this.svg.style.touchAction = "none";
    this.svg.style.maxWidth = "100%";
    this.svg.style.height = "auto";
    this.table = h("table", { class: "data-table pole-table", "data-testid": "pole-table" });
    this.root.append(h("div", { class: "pole-plane-box" }, this.svg), h("div", { class: "pole-side" }, h("h3", {}, t("pole.table")), this.table));
    this.container.replaceChildren(this.root);
    this.svg.addEventListener("pointermove", (ev) => this.onMove(ev));
    this.svg.addEventListener("pointerup", (ev) => this.onUp(ev));
    this.svg.addEventListener("pointercancel", (ev) => this.onUp(ev));
  }

  render() {
    this.renderPlane();
    this.renderTable();
  }

  renderPlane() {
    const s = this.svg;
    s.replaceChildren();
    const v = this.view;
    s.append(svg("rect", { x: 0, y: 0, width: this.width, height: this.height, fill: "#fff" }));
    // the stable half-plane
    const [x0] = this.toPx(0, 0);
    s.append(svg("rect", { x: v.left, y: v.top, width: Math.max(0, Math.min(v.w, x0 - v.left)), height: v.h, fill: "#eef7ef" }));
    const step = niceStep(Math.max(v.re1 - v.re0, v.im1 - v.im0));
    const grid = svg("g", { stroke: "#e3e7ee", "stroke-width": 1 });
    const labels = svg("g", { "font-size": 11, fill: "#5b6675" });
    for (let re = Math.ceil(v.re0 / step) * step; re <= v.re1; re += step) {
      const [x] = this.toPx(re, 0);
      grid.append(svg("line", { x1: x, y1: v.top, x2: x, y2: v.top + v.h }));
      const lab = svg("text", { x, y: v.top + v.h + 14, "text-anchor": "middle" }); lab.textContent = fmt(Math.abs(re) < 1e-12 ? 0 : re, 3, true); labels.append(lab);
    }
    for (let im = Math.ceil(v.im0 / step) * step; im <= v.im1; im += step) {
      const [, y] = this.toPx(0, im);
      grid.append(svg("line", { x1: v.left, y1: y, x2: v.left + v.w, y2: y }));
      const lab = svg("text", { x: v.left - 4, y: y + 4, "text-anchor": "end" }); lab.textContent = fmt(Math.abs(im) < 1e-12 ? 0 : im, 3, true); labels.append(lab);
    }
    s.append(grid, labels);
    const [, y0] = this.toPx(0, 0);
    s.append(svg("line", { x1: v.left, y1: y0, x2: v.left + v.w, y2: y0, stroke: "#8a94a6", "stroke-width": 1.2 }));
    s.append(svg("line", { x1: x0, y1: v.top, x2: x0, y2: v.top + v.h, stroke: "#c0392b", "stroke-width": 1.4, "stroke-dasharray": "4 3" }));
    const reLab = svg("text", { x: v.left + v.w, y: y0 - 4, "text-anchor": "end", "font-size": 11, fill: "#5b6675" }); reLab.textContent = "Re";
    const imLab = svg("text", { x: x0 + 4, y: v.top + 10, "font-size": 11, fill: "#5b6675" }); imLab.textContent = "Im";
    s.append(reLab, imLab);
    // lecture poles: faint, fixed
    for (const [re, im] of this.lecture) {
      const [x, y] = this.toPx(re, im);
      s.append(svg("circle", { cx: x, cy: y, r: 7, fill: "none", stroke: "#7f8aa0", "stroke-width": 1.5, opacity: 0.5, class: "pole-lecture", "data-re": re, "data-im": im }));
    }
    for (const which of ["observer", "design"]) {
      this.sets[which].forEach((it, k) => {
        const mirror = it.kind === "pair" ? [[it.im, 0], [-it.im, 1]] : [[0, 0]];
        for (const [im, half] of mirror) {
          const [x, y] = this.toPx(it.re, im);
          const editable = which === "design" ? this.designEditable : this.observerEditable;
          const result = which === "design" && !this.designEditable;
          const g = svg("g", { class: `pole-marker pole-${which}${result ? " pole-result" : ""}`, transform: `translate(${x} ${y})`, tabindex: editable ? 0 : null,
            "data-testid": `pole-${which}-${k}${it.kind === "pair" ? (half ? "-lower" : "-upper") : ""}`, "data-re": it.re, "data-im": im,
            role: editable ? "button" : "img", "aria-label": `${t(result ? "pole.result" : which === "design" ? "pole.design" : "pole.observer")} ${fmt(it.re)}${it.kind === "pair" ? ` ± ${fmt(it.im)}j` : ""}` });
          // a large transparent target for a finger, the marker drawn inside
          g.append(svg("circle", { r: 16, fill: "transparent" }));
          if (result) {
            g.append(svg("circle", { r: 5.5, fill: "#1f5fbf", stroke: "#fff", "stroke-width": 1.2 }));
          } else if (which === "design") {
            g.append(svg("path", { d: "M-6,-6 L6,6 M-6,6 L6,-6", stroke: "#1f5fbf", "stroke-width": 2.6, "stroke-linecap": "round" }));
          } else {
            g.append(svg("rect", { x: -5.5, y: -5.5, width: 11, height: 11, fill: "#fff", stroke: "#e67e00", "stroke-width": 2 }));
          }
          if (editable) {
            g.style.cursor = "grab";
            g.addEventListener("pointerdown", (ev) => this.onDown(ev, which, k, half));
            g.addEventListener("keydown", (ev) => this.onKey(ev, which, k, half));
          }
          s.append(g);
        }
      });
    }
  }

  renderTable() {
    const rows = [];
    for (const which of this.observerEditable ? ["design", "observer"] : ["design"]) {
      this.sets[which].forEach((it, k) => {
        if (which === "design" && !this.designEditable) {
          // a result: its value, not an input
          const kind = it.kind === "pair" ? t("pole.conjugate") : t("pole.real");
          rows.push(h("tr", { "data-pole": `${which}-${k}` }, h("th", { scope: "row" }, "\u25cf"), h("td", {}, kind),
            h("td", { class: "num", "data-testid": `pole-${which}-${k}-re` }, fmt(it.re, 4)),
            h("td", { class: "pm" }, it.kind === "pair" ? "± j" : ""),
            h("td", { class: "num", "data-testid": `pole-${which}-${k}-im` }, it.kind === "pair" ? fmt(it.im, 4) : "")));
          return;
        }
        const re = h("input", { type: "number", step: "any", class: "num", value: String(Number(it.re.toPrecision(6))), "data-testid": `pole-${which}-${k}-re`, "aria-label": `${t("pole.re")} ${k + 1}` });
        const cells = [h("td", {}, it.kind === "pair" ? t("pole.conjugate") : t("pole.real")), h("td", {}, re)];
        let imIn = null;
        if (it.kind === "pair") {
          imIn = h("input", { type: "number", step: "any", min: "0", class: "num", value: String(Number(it.im.toPrecision(6))), "data-testid": `pole-${which}-${k}-im`, "aria-label": `${t("pole.im")} ${k + 1}`, title: t("pole.split") });
          cells.push(h("td", { class: "pm" }, "± j"), h("td", {}, imIn));
        } else {
          // two real poles make a conjugate pair (and a pair whose imaginary part is set
          // to 0 splits into two real poles): the table edits the structure too
          const partner = this.sets[which].findIndex((o, m) => m > k && o.kind === "real");
          const join = partner < 0 ? null : h("button", { type: "button", class: "small-btn pole-join", "data-testid": `pole-${which}-${k}-pair`, title: t("pole.pair.title") }, t("pole.pair"));
          if (join) join.addEventListener("click", () => this.joinPair(which, k, partner));
          cells.push(h("td"), h("td", {}, join));
        }
        const commit = () => {
          const a = Number(re.value);
          const b = imIn ? Number(imIn.value) : 0;
          if (!Number.isFinite(a) || !Number.isFinite(b) || re.value === "" || (imIn && imIn.value === "")) {
            (Number.isFinite(a) && re.value !== "" ? imIn : re).setCustomValidity(t("pole.invalid"));
            return;
          }
          re.setCustomValidity(""); if (imIn) imIn.setCustomValidity("");
          it.re = a;
          if (it.kind === "pair" && b === 0 && it.idx[1] >= 0) { this.splitPair(which, k, a); return; }
          if (it.kind === "pair") it.im = Math.max(Math.abs(b), 1e-6);
          this.fitView();
          this.renderPlane();
          this.emit(which, true);
        };
        re.addEventListener("change", commit);
        if (imIn) imIn.addEventListener("change", commit);
        rows.push(h("tr", { "data-pole": `${which}-${k}` }, h("th", { scope: "row" }, which === "design" ? "×" : "□"), ...cells));
      });
    }
    this.table.replaceChildren(h("thead", {}, h("tr", {}, h("th"), h("th"), h("th", {}, t("pole.re")), h("th"), h("th", {}, t("pole.im")))), h("tbody", {}, ...rows));
  }

  /** Real poles k and m of `which` become one conjugate pair re ± j·im (re their mean). */
  joinPair(which, k, m) {
    const set = this.sets[which];
    const a = set[k]; const b = set[m];
    const re = (a.re + b.re) / 2;
    const im = Math.max(0.5, 0.25 * Math.abs(re));
    const pair = { kind: "pair", re, im, idx: [a.idx[0], b.idx[0]] };
    this.sets[which] = set.filter((_, i) => i !== k && i !== m);
    this.sets[which].splice(k, 0, pair);
    this.fitView();
    this.render();
    this.emit(which, true);
  }

  /** Pair k of `which` becomes two real poles at re. */
  splitPair(which, k, re) {
    const set = this.sets[which];
    const [i, j] = set[k].idx;
    set.splice(k, 1, { kind: "real", re, im: 0, idx: [i] }, { kind: "real", re, im: 0, idx: [j] });
    this.fitView();
    this.render();
    this.emit(which, true);
  }

  emit(which, final) {
    this.onChange(which === "design" ? this.poles : this.observer, { which, final });
  }

  // ------------------------------------------------------------ dragging

  eventPoint(ev) {
    const r = this.svg.getBoundingClientRect();
    return [(ev.clientX - r.left) * this.width / r.width, (ev.clientY - r.top) * this.height / r.height];
  }

  onDown(ev, which, k, half) {
    ev.preventDefault();
    this.drag = { which, k, half, id: ev.pointerId };
    try { this.svg.setPointerCapture(ev.pointerId); } catch (_) { /* synthetic events */ }
  }

  onMove(ev) {
    if (!this.drag || (ev.pointerId !== this.drag.id && this.drag.id !== undefined)) return;
    ev.preventDefault();
    const [x, y] = this.eventPoint(ev);
    const [re, im] = this.fromPx(x, y);
    const it = this.sets[this.drag.which][this.drag.k];
    it.re = this.snap(re);
    if (it.kind === "pair") it.im = Math.max(this.snap(Math.abs(im)), this.minIm());
    this.renderPlane();
    this.emit(this.drag.which, false);
  }

  onUp(ev) {
    if (!this.drag) return;
    const which = this.drag.which;
    try { this.svg.releasePointerCapture(ev.pointerId); } catch (_) { /* not captured */ }
    this.drag = null;
    this.fitView();
    this.render();
    this.emit(which, true);
  }

  onKey(ev, which, k, half) {
    const it = this.sets[which][k];
    const step = this.step || niceStep(this.view.re1 - this.view.re0) / 10;
    const d = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, half ? -step : step], ArrowDown: [0, half ? step : -step] }[ev.key];
    if (!d) return;
    ev.preventDefault();
    it.re += d[0];
    if (it.kind === "pair") it.im = Math.max(it.im + d[1], this.minIm());
    this.fitView();
    this.render();
    this.emit(which, true);
    const again = this.svg.querySelector(`[data-testid="pole-${which}-${k}${it.kind === "pair" ? (half ? "-lower" : "-upper") : ""}"]`);
    if (again) again.focus();
  }

  minIm() {
    return (this.view.im1 - this.view.im0) * 1e-3;
  }

  /** Round a dragged value to what a pixel can resolve (3 significant digits of the view). */
  snap(v) {
    const res = (this.view.re1 - this.view.re0) / this.view.w;
    const digits = Math.max(0, Math.min(12, -Math.floor(Math.log10(res))));
    return Number(v.toFixed(digits));
  }
}
