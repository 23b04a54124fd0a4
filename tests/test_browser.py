"""The explorer and the HTML reports in a real browser: headless Chromium driven by Playwright (tests/headless.py).

The explorer's test starts ``trackride explore`` as a user would and reads its five views (time trace,
spectrum, power curve, arm angles, track forces) from the page: the data Bokeh holds in the browser, and
pixels of each view that are not the figure's grey and white. It moves the speed slider with the keyboard,
waits for the driver's RMS to change and checks the shown number against :func:`trackride.simulate` run here
with the same inputs, and that every view was drawn again from the new run (the time trace at most 2000
points that keep the record's extremes); it pushes the charge pressure out of range and checks the one-line
error and the kept views; it saves the setup and checks that the file runs to the same number; it resets the
parameters, switches the model and the track model, and loads a vehicle, each checked against simulate.
The report's test opens the ``report.html`` of a ``trackride reproduce`` run from disk, checks that every
figure is drawn with its data, and that the page asks for nothing but itself and ``data:`` URLs.

With TRACKRIDE_SCREENSHOTS=1 the same tests write docs/img/explore.png and
docs/img/report.png (the README's pictures).
"""

import io
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import headless  # noqa: E402

import trackride as tr  # noqa: E402

pytestmark = pytest.mark.skipif(headless.missing() is not None, reason=str(headless.missing()))

#: The explorer's defaults for a station (trackride.apps.explore.session.Explorer): the physical options.
EXPLORER_RUN = dict(terrain="rms-course-2in", duration_s=20.0, start_m=100.0, model="exact", contact="unilateral",
                    lever="mechanism", gravity=True)
#: The explorer's views, by the start of their titles (trackride.apps.explore.app), in the page's order.
VIEWS = {"time": "Driver's vertical acceleration", "spectrum": "PSD of the driver's acceleration",
         "power": "Absorbed power against speed", "arms": "Arm angles", "tracks": "Track forces"}
#: At most this many points a time view (docs/explore.md).
VIEW_POINTS = 2000
#: Coloured pixels above which a figure counts as drawn (drawn_pixels).
DRAWN_PIXELS = 1000

#: Every Bokeh figure of the page, as BokehJS holds it: its title and each renderer's glyph and data columns
#: (typed arrays and the lists of a multi-line as plain lists).
_BOKEH_FIGURES = """() => {
  const plain = (v) => (v != null && typeof v === "object" && typeof v.length === "number")
      ? Array.from(v, plain) : (typeof v === "number" && !Number.isFinite(v) ? null : v);
  const out = [];
  for (const doc of Bokeh.documents) {
    for (const m of doc.all_models) {
      if (m.constructor.__name__ !== "Figure") continue;
      out.push({title: m.title ? m.title.text : "", renderers: m.renderers.filter(r => r.data_source).map(r => {
        const data = {};
        for (const [k, v] of Object.entries(r.data_source.data)) data[k] = plain(v);
        return {glyph: r.glyph.constructor.__name__, data: data};
      })});
    }
  }
  return out;
}"""


def bokeh_figures(page):
    return page.evaluate(_BOKEH_FIGURES)


def drawn_pixels(png: bytes) -> int:
    """Pixels of a screenshot in colour (max - min of RGB above 60): Bokeh draws its frame, grid, axes, text and
    toolbar in greys, so these are the glyphs. Measured: 312-376 in a figure whose line is not drawn (its toolbar's
    logo and legend swatches), 1881 (the explorer's spectrum) to 10315 (its track forces) and 5920-9905 (the
    report's figures) where it is; a view counts as drawn above DRAWN_PIXELS."""
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    return int(((rgb.max(axis=2) - rgb.min(axis=2)) > 60).sum())


