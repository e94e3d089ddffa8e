"""strabo view and strabo scene --trajectory, tested in a real browser (headless Chromium).

A 20 deg abducting saccade of the right eye is written by `strabo saccade`, turned into a page by
`strabo view`, loaded from a file:// URL and photographed at its first and last frames
(build/viewer/saccade_start.png, saccade_end.png). Oracles:
- the picture is not blank (many colours, most pixels not the background);
- the limbus (drawn in pure magenta, a colour nothing else uses) is found where the CSV's
  quaternion puts it: the centroid of its pixels in the canvas lies within 10 px of the projection, through
  the page's own camera, of the limbus centre R_HG(q)·(0, sqrt(R^2 - r^2), 0) (the ring is
  ~140 px across and seen obliquely, and the corneal bulge hides part of its far side, which
  shifts the centroid by up to ~8 px; a frame's error of 1 deg moves it ~3 px); and it
  moved between the frames in the projected direction of the head's +x (abduction of a right eye).
"""
import json
import os
import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from headless import Browser, chromium_path

MODEL = "models/normal_idealized.urdf"
EXE = os.environ.get("STRABO_EXE", "build/strabo")
OUT = Path(os.environ.get("STRABO_BUILD_DIR", "build")) / "viewer"


def cli(*args, check=True):
    r = subprocess.run([EXE, *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"strabo {' '.join(args)} exited {r.returncode}: {r.stderr}")
    return r


@pytest.fixture(scope="module")
def saccade():
    OUT.mkdir(parents=True, exist_ok=True)
    csv = OUT / "saccade.csv"
    cli("saccade", MODEL, "--from", "0,0", "--to", "20,0", "--out", str(csv), "--summary", str(OUT / "saccade.json"))
    return csv


@pytest.fixture(scope="module")
def page(saccade):
    hess = OUT / "hess.json"
    cli("hess", MODEL, "--palsy", "SO=0", "--out", str(hess))
    html = OUT / "saccade.html"
    cli("view", MODEL, "--trajectory", str(saccade), "--hess", str(hess), "--out", str(html))
    return html


@pytest.fixture(scope="module")
def browser():
    if not chromium_path():
        pytest.fail("chromium is not installed (scripts/setup installs it)")
    b = Browser(1280, 800)
    yield b
    b.close()


def read_png(path):
    import matplotlib.image
    img = matplotlib.image.imread(str(path))  # float 0..1, HxWx(3|4)
    return (img[:, :, :3] * 255).round().astype(int)


def limbus_pixels(img, rect):
    """Magenta pixels inside the canvas (the side panel's legend has a magenta swatch too)."""
    left, top, width, height = (int(round(v)) for v in rect)
    sub = img[top:top + height, left:left + width]
    r, g, b = sub[:, :, 0], sub[:, :, 1], sub[:, :, 2]
    ys, xs = np.nonzero((r > 200) & (b > 200) & (g < 90))
    return xs + left, ys + top


def test_page_is_self_contained(page):
    text = page.read_text()
    assert 'data-strabo-ready="false"' in text
    assert not re.search(r"""(src|href)\s*=\s*["']https?:""", text), "the page must not load anything from the network"
    assert "import(" not in text.split('id="strabo-data"')[0]


def test_saccade_in_browser(page, saccade, browser):
    # Frames and quaternions straight from the CSV (the oracle for where the limbus must be).
    rows = np.genfromtxt(saccade, delimiter=",", names=True)
    ready_s = browser.open(page.resolve().as_uri())
    count = browser.evaluate("strabo.frameCount")
    assert count == len(rows) == int(browser.evaluate("document.body.dataset.frameCount"))
    assert browser.evaluate("document.body.dataset.straboError") is None
    w, h = browser.evaluate("[strabo.renderer.domElement.width, strabo.renderer.domElement.height]")
    R, rho = browser.evaluate("[%s.globe_radius_mm, %s.limbus_radius_mm]" % (("JSON.parse(document.getElementById('strabo-data').textContent)",) * 2))
    shots = {}
    for name, k in (("start", 0), ("end", count - 1)):
        browser.evaluate(f"strabo.setFrame({k})")
        assert browser.evaluate("strabo.frame") == k
        path = OUT / f"saccade_{name}.png"
        browser.screenshot(path)
        img = read_png(path)
        # Not blank: the background is one colour; the scene covers a good part of the canvas.
        background = img[2, img.shape[1] // 2 - 200]
        not_bg = np.any(np.abs(img - background) > 12, axis=2).mean()
        colours = len(np.unique(img.reshape(-1, 3) // 8, axis=0))
        assert not_bg > 0.08, f"{name}: only {not_bg:.1%} of the picture differs from the background"
        assert colours > 200, f"{name}: only {colours} colours"
        # canvas pixels -> screenshot pixels (the canvas fills #scene, at the page's left top)
        rect = browser.evaluate("(() => { const r = strabo.renderer.domElement.getBoundingClientRect();"
                                " return [r.left, r.top, r.width, r.height]; })()")
        xs, ys = limbus_pixels(img, rect)
        assert len(xs) > 100, f"{name}: limbus not visible ({len(xs)} magenta pixels)"
        # Expected position: the limbus centre turned by the CSV's quaternion, through the camera.
        qw, qx, qy, qz = (rows[c][k] for c in ("qw", "qx", "qy", "qz"))
        Rm = np.array([[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
                       [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
                       [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]])
        centre = Rm @ np.array([0, np.sqrt(R * R - rho * rho), 0])
        P = np.array(browser.evaluate("strabo.camera.projectionMatrix.elements")).reshape(4, 4).T
        V = np.array(browser.evaluate("strabo.camera.matrixWorldInverse.elements")).reshape(4, 4).T

        def project(p):
            c = P @ V @ np.append(p, 1.0)
            ndc = c[:3] / c[3]
            return np.array([rect[0] + (ndc[0] + 1) / 2 * rect[2], rect[1] + (1 - ndc[1]) / 2 * rect[3]])

        expected = project(centre)
        found = np.array([xs.mean(), ys.mean()])
        assert np.linalg.norm(found - expected) < 10, f"{name}: limbus at {found}, expected {expected}"
        shots[name] = (found, project)
    moved = shots["end"][0] - shots["start"][0]
    project = shots["end"][1]
    abduction = project(np.array([5.0, 12.0, 0])) - project(np.array([0.0, 12.0, 0]))  # +x on screen
    assert np.linalg.norm(moved) > 15, f"the limbus moved only {moved} px in a 20 deg saccade"
    assert moved @ abduction > 0.8 * np.linalg.norm(moved) * np.linalg.norm(abduction), \
        f"the limbus moved {moved}, not along +x on screen ({abduction})"
    page_ms = browser.evaluate("document.body.dataset.readyMs")
    print(f"ready after {ready_s:.2f} s (navigation to data-strabo-ready; {page_ms} ms by the page's clock), {count} frames, "
          f"page {os.path.getsize(page) / 1e6:.2f} MB, canvas {w}x{h}")


def test_hess_panel_and_playback(page, browser):
    browser.open(page.resolve().as_uri() + "#t=0.05")
    assert browser.evaluate("document.getElementById('hess-section').style.display") == ""
    assert browser.evaluate("document.querySelectorAll('#hess svg circle').length") == 18  # 9 targets + 9 positions
    k = browser.evaluate("strabo.frame")
    t = browser.evaluate(f"JSON.parse(document.getElementById('strabo-data').textContent).t_s[{k}]")
    assert abs(t - 0.05) < 0.0015  # #t= selects the frame at that time
    browser.evaluate("strabo.play()")
    import time
    t0 = time.monotonic()
    while browser.evaluate("strabo.frame") == k and time.monotonic() - t0 < 10:
        time.sleep(0.1)
    assert browser.evaluate("strabo.frame") > k  # playing advances the frames
    browser.evaluate("strabo.pause()")
    assert "t = " in browser.evaluate("document.getElementById('readout').textContent")
    browser.evaluate("location.hash = 'frame=7'")
    t0 = time.monotonic()
    while browser.evaluate("strabo.frame") != 7 and time.monotonic() - t0 < 10:
        time.sleep(0.1)
    assert browser.evaluate("strabo.frame") == 7  # a changed #frame= selects that frame


def test_single_gaze_page(browser):
    html = OUT / "gaze.html"
    cli("view", MODEL, "--gaze", "-15,10", "--out", str(html))
    ready_s = browser.open(html.resolve().as_uri())
    print(f"single-gaze page ready after {ready_s:.2f} s")
    assert browser.evaluate("strabo.frameCount") == 1
    g = browser.evaluate("JSON.parse(document.getElementById('strabo-data').textContent).gaze[0]")
    assert abs(g[0] + 15) < 0.05 and abs(g[1] - 10) < 0.05


@pytest.mark.parametrize("content,needle", [
    ("t_s,qw,qx,qy\n0,1,0,0\n", "no qz column"),
    ("t_s,qw,qx,qy,qz\n0,2,0,0,0\n", "not a unit quaternion"),
    ("t_s,qw,qx,qy,qz,a_XX\n0,1,0,0,0,0.1\n", "names no strand"),
    ("t_s,qw,qx,qy,qz\n", "no data rows"),
    ("t_s,qw,qx,qy,qz\n0,1,0,0,0\n0,1,0,0,0\n", "must increase"),
    ("t_s,qw,qx,qy,qz\n0,1,0,zero,0\n", ""),
])
def test_invalid_trajectory(tmp_path, content, needle):
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    out = tmp_path / "v.html"
    r = cli("view", MODEL, "--trajectory", str(bad), "--out", str(out), check=False)
    assert r.returncode == 1 and "bad.csv" in r.stderr and needle in r.stderr, r.stderr
    assert not out.exists()


@pytest.mark.parametrize("content,needle", [
    ("{not json", "bad.json"),
    ("[1, 2]", "top level is not an object"),
    ('{"points": []}', "no 'points' array"),
    ('{"range_deg": 20, "fixing_eye": "left", "points": [1, 2, 3]}', "square grid"),
])
def test_invalid_hess(tmp_path, content, needle):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    out = tmp_path / "v.html"
    r = cli("view", MODEL, "--hess", str(bad), "--out", str(out), check=False)
    assert r.returncode == 1 and needle in r.stderr, r.stderr
    assert not out.exists()


def test_hess_missing_field(tmp_path):
    good = json.loads((OUT / "hess.json").read_text()) if (OUT / "hess.json").exists() else None
    if good is None:
        cli("hess", MODEL, "--out", str(tmp_path / "h.json"))
        good = json.loads((tmp_path / "h.json").read_text())
    del good["points"][3]["deviation"]["vertical_pd"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(good))
    r = cli("view", MODEL, "--hess", str(bad), "--out", str(tmp_path / "v.html"), check=False)
    assert r.returncode == 1 and "points[3].deviation.vertical_pd" in r.stderr, r.stderr


def test_scene_trajectory_pvd(saccade, tmp_path):
    pvd = tmp_path / "sac.pvd"
    cli("scene", MODEL, "--trajectory", str(saccade), "--max-frames", "5", "--out", str(pvd))
    root = ET.parse(pvd).getroot()
    sets = root.findall("./Collection/DataSet")
    assert len(sets) == 5
    times = [float(d.get("timestep")) for d in sets]
    rows = np.genfromtxt(saccade, delimiter=",", names=True)
    assert times[0] == pytest.approx(rows["t_s"][0]) and times[-1] == pytest.approx(rows["t_s"][-1])
    first, last = (tmp_path / sets[0].get("file"), tmp_path / sets[-1].get("file"))
    labels = {}
    for f in (first, last):
        text = f.read_text()
        names = dict(m.split("=") for m in text.split("part: index into the parts:")[1].split("-->")[0].split())
        vtk = ET.fromstring(text[text.index("<VTKFile"):])
        arrays = {a.get("Name"): a for a in vtk.iter("DataArray")}
        part = np.array(arrays["part"].text.split(), dtype=int)
        label = np.array(arrays["label"].text.split(), dtype=int)
        pts = np.array(arrays[None].text.split() if None in arrays else [], dtype=float).reshape(-1, 3)
        assert len(part) == len(label) == len(pts)
        limbus = [int(i) for i, n in names.items() if n == "limbus"][0]
        assert set(label[part == limbus]) == {40}
        labels[f] = pts[part == limbus].mean(axis=0)
        assert {"globe", "LR", "pulley_LR", "trochlea"} <= set(names.values()) or \
               {"globe", "LR_GL", "pulley_LR", "trochlea"} <= set(names.values())
    # the limbus centre moved towards +x (abduction of the right eye) by about R sin 20 deg
    shift = labels[last] - labels[first]
    assert shift[0] > 3.0 and abs(shift[2]) < 1.0, shift


def test_scene_obj_groups(tmp_path):
    obj = tmp_path / "s.obj"
    cli("scene", MODEL, "--gaze", "10,5", "--out", str(obj))
    groups = [l.split()[1] for l in obj.read_text().splitlines() if l.startswith("g ")]
    assert groups[:2] == ["globe", "limbus"] and "pulley_LR" in groups and "trochlea" in groups
    r = cli("scene", MODEL, "--trajectory", "x.csv", "--out", str(tmp_path / "s.vtp"), check=False)
    assert r.returncode == 2 and ".pvd" in r.stderr  # a wrong extension: a usage error
