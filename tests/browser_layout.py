"""Layout checks every page's browser test uses: phones and desktops, ja and en.

``VIEWPORTS`` are the two screens the lab has (a 390×844 phone, a 1440×900 desktop);
:func:`open_page` opens a path at one of them in one language; :func:`no_horizontal_overflow`
and :func:`pressable` are what "works on a phone" means in a test: nothing wider than the
screen, and a control can be scrolled to and is the element a finger would hit (not
covered by another).
"""

from __future__ import annotations

from typing import Any

VIEWPORTS: dict[str, dict[str, int]] = {
    "phone": {"width": 390, "height": 844},
    "desktop": {"width": 1440, "height": 900},
}
LANGS = ("ja", "en")
STORAGE_KEY = "controlLab.lang"  # frontend/i18n.js


def open_page(browser: Any, base: str, path: str, screen: str, lang: str) -> Any:
    """A new page at ``screen`` in ``lang`` on ``base + path``, JS errors recorded.

    The caller closes ``page.context``.
    """
    context = browser.new_context(viewport=VIEWPORTS[screen], locale="ja-JP",
                                  device_scale_factor=1,
                                  is_mobile=screen == "phone", has_touch=screen == "phone")
    context.add_init_script(f"try {{ localStorage.setItem({STORAGE_KEY!r}, {lang!r}); }}"
                            " catch (e) {}")
    page = context.new_page()
    page.js_errors = []
    page.on("console", lambda m: page.js_errors.append(f"console.{m.type}: {m.text}")
            if m.type == "error" else None)
    page.on("pageerror", lambda e: page.js_errors.append(f"pageerror: {e}"))
    page.goto(base + path)
    return page


def no_horizontal_overflow(page: Any) -> list[str]:
    """Elements wider than the viewport or sticking out of it (empty list: none).

    The document itself must not scroll sideways; elements inside a container that
    scrolls horizontally on purpose (``overflow-x: auto``, e.g. a wide table) are fine, and
    so is what an ``<svg>`` draws outside its box (it is clipped; the ``<svg>`` is checked).
    """
    return page.evaluate("""() => {
      const W = document.documentElement.clientWidth;
      const out = [];
      if (document.documentElement.scrollWidth > W + 1)
        out.push(`document scrollWidth ${document.documentElement.scrollWidth} > ${W}`);
      const scrolls = (el) => {
        for (let p = el.parentElement; p; p = p.parentElement) {
          const s = getComputedStyle(p);
          if (/(auto|scroll)/.test(s.overflowX) && p.scrollWidth > p.clientWidth) return true;
        }
        return false;
      };
      for (const el of document.body.querySelectorAll("*")) {
        // an <svg> clips what it draws to its own box (plotly's clipped traces, KaTeX's
        // 400em-wide glyph paths): its box is what is checked, not what is inside
        if (el.ownerSVGElement) continue;
        // KaTeX's MathML copy for screen readers is clipped to nothing (what shows is .katex-html)
        if (el.closest(".katex-mathml")) continue;
        const r = el.getBoundingClientRect();
        if (!r.width || getComputedStyle(el).visibility === "hidden") continue;
        // wholly off-screen on purpose (plotly's measuring svg at x = -10000): no scroll
        if (r.right <= 0 || r.left >= W) continue;
        if ((r.right > W + 1 || r.left < -1) && !scrolls(el)) {
          out.push(`${el.tagName.toLowerCase()}${el.id ? "#" + el.id : ""}` +
                   `${el.className && typeof el.className === "string" ? "." +
                     el.className.trim().split(/\\s+/).join(".") : ""} ` +
                   `[${Math.round(r.left)}, ${Math.round(r.right)}]`);
        }
        if (out.length > 20) break;
      }
      return out;
    }""")


def pressable(page: Any, selector: str) -> str | None:
    """None if the element can be scrolled into view and is what a tap at its centre hits;
    else why not."""
    loc = page.locator(selector).first
    if loc.count() == 0:
        return f"{selector}: not found"
    loc.scroll_into_view_if_needed()
    return loc.evaluate("""(el) => {
      const r = el.getBoundingClientRect();
      if (!r.width || !r.height) return "zero size";
      const x = r.left + r.width / 2, y = r.top + r.height / 2;
      if (x < 0 || y < 0 || x > innerWidth || y > innerHeight) return "outside the viewport";
      const hit = document.elementFromPoint(x, y);
      if (!hit) return "nothing at its centre";
      if (hit === el || el.contains(hit)) return null;
      return `covered by ${hit.tagName.toLowerCase()}${hit.id ? "#" + hit.id : ""}` +
             `${typeof hit.className === "string" && hit.className ? "." + hit.className : ""}`;
    }""")