def explorer_views(page):
    """{view: [renderer: {"glyph", "data"}]} of the explorer's five views, read from the browser, and the
    coloured pixels of each (their figures' boxes in the page's order)."""
    views = {}
    for fig in bokeh_figures(page):
        key = next((k for k, prefix in VIEWS.items() if fig["title"].startswith(prefix)), None)
        assert key is not None and key not in views, fig["title"]
        views[key] = fig["renderers"]
    assert list(views) == list(VIEWS)
    boxes = []
    canvases = page.locator("canvas")
    for i in range(canvases.count()):
        box = canvases.nth(i).bounding_box()
        if box and box["height"] >= 200 and (box["x"], box["y"]) not in [(b["x"], b["y"]) for b in boxes]:
            boxes.append(box)  # each figure has a few stacked canvases; the legend glyphs are small ones
    assert len(boxes) == len(VIEWS)
    pixels = {k: drawn_pixels(page.screenshot(clip=box, full_page=True)) for k, box in zip(VIEWS, boxes)}
    return views, pixels


def _glyph(view, glyph):
    """The data of the first renderer of ``glyph`` in a view."""
    return next(r["data"] for r in view if r["glyph"] == glyph)


def check_views(views, pixels, result, labels):
    """Each view holds the run's data and is drawn: the time trace decimated to at most VIEW_POINTS points that keep
    the record's extremes, the spectrum, the power curve, one arm and one track-force line per station (their
    extremes the record's), and each view's glyphs on screen."""
    acc = "driver_acceleration_mps2" if labels != [""] else "bounce_acceleration_mps2"
    t, a = (np.array(v, dtype=float) for v in (_glyph(views["time"], "Line")[k] for k in ("t", "a")))
    assert 500 <= t.size <= VIEW_POINTS < result["time_s"].size and np.all(np.diff(t) >= 0)
    assert a.max() == pytest.approx(np.max(result[acc]), rel=1e-12)
    assert a.min() == pytest.approx(np.min(result[acc]), rel=1e-12)
    spec = _glyph(views["spectrum"], "Line")
    assert len(spec["f"]) > 50 and np.all(np.array(spec["psd"], dtype=float) > 0)
    power = _glyph(views["power"], "Line")
    assert len(power["v"]) >= 5 and np.all(np.array(power["p"], dtype=float) > 0)
    for view, signal, scale in (("arms", "arm_angle_from_rebound_rad", math.degrees(1.0)), ("tracks", "track_force_n", 1e-3)):
        lines = _glyph(views[view], "MultiLine")
        assert len(lines["ys"]) == len(labels), view
        for ys, lab in zip(lines["ys"], labels):
            record = result[f"{lab}_{signal}" if lab else signal] * scale
            assert 0 < len(ys) <= VIEW_POINTS and max(ys) == pytest.approx(np.max(record), rel=1e-9), (view, lab)
    for key, n in pixels.items():
        assert n > DRAWN_PIXELS, f"the {key} view shows {n} coloured pixels: not drawn"


def _run(plant, speed_kmh, **changes):
    return tr.simulate(plant, EXPLORER_RUN["terrain"], speed_kmh=speed_kmh,
                       **{k: v for k, v in {**EXPLORER_RUN, **changes}.items() if k != "terrain"})


def _driver_rms(result):
    s = result.summary
    return s["driver_rms_acceleration_mps2" if "driver_rms_acceleration_mps2" in s else "rms_acceleration_mps2"]


