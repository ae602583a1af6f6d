// Test page of the shared components the state-feedback chapters use: the s-plane pole
// editor and the apparatus animation with a time cursor linked to a plot.
import { t } from "../i18n.js";
import { setupLang } from "../common.js";
import { PoleEditor } from "./poles.js";
import { CartPendulum } from "./apparatus.js";
import { plotConfig, FONT } from "./plotkit.js";

const $ = (id) => document.getElementById(id);

function trajectory() {
  // a damped swing: the cart settles at 0.2 m, the pendulum swings back to upright
  const t_ = []; const x = []; const theta = [];
  for (let i = 0; i <= 500; i++) {
    const s = i * 0.01;
    t_.push(s);
    x.push(0.2 * (1 - Math.exp(-s) * Math.cos(3 * s)));
    theta.push(0.3 * Math.exp(-s) * Math.sin(3 * s));
  }
  return { t: t_, x, theta };
}

function main() {
  let editor = null;
  let anim = null;
  const out = $("pole-output");
  const show = (poles, info) => {
    out.textContent = JSON.stringify({ which: info.which, final: info.final, poles });
    out.dataset.count = String(Number(out.dataset.count || 0) + 1);
  };
  const build = () => {
    const keep = editor ? { poles: editor.poles, observer: editor.observer } : null;
    editor = new PoleEditor($("poles"), {
      poles: keep ? keep.poles : [[-2, 2], [-2, -2], [-5, 0]],
      observer: keep ? keep.observer : [[-8, 0], [-9, 0]],
      lecture: [[-2, 1], [-2, -1], [-4, 0]],
      observerEditable: true,
      onChange: show,
    });
    window.labDemo.editor = editor;
    const traj = trajectory();
    const time = anim ? anim.time : 0;
    anim = new CartPendulum($("anim"), { trajectory: traj, length: 0.25, track: [-0.1, 0.4] });
    window.labDemo.anim = anim;
    const plot = $("anim-plot");
    window.Plotly.react(plot, [
      { type: "scatter", mode: "lines", x: traj.t, y: traj.x, name: `${t("anim.cart")} x [m]`, line: { color: "#1f5fbf", width: 2 } },
      { type: "scatter", mode: "lines", x: traj.t, y: traj.theta, name: `${t("anim.pendulum")} θ [rad]`, line: { color: "#d62728", width: 2 } },
    ], { height: 240, margin: { l: 50, r: 10, t: 26, b: 40 }, font: { family: FONT, size: 12 },
      legend: { orientation: "h", y: 1, yanchor: "bottom" }, xaxis: { title: { text: t("plots.time") } }, hovermode: "x" },
    plotConfig()).then(() => {
      anim.linkPlots([plot]);
      anim.setTime(time);
      document.body.dataset.ready = "1";
    });
  };
  window.labDemo = {};
  setupLang(() => build());
  build();
}

if (window.Plotly) main(); else window.addEventListener("load", main);
