"""The HTML report: self-contained, every figure embedded, and sound in a real browser.

The browser test opens the report of a real reproduction in headless Chromium (Debian's
``chromium``, installed by ``.ci/run``). A probe script inserted into a copy of the page
records script and resource errors and counts the images that decoded; a screenshot must not
be blank. A copy with one corrupted figure checks that the probe does fail.
"""

from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from compliant.errors import ReportInputError
from compliant.report import write_report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
REQUIRE_BROWSER = os.environ.get("COMPLIANT_REQUIRE_BROWSER") == "1"

PROBE = """<script>
window.__errors = [];
window.addEventListener('error', e => window.__errors.push('error: ' + (e.message ||
  (e.target && (e.target.src || e.target.href) || '').slice(0, 60) || 'resource')), true);
for (const level of ['error', 'warn']) {
  const orig = console[level];
  console[level] = (...a) => { window.__errors.push(level + ': ' + a.join(' ')); orig(...a); };
}
window.addEventListener('load', () => {
  const imgs = [...document.images];
  const ok = imgs.filter(i => i.complete && i.naturalWidth > 0 && i.naturalHeight > 0).length;
  const out = document.createElement('pre'); out.id = '__probe';
  out.textContent = JSON.stringify({images: imgs.length, decoded: ok, errors: window.__errors});
  document.body.appendChild(out);
});
</script>"""


def _figure(path: Path, seed: int) -> None:
    rng = np.random.default_rng(seed)
    fig, ax = plt.subplots(figsize=(3, 2), dpi=60)
    ax.plot(rng.normal(size=20))
    fig.savefig(path)
    plt.close(fig)


def _fake_section(root: Path, name: str, figures: list[str], extra: list[str] = ()) -> None:
    folder = root / name
    folder.mkdir(parents=True)
    for i, f in enumerate([*figures, *extra]):
        _figure(folder / f, i)
    listed = "\n".join(f"- `{f}`" for f in figures)
    (folder / "summary.md").write_text(
        f"# Results of {name}\n\n| quantity | printed | computed | ok |\n|---|---|---|---|\n"
        f"| a | 1.0 | 1.0 | yes |\n| b | 2.0 | 2.5 | NO |\n\n## Figures\n\n{listed}\n",
        encoding="utf-8",
    )


def _images(page: str) -> list[bytes]:
    return [base64.b64decode(m) for m in re.findall(r'src="data:image/png;base64,([^"]+)"', page)]


def test_every_folder_is_a_section_with_its_figures_embedded(tmp_path):
    _fake_section(tmp_path, "amplification", ["b.png", "a.png"], extra=["z.png"])
    _fake_section(tmp_path, "kazerooni", ["k.png"])
    _fake_section(tmp_path, "other", [])
    page = write_report(tmp_path).read_text(encoding="utf-8")
    # Known folders first, in order, then the others.
    order = [page.index(f'id="{n}"') for n in ("kazerooni", "amplification", "other")]
    assert order == sorted(order)
    # Nothing outside the file: every src is a data URI, no stylesheet or script links.
    assert not re.search(r'src="(?!data:)', page)
    assert "<link" not in page and "<script" not in page
    images = _images(page)
    assert len(images) == 4  # b, a, the unlisted z, and k
    for data in images:
        with Image.open(io.BytesIO(data)) as im:
            im.verify()
    # Listed figures keep the summary's order; verdicts are marked.
    assert page.index("<figcaption>b.png") < page.index("<figcaption>a.png")
    assert page.count('class="pass"') == 3 and page.count('class="fail"') == 3


def test_a_missing_figure_or_an_empty_directory_is_refused(tmp_path):
    with pytest.raises(ReportInputError, match="does not exist"):
        write_report(tmp_path / "nowhere")
    with pytest.raises(ReportInputError, match="no results"):
        write_report(tmp_path)
    _fake_section(tmp_path, "kazerooni", ["k.png"])
    (tmp_path / "kazerooni" / "k.png").unlink()
    with pytest.raises(ReportInputError, match=r"k\.png"):
        write_report(tmp_path)


def _probe(page: Path, tmp: Path) -> dict:
    probed = tmp / f"probed_{page.name}"
    probed.write_text(page.read_text(encoding="utf-8").replace("<head>", "<head>" + PROBE, 1))
    out = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=20000",
         "--dump-dom", probed.as_uri()],
        capture_output=True, text=True, timeout=120, check=True,
    )  # fmt: skip
    found = re.search(r'<pre id="__probe">([^<]*)</pre>', out.stdout)
    assert found, "the probe did not run: the page did not finish loading"
    return json.loads(found.group(1).replace("&quot;", '"'))


@pytest.mark.skipif(
    CHROMIUM is None and not REQUIRE_BROWSER,
    reason="chromium is not installed (.ci/run installs it and requires this test)",
)
def test_the_report_of_a_reproduction_loads_cleanly_in_chromium(tmp_path):
    assert CHROMIUM is not None, "COMPLIANT_REQUIRE_BROWSER=1 but chromium is not installed"
    from compliant.reproduce.kazerooni import write_kazerooni_report

    write_kazerooni_report(tmp_path / "out" / "kazerooni")
    _fake_section(tmp_path / "out", "amplification", ["m.png"])
    report = write_report(tmp_path / "out")
    result = _probe(report, tmp_path)
    assert result["errors"] == []
    assert result["images"] == len(list((tmp_path / "out").glob("*/*.png"))) >= 11
    assert result["decoded"] == result["images"]

    shot = tmp_path / "shot.png"
    subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--window-size=1280,1600",
         f"--screenshot={shot}", report.as_uri()],
        capture_output=True, timeout=120, check=True,
    )  # fmt: skip
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.shape == (1600, 1280)
    assert pixels.std() > 10.0  # text, tables and figures, not a blank page
    assert (pixels < 128).mean() > 0.005

    # The probe can fail: a corrupted figure is counted as not decoded.
    page = report.read_text(encoding="utf-8")
    first = re.search(r'src="data:image/png;base64,([^"]{40})', page).group(1)
    broken = tmp_path / "broken.html"
    broken.write_text(page.replace(first, "A" * 40, 1), encoding="utf-8")
    assert _probe(broken, tmp_path)["decoded"] == result["images"] - 1