def test_explorer_slider_error_and_save(tmp_path):
    from playwright.sync_api import expect

    with headless.explorer_server("--station", "representative-mbt") as (url, server), headless.browser() as ctx:
        page = ctx.new_page()
        console = headless.Console(page)
        page.goto(url)
        rms = page.locator("#driver-rms")
        summary = page.locator("#summary")

        def runs():
            return int(summary.get_attribute("data-run"))

        def after(action, *more):
            """Do ``action`` and wait for the page's next run (each input change is one run)."""
            n = runs()
            action(*more)
            expect(summary).to_have_attribute("data-run", str(n + 1), timeout=60_000)

        expect(rms).to_be_visible(timeout=120_000)
        expect(summary).to_have_attribute("data-speed-kmh", "20.0")
        at20 = _run("representative-mbt", 20.0)
        first = float(rms.inner_text())
        assert math.isclose(first, _driver_rms(at20), rel_tol=1e-4)
        views20, pixels = explorer_views(page)
        check_views(views20, pixels, at20, [""])

        # the speed slider, by keyboard as a user may: 3 steps of 1 km/h
        handle = page.locator(".speed-slider .noUi-handle")
        handle.focus()
        for _ in range(3):
            handle.press("ArrowRight")
        expect(summary).to_have_attribute("data-speed-kmh", "23.0", timeout=60_000)
        expect(rms).not_to_have_text(f"{first:.6g}")
        shown = float(rms.inner_text())
        at23 = _run("representative-mbt", 23.0)
        assert shown != first
        assert math.isclose(shown, _driver_rms(at23), rel_tol=1e-4)
        views23, pixels = explorer_views(page)
        check_views(views23, pixels, at23, [""])
        for key in ("time", "spectrum", "arms", "tracks"):  # every view of the run drawn again from the new one
            assert views23[key] != views20[key], f"the {key} view was not updated"
        assert views23["power"] == views20["power"]  # the curve is of the plant, not of the speed
        if headless.SCREENSHOTS:
            page.screenshot(path=str(headless.IMG / "explore.png"), full_page=True)

        # an infeasible charge pressure (the top of its slider, 2.5 x the preset's: the station rests on its
        # rebound stop): the one-line error, the last good result kept, the server alive
        p_handle = page.locator(".slider-charging_pressure_pa .noUi-handle")
        p_handle.focus()
        p_handle.press("End")
        error = page.locator("#error")
        expect(error).to_be_visible(timeout=60_000)
        assert "charging_pressure_pa" in error.inner_text() and "rebound stop" in error.inner_text()
        assert float(rms.inner_text()) == shown
        assert explorer_views(page)[0] == views23  # the views keep the last good result
        assert server.poll() is None
        p_handle.press("Home")  # back to a feasible pressure (0.25 x): the error goes, the views recompute
        expect(error).to_have_count(0, timeout=60_000)
        assert float(rms.inner_text()) != shown
        soft = explorer_views(page)[0]
        assert soft["power"] != views23["power"] and soft["time"] != views23["time"]

        # save: the file runs to the number shown
        with page.expect_download() as download:
            page.locator(".save-setup").get_by_text("Save setup").click()
        saved = tmp_path / "setup.toml"
        download.value.save_as(saved)
        st = tr.load_station(saved)
        assert st.charging_pressure_pa == pytest.approx(0.25 * 11.4e6)
        assert math.isclose(float(rms.inner_text()), _driver_rms(_run(saved, 23.0)), rel_tol=1e-4)

        # Reset parameters: the plant as loaded, its slider and its views again
        after(page.locator(".reset").get_by_text("Reset parameters").click)
        assert float(rms.inner_text()) == shown
        assert float(page.locator(".slider-charging_pressure_pa .noUi-handle").get_attribute("aria-valuenow")) == \
            pytest.approx(11.4)
        assert explorer_views(page)[0] == views23

        # the model and the track model: each run is simulate's with that option
        selects = page.locator("select")
        model = selects.filter(has=page.locator("option[value='state-space']"))
        after(model.select_option, "state-space")
        assert math.isclose(float(rms.inner_text()), _driver_rms(_run("representative-mbt", 23.0, model="state-space")),
                            rel_tol=1e-4)
        track = selects.filter(has=page.locator("option[value='wheel']"))
        after(track.select_option, "wheel")
        options = dict(model="state-space", track_model="wheel")
        assert math.isclose(float(rms.inner_text()), _driver_rms(_run("representative-mbt", 23.0, **options)),
                            rel_tol=1e-4)

        # a vehicle: the driver's seat, one arm and one track-force line per station, each drawn
        vehicle = "representative-mbt-vehicle"
        after(selects.filter(has=page.locator(f"option[value='{vehicle}']")).select_option, vehicle)
        result = _run(vehicle, 23.0, geometry="as-built", **options)  # a vehicle with cg_height_m rides as built
        assert math.isclose(float(rms.inner_text()), _driver_rms(result), rel_tol=1e-4)
        views, pixels = explorer_views(page)
        assert views["time"] != views23["time"]
        check_views(views, pixels, result, [p.label for p in tr.load_vehicle(vehicle).stations])
        assert "Driver's vertical acceleration (driver's seat)" in [f["title"] for f in bokeh_figures(page)]
        assert console.errors == []


