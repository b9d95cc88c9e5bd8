"""Independent checks of an fspa job sheet (jobsheet.html).

usage: check_jobsheet.py PAGE (--sections id,id,... | --from-report) [--viewer] [--shot PNG] [--browser]

--from-report takes the expected sections from the report.json beside the page (the stages the
command ran or reused) and checks the 3D view when a simulation is among them.

Without a browser:
  - html5lib parses the page in strict mode (any parse error fails);
  - every <img> is a data URI that decodes: PNG through imageio, SVG as XML with an <svg> root;
  - nothing refers outside the page: no src/href other than data: and #anchors, no <link>,
    no url(...) or @import in the CSS, no external <script src>;
  - the page's <section id> list equals --sections, in order;
  - no "NaN" or "inf" appears in the text.
With --browser (headless Chromium at /usr/bin/chromium through Playwright):
  - the page loads from a file URL with no console error, no page error and no request that
    is not file: or data:;
  - a full-page screenshot is not blank (several grey levels, a large inked share);
  - with --viewer, the 3D view's canvas is drawn, and a mouse drag redraws it differently;
  - printed to PDF with the page's own @page size, every page is A4 (595 x 842 pt), and at
    the A4 content width (186 mm) nothing overflows sideways.
Prints one JSON line with what it measured.
"""
import argparse
import base64
import io
import json
import pathlib
import re
import sys
import xml.etree.ElementTree as ET

import html5lib
import imageio.v3 as iio
import numpy as np

A4_PT = (595.28, 841.89)
CONTENT_PX = round(186 / 25.4 * 96)


def static_checks(text, sections):
    parser = html5lib.HTMLParser(strict=True, namespaceHTMLElements=False)
    doc = parser.parse(text)
    images = doc.findall(".//img")
    decoded = {"png": 0, "svg": 0}
    for im in images:
        src = im.get("src", "")
        m = re.match(r"data:(image/png|image/svg\+xml);base64,(.*)$", src, re.S)
        assert m, f"an image is not an inline PNG/SVG data URI: {src[:60]}"
        raw = base64.b64decode(m.group(2), validate=True)
        if m.group(1) == "image/png":
            a = iio.imread(io.BytesIO(raw), extension=".png")
            assert a.ndim >= 2 and a.shape[0] > 0 and a.shape[1] > 0, "empty PNG"
            decoded["png"] += 1
        else:
            root = ET.fromstring(raw)
            assert root.tag.endswith("svg"), f"SVG root is {root.tag}"
            decoded["svg"] += 1
        assert im.get("alt"), "an image without alternative text"
    for el in doc.iter():
        for attr in ("src", "href"):
            v = el.get(attr)
            if v is not None and el.tag != "img":
                assert v.startswith("#") or v.startswith("data:"), f"<{el.tag} {attr}={v!r}> leaves the page"
    assert not doc.findall(".//link"), "a <link> element"
    for s in doc.findall(".//script"):
        assert s.get("src") is None, "an external script"
    for st in doc.findall(".//style"):
        css = st.text or ""
        assert "@import" not in css and "url(" not in css, "the CSS loads a resource"
    found = [s.get("id") for s in doc.findall(".//section")]
    assert found == sections, f"sections {found}, expected {sections}"
    body_text = "".join(doc.find(".//body").itertext())
    bad = re.findall(r"\b(NaN|inf|-inf)\b", body_text)
    assert not bad, f"non-finite numbers on the page: {bad[:5]}"
    return {"images": len(images), **decoded, "sections": found}


