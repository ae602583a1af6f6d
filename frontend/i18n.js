// Every UI string of the Control Lab frontend, Japanese first.
// Lecture texts (titles, labels, facts) come from the API as {ja, en}.

export const LANGS = ["ja", "en"];
const STORAGE_KEY = "controlLab.lang";

export const STRINGS = {
  ja: {
    "app.title": "Control Lab",
    "app.subtitle": "制御工学 実験ダッシュボード",
    "lang.toggle": "English",
    "lang.toggle.aria": "Switch to English",
    "nav.back": "← シナリオ一覧",
    "index.heading": "シナリオ一覧",
    "index.intro": "講義の図を選ぶと、その図のシミュレーションを開き、パラメータを動かして講義の応答と比べられます。",
    "index.filter": "絞り込み (図番号・タイトル)",
    "index.loading": "読み込み中…",
    "index.empty": "該当するシナリオはありません。",
    "index.error": "シナリオ一覧を読み込めませんでした",
    "index.count": "{n} 件",
    "chapter.n": "第{n}章",
    "chapter.1": "第1章 RC 回路系のステップ応答",
    "chapter.2": "第2章 RC 回路系 (1)",
    "chapter.3": "第3章 RC 回路系 (2)",
    "chapter.4": "第4章 台車系 (1)",
    "chapter.5": "第5章 台車系 (2)",
    "chapter.6": "第6章 台車系 (3)",
    "chapter.7": "第7章 倒立振子系 (1)",
    "chapter.8": "第8章 倒立振子系 (2)",
    "chapter.9": "第9章 ボールビーム系 (1)",
    "chapter.10": "第10章 ボールビーム系 (2)",
    "chapter.11": "第11章 ボールビーム系 (3)",
    "chapter.12": "第12章 水槽系 (1)",
    "chapter.13": "第13章 水槽系 (2)",
    "chapter.14": "第14章 漏れる水槽系",
    "chapter.15": "第15章 巻上げ式クレーン系",
    "chapter.16": "第16章 二輪倒立振子系",
    "figure": "図 {id}",
    "method": "手法",
    "plant": "制御対象",
    "params.heading": "設計パラメータ",
    "params.resetAll": "すべて講義の値に戻す",
    "params.reset": "講義値",
    "params.reset.title": "講義の値 {v} に戻す",
    "params.lecture": "講義の値",
    "params.range": "範囲",
    "params.log": "対数スケール",
    "params.outOfRange": "{min} 〜 {max} {unit} の範囲で入力してください",
    "params.notNumber": "数値を入力してください",
    "params.notInteger": "整数を入力してください",
    "params.badJson": "JSON の形式で入力してください (例: [[-1, 2], [-1, -2]])",
    "params.changed": "講義の値から変更",
    "plant.heading": "制御対象の実機条件",
    "plant.preset": "プリセット",
    "plant.intro": "講義のモデルは理想的です。実機の不感帯や量子化を加えて違いを確かめられます。",
    "preset.ideal": "理想 (講義のモデル)",
    "preset.apparatus": "実機条件",
    "status.connecting": "接続中…",
    "status.computing": "計算中…",
    "status.ready": "準備完了",
    "status.error": "エラー",
    "status.offline": "サーバーに接続できません",
    "status.http": "(HTTP で計算)",
    "plots.heading": "応答",
    "plots.key.current": "現在の設計",
    "plots.key.reference": "講義の設定",
    "plots.key.r": "目標値 (点線)",
    "plots.time": "時間 t [s]",
    "plots.omega": "角周波数 ω [rad/s]",
    "plots.magnitude": "ゲイン [dB]",
    "plots.phase": "位相 [deg]",
    "plots.lectureSuffix": " (講義)",
    "panel.main": "出力",
    "panel.input": "制御入力",
    "panel.voltage": "電圧",
    "panel.state": "状態",
    "panel.angle": "角度",
    "panel.magnitude": "ボード線図 (ゲイン)",
    "panel.phase": "ボード線図 (位相)",
    "diverged": "t = {t} s で発散しました (そこまでの結果を表示)",
    "unstable.banner": "この設計は不安定です",
    "metrics.heading": "評価指標",
    "metrics.name": "指標",
    "metrics.current": "現在",
    "metrics.lecture": "講義",
    "metrics.none": "—",
    "metric.overshoot_pct": "オーバーシュート",
    "metric.undershoot_pct": "アンダーシュート",
    "metric.rise_time": "立ち上がり時間",
    "metric.settling_time": "整定時間",
    "metric.steady_state_error": "定常偏差",
    "metric.max_abs_error": "偏差の最大値 |e|",
    "metric.iae": "IAE (偏差の絶対値の積分)",
    "metric.ise": "ISE (偏差の2乗の積分)",
    "metric.max_abs_u": "入力の最大値 |u|",
    "metric.saturated_fraction": "飽和している時間の割合",
    "metric.stable": "安定性",
    "metric.gain_margin": "ゲイン余裕",
    "metric.phase_margin_deg": "位相余裕",
    "metric.w_gain_crossover": "ゲイン交差周波数 ω_gc",
    "metric.w_phase_crossover": "位相交差周波数 ω_pc",
    "metric.condition": "条件 {eq} を満たす",
    "stable.yes": "安定",
    "stable.no": "不安定",
    "design.heading": "設計値",
    "design.name": "記号",
    "design.closed_loop_poles": "閉ループ極",
    "design.sampled_closed_loop_poles": "離散時間閉ループ極 (z)",
    "design.zeros": "閉ループ零点",
    "design.transfer_function": "閉ループ伝達関数",
    "design.margins": "安定余裕",
    "facts.heading": "講義で述べられていること",
    "facts.lecture": "講義",
    "facts.now": "現在",
    "facts.ok": "講義どおり",
    "facts.withPreset": "プリセット「{preset}」で比べられます",
    "facts.ng": "講義と異なる",
    "error.heading": "エラー",
    "error.notFound": "シナリオ「{id}」は見つかりません。",
    "error.noId": "シナリオが指定されていません。",
    "error.load": "シナリオを読み込めませんでした",
    "error.server": "サーバーのエラー",
    "error.retry": "もう一度計算する",
    "allowed": "許容範囲",
    "yes": "はい",
    "no": "いいえ",
  },
  en: {
    "app.title": "Control Lab",
    "app.subtitle": "Control engineering lab dashboard",
    "lang.toggle": "日本語",
    "lang.toggle.aria": "日本語に切り替え",
    "nav.back": "← All scenarios",
    "index.heading": "Scenarios",
    "index.intro": "Pick a lecture figure to open its simulation, move the parameters and compare with the lecture's response.",
    "index.filter": "Filter (figure number or title)",
    "index.loading": "Loading…",
    "index.empty": "No scenario matches.",
    "index.error": "Could not load the scenario list",
    "index.count": "{n} scenarios",
    "chapter.n": "Chapter {n}",
    "chapter.1": "Chapter 1: step responses of RC circuits",
    "chapter.2": "Chapter 2: RC circuit (1)",
    "chapter.3": "Chapter 3: RC circuit (2)",
    "chapter.4": "Chapter 4: cart system (1)",
    "chapter.5": "Chapter 5: cart system (2)",
    "chapter.6": "Chapter 6: cart system (3)",
    "chapter.7": "Chapter 7: inverted pendulum (1)",
    "chapter.8": "Chapter 8: inverted pendulum (2)",
    "chapter.9": "Chapter 9: ball and beam (1)",
    "chapter.10": "Chapter 10: ball and beam (2)",
    "chapter.11": "Chapter 11: ball and beam (3)",
    "chapter.12": "Chapter 12: water tank (1)",
    "chapter.13": "Chapter 13: water tank (2)",
    "chapter.14": "Chapter 14: leaky water tank",
    "chapter.15": "Chapter 15: hoisting crane",
    "chapter.16": "Chapter 16: two-wheeled inverted pendulum",
    "figure": "Fig. {id}",
    "method": "method",
    "plant": "plant",
    "params.heading": "Design parameters",
    "params.resetAll": "Reset all to lecture values",
    "params.reset": "lecture",
    "params.reset.title": "Reset to the lecture value {v}",
    "params.lecture": "lecture value",
    "params.range": "range",
    "params.log": "log scale",
    "params.outOfRange": "Enter a value between {min} and {max} {unit}",
    "params.notNumber": "Enter a number",
    "params.notInteger": "Enter an integer",
    "params.badJson": "Enter JSON (e.g. [[-1, 2], [-1, -2]])",
    "params.changed": "changed from the lecture value",
    "plant.heading": "Plant realism",
    "plant.preset": "Preset",
    "plant.intro": "The lecture model is ideal. Add the apparatus' dead zone or quantization to see the difference.",
    "preset.ideal": "ideal (lecture model)",
    "preset.apparatus": "apparatus",
    "status.connecting": "Connecting…",
    "status.computing": "Computing…",
    "status.ready": "Ready",
    "status.error": "Error",
    "status.offline": "Cannot reach the server",
    "status.http": "(via HTTP)",
    "plots.heading": "Response",
    "plots.key.current": "current design",
    "plots.key.reference": "lecture settings",
    "plots.key.r": "reference (dotted)",
    "plots.time": "time t [s]",
    "plots.omega": "frequency ω [rad/s]",
    "plots.magnitude": "magnitude [dB]",
    "plots.phase": "phase [deg]",
    "plots.lectureSuffix": " (lecture)",
    "panel.main": "output",
    "panel.input": "control input",
    "panel.voltage": "voltage",
    "panel.state": "state",
    "panel.angle": "angle",
    "panel.magnitude": "Bode plot (magnitude)",
    "panel.phase": "Bode plot (phase)",
    "diverged": "Diverged at t = {t} s (showing the run up to that point)",
    "unstable.banner": "This design is unstable",
    "metrics.heading": "Metrics",
    "metrics.name": "metric",
    "metrics.current": "current",
    "metrics.lecture": "lecture",
    "metrics.none": "—",
    "metric.overshoot_pct": "overshoot",
    "metric.undershoot_pct": "undershoot",
    "metric.rise_time": "rise time",
    "metric.settling_time": "settling time",
    "metric.steady_state_error": "steady-state error",
    "metric.max_abs_error": "max error |e|",
    "metric.iae": "IAE (integral of |error|)",
    "metric.ise": "ISE (integral of error²)",
    "metric.max_abs_u": "max input |u|",
    "metric.saturated_fraction": "time in saturation",
    "metric.stable": "stability",
    "metric.gain_margin": "gain margin",
    "metric.phase_margin_deg": "phase margin",
    "metric.w_gain_crossover": "gain crossover ω_gc",
    "metric.w_phase_crossover": "phase crossover ω_pc",
    "metric.condition": "condition {eq} holds",
    "stable.yes": "stable",
    "stable.no": "unstable",
    "design.heading": "Design",
    "design.name": "symbol",
    "design.closed_loop_poles": "closed-loop poles",
    "design.sampled_closed_loop_poles": "sampled closed-loop poles (z)",
    "design.zeros": "closed-loop zeros",
    "design.transfer_function": "closed-loop transfer function",
    "design.margins": "stability margins",
    "facts.heading": "What the lecture states",
    "facts.lecture": "lecture",
    "facts.now": "now",
    "facts.ok": "as in the lecture",
    "facts.withPreset": "compare with the \"{preset}\" preset",
    "facts.ng": "differs from the lecture",
    "error.heading": "Error",
    "error.notFound": "Scenario \"{id}\" was not found.",
    "error.noId": "No scenario given.",
    "error.load": "Could not load the scenario",
    "error.server": "Server error",
    "error.retry": "Run again",
    "allowed": "allowed",
    "yes": "yes",
    "no": "no",
  },
};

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