def check_report_page(ctx, report, screenshot=None):
    """Open a report.html from disk: every image drawn with a size; every interactive figure drawn with its data
    (BokehJS's data sources in the page, and coloured pixels on screen); no console error; nothing asked for but
    the page's own file and data: URLs (docs/explore.md: it loads nothing from the network or the disk; any other
    request is recorded and refused). Returns the page's text and its number of interactive figures."""
    page = ctx.new_page()
    console = headless.Console(page)
    own = Path(report).resolve().as_uri()
    asked = []

    def route(r):
        asked.append(r.request.url)
        return r.continue_() if r.request.url == own or r.request.url.startswith("data:") else r.abort()

    page.route("**/*", route)
    page.goto(own)
    page.wait_for_load_state("load")
    images = page.locator("img")
    assert images.count() > 0
    for i in range(images.count()):
        ok, width, height = images.nth(i).evaluate(
            "e => [e.complete, e.naturalWidth, e.getBoundingClientRect().height]")
        assert ok and width > 0 and height > 0, f"image {i} of {report} not drawn"
    figures = page.locator("figure.interactive")
    for i in range(figures.count()):
        figure = figures.nth(i)
        figure.locator("canvas").first.wait_for(timeout=30_000)
        figure.scroll_into_view_if_needed()
        n = drawn_pixels(figure.screenshot())
        assert n > DRAWN_PIXELS, f"interactive figure {i} of {report} shows {n} coloured pixels: not drawn"
    if figures.count():
        data = [fig for fig in bokeh_figures(page)
                if any(len(next(iter(r["data"].values()), [])) > 1 for r in fig["renderers"])]
        assert len(data) == figures.count(), [fig["title"] for fig in bokeh_figures(page)]
    assert [u for u in asked if u != own and not u.startswith("data:")] == []
    assert console.errors == []
    if screenshot:
        page.screenshot(path=str(headless.IMG / f"{screenshot}.png"))
        if figures.count():
            figures.first.scroll_into_view_if_needed()
            figures.first.screenshot(path=str(headless.IMG / f"{screenshot}_interactive.png"))
    return page.locator("body").inner_text(), figures.count()


def test_reproduce_report_html_is_self_contained(tmp_path):
    out = tmp_path / "reproduce"
    exe = Path(sys.executable).with_name("trackride")
    proc = subprocess.run([str(exe), "reproduce", "--out", str(out), "--model", "exact"], capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    with headless.browser() as ctx:
        text, n_interactive = check_report_page(ctx, out / "report.html", "report" if headless.SCREENSHOTS else None)
    assert n_interactive == 4  # acceleration and spectrum at each of the two speeds
    assert f"trackride version\t{tr.__version__}" in text and "representative-mbt" in text
    assert "Peak and RMS sprung-mass acceleration" in text


PNG_1PX = bytes.fromhex("89504e470d0a1a0a0000000d4948445200000001000000010806000000"
                        "1f15c4890000000d49444154789c63f8ffff3f0005fe02fea7d6a5a00000000049454e44ae426082")


@pytest.mark.parametrize("outside, asked", [
    ('<script src="https://cdn.example.org/lib.js"></script>', "cdn.example.org"),  # the network
    ('<link rel="stylesheet" href="style.css">', "style.css"),  # a file beside the page: the disk
])
def test_the_report_check_catches_an_outside_request(tmp_path, outside, asked):
    # the check above must fail on a page that fetches a script from elsewhere or a file beside it (refused, so
    # no traffic); its image is inline, as the reports' are
    import base64

    (tmp_path / "style.css").write_text("body { color: black; }")
    page = tmp_path / "report.html"
    page.write_text(f'<!DOCTYPE html><html><head>{outside}</head><body>'
                    f'<img src="data:image/png;base64,{base64.b64encode(PNG_1PX).decode()}"></body></html>')
    with headless.browser() as ctx, pytest.raises(AssertionError, match=asked.replace(".", r"\.")):
        check_report_page(ctx, page)