# a link or button of the top bar two lines high or narrower than two letters: squashed
_TOPBAR_JS = """() => {
  const out = [];
  for (const el of document.querySelectorAll('.topbar a, .topbar button')) {
    const r = el.getBoundingClientRect();
    if (!r.width) continue;
    const fs = parseFloat(getComputedStyle(el).fontSize);
    const text = el.textContent.trim();
    if (r.height > 2.4 * fs) out.push(`${text} is ${Math.round(r.height)} px high`);
    if (r.width < 1.5 * fs && text.length > 1) {
      out.push(`${text} is ${Math.round(r.width)} px wide`);
    }
  }
  return out;
}"""


def topbar_squashed(page: Any) -> list[str]:
    """Top-bar links and buttons broken over lines or squeezed below two letters."""
    return page.evaluate(_TOPBAR_JS)


# ---------------------------------------------------------------- scenario pages

# how much of the first plot is on screen and not covered (at its centre row): the part
# inside the viewport and inside the plots' own scroll box (on a phone the plot panel
# scrolls on its own below the top bar)
PLOT_VISIBLE_JS = """() => {
  const el = document.querySelector('[data-testid=plots] .plot');
  const r = el.getBoundingClientRect();
  const box = el.closest('.plots-scroll')?.getBoundingClientRect();
  const top = Math.max(r.top, 0, box ? box.top : 0);
  const bottom = Math.min(r.bottom, innerHeight, box ? box.bottom : innerHeight);
  const frac = Math.max(0, bottom - top) / r.height;
  const y = (top + bottom) / 2, x = r.left + r.width / 2;
  const hit = document.elementFromPoint(x, y);
  const covered = !(hit && (el.contains(hit) || hit === el));
  const by = covered && hit ? `${hit.tagName.toLowerCase()}${hit.id ? '#' + hit.id : ''}`
    + `${typeof hit.className === 'string' && hit.className ? '.' + hit.className : ''}` : '';
  return { frac, covered, by, plot: el.dataset.testid };
}"""

TOOLBAR_JS = """() => ({
  modebar: document.querySelectorAll('.modebar-btn, .modebar').length,
  share: [...document.querySelectorAll('[data-title], [title]')].filter((e) =>
    /share|cloud|chart studio/i.test(e.getAttribute('data-title') || e.getAttribute('title') || ''))
    .length,
  plotlyLegends: document.querySelectorAll('#plots .legend').length,
})"""


def plot_hidden(page: Any, slider_sel: str) -> str | None:
    """Why the first plot is not in view (under 60 % shown, or covered) with the slider
    ``slider_sel`` brought to a finger; None if it is."""
    vis = page.evaluate(PLOT_VISIBLE_JS)
    if vis["frac"] < 0.6 or vis["covered"]:
        return (f"{slider_sel}: {vis['plot']} {round(100 * vis['frac'])} % in view, "
                f"covered={vis['covered']} {vis['by']}")
    return None


DRAWN_JS = ("() => [...document.querySelectorAll('.js-plotly-plot')]"
            ".map((d) => (d.data || []).length).reduce((a, b) => a + b, 0)")


def scenario_layout_problems(page: Any) -> list[str]:
    """What is wrong with the scenario page shown (its first run ready), one line each: no
    trace drawn, wider than the screen, the language button or the first and the last
    slider not pressable, the top bar squashed, plotly's toolbar or legend shown, the
    output plot out of view beside a slider. The page is scrolled back to the top."""
    out: list[str] = []
    if page.evaluate(DRAWN_JS) == 0:
        out.append("no traces drawn")
    over = no_horizontal_overflow(page)
    if over:
        out.append(f"overflow {over[:4]}")
    why = pressable(page, "[data-testid=lang-toggle]")
    if why:
        out.append(f"language button {why}")
    bar = topbar_squashed(page)
    if bar:
        out.append(f"top bar {bar}")
    tb = page.evaluate(TOOLBAR_JS)
    if tb["modebar"] or tb["share"] or tb["plotlyLegends"]:
        out.append(f"plotly toolbar/legend {tb}")
    sliders = page.locator("input[type=range][data-testid^=slider-]")
    n = sliders.count()
    for k in sorted({0, n - 1}) if n else []:
        sel = f"[data-testid='{sliders.nth(k).get_attribute('data-testid')}']"
        why = pressable(page, sel)  # scrolls it to a finger
        why = f"{sel}: {why}" if why else plot_hidden(page, sel)
        if why:
            out.append(why)
    page.evaluate("() => window.scrollTo(0, 0)")
    return out
