// UI strings of the scenario list (index.html), Japanese first. Merged by ../i18n.js.

export default {
  ja: {
    "index.heading": "シナリオ一覧",
    "index.intro": "講義の図を選ぶと、その図のシミュレーションを開き、パラメータを動かして講義の応答と比べられます。",
    "index.filter": "絞り込み (図番号・タイトル)",
    "index.loading": "読み込み中…",
    "index.empty": "該当するシナリオはありません。",
    "index.error": "シナリオ一覧を読み込めませんでした",
    "index.count": "{n} 件",
    "index.count1": "{n} 件",
    "index.other": "その他 (論文)",
    "index.chapters": "章",
    "index.bode": "ボード線図",
  },
  en: {
    "index.heading": "Scenarios",
    "index.intro": "Pick a lecture figure to open its simulation, move the parameters and compare with the lecture's response.",
    "index.filter": "Filter (figure number or title)",
    "index.loading": "Loading…",
    "index.empty": "No scenario matches.",
    "index.error": "Could not load the scenario list",
    "index.count": "{n} scenarios",
    "index.count1": "{n} scenario",
    "index.other": "Other (papers)",
    "index.chapters": "Chapters",
    "index.bode": "Bode plot",
  },
};