def browser_checks(page_path, viewer, shot):
    from playwright.sync_api import sync_playwright
    import pypdf

    url = page_path.resolve().as_uri()
    out = {}
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path="/usr/bin/chromium",
            args=["--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"],
        )
        page = browser.new_page(viewport={"width": 900, "height": 1200})
        errors, requests = [], []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("request", lambda r: requests.append(r.url))
        page.goto(url, wait_until="load")
        page.wait_for_timeout(300)
        outside = [u for u in requests if not (u.startswith("file:") or u.startswith("data:"))]
        assert not outside, f"network requests: {outside[:5]}"
        png = page.screenshot(full_page=True)
        if shot:
            pathlib.Path(shot).write_bytes(png)
        a = iio.imread(io.BytesIO(png), extension=".png")[..., :3].astype(float)
        grey = a.mean(axis=2)
        inked = float((grey < 200).mean())
        levels = len(np.unique((grey // 16).astype(int)))
        assert a.shape[0] > 500 and inked > 0.02 and levels > 6, f"blank screenshot: inked {inked:.3f}, levels {levels}"
        out.update(screenshot_px=[int(a.shape[1]), int(a.shape[0])], inked=round(inked, 3))
        if viewer:
            stats = """() => { const c = document.getElementById('fspa-view');
                const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                let n = 0, h = 0; for (let i = 0; i < d.length; i += 4) { if (d[i] < 200 || d[i+2] < 200) { n++; h = (h * 31 + d[i] + 7 * d[i+1] + 13 * d[i+2]) % 1000000007; } }
                return [n / (d.length / 4), h]; }"""
            before = page.evaluate(stats)
            assert before[0] > 0.02, f"the 3D view is empty ({before[0]:.3f} of the canvas drawn)"
            page.locator("#fspa-view").scroll_into_view_if_needed()
            box = page.locator("#fspa-view").bounding_box()
            page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
            page.mouse.down()
            page.mouse.move(box["x"] + box["width"] / 2 + 120, box["y"] + box["height"] / 2 + 40, steps=6)
            page.mouse.up()
            page.wait_for_timeout(200)
            after = page.evaluate(stats)
            assert after[0] > 0.02 and after[1] != before[1], "dragging did not rotate the 3D view"
            out.update(viewer_drawn=round(before[0], 3))
        page.emulate_media(media="print")
        page.set_viewport_size({"width": CONTENT_PX, "height": 1000})
        overflow = page.evaluate("() => document.documentElement.scrollWidth - document.documentElement.clientWidth")
        assert overflow <= 1, f"the printed page is {overflow} px wider than A4's content width"
        pdf = page.pdf(prefer_css_page_size=True, print_background=True)
        browser.close()
        assert not errors, f"console errors: {errors[:5]}"
    reader = pypdf.PdfReader(io.BytesIO(pdf))
    sizes = [(float(pg.mediabox.width), float(pg.mediabox.height)) for pg in reader.pages]
    for w, h in sizes:
        assert abs(w - A4_PT[0]) < 2 and abs(h - A4_PT[1]) < 2, f"a printed page is {w:.1f} x {h:.1f} pt, not A4"
    out.update(pdf_pages=len(sizes))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("page")
    ap.add_argument("--sections")
    ap.add_argument("--from-report", action="store_true")
    ap.add_argument("--viewer", action="store_true")
    ap.add_argument("--browser", action="store_true")
    ap.add_argument("--shot")
    a = ap.parse_args()
    page = pathlib.Path(a.page)
    text = page.read_text(encoding="utf-8")
    if a.from_report:
        stages = json.loads((page.parent / "report.json").read_text())["stages"]
        sections = ["design"]
        cam = stages.get("cam") or {}
        sections += [s for s, on in (("laser", "laser" in cam), ("press", "heatpress" in cam),
                                     ("embroidery", "embroidery" in stages), ("prediction", "simulate" in stages)) if on]
        if "verify" in stages and "simulate" not in stages:
            sections.append("verification")
        a.viewer = a.viewer or "simulate" in stages
    else:
        assert a.sections is not None, "give --sections or --from-report"
        sections = [s for s in a.sections.split(",") if s]
    res = static_checks(text, sections)
    res["bytes"] = len(text.encode())
    if a.browser:
        res.update(browser_checks(page, a.viewer, a.shot))
    print(json.dumps(res))


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"job sheet check failed: {e}", file=sys.stderr)
        sys.exit(1)
