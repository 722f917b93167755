"""The generated sections of the README and the docs are what their sources make today
(``make readme`` was run after the sources changed): tables never typed in, never stale."""

import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]
sys.path.insert(0, str(ROOT / "tools"))  # update_readme imports its sibling scripts
_SPEC = importlib.util.spec_from_file_location("update_readme", ROOT / "tools" /
                                               "update_readme.py")
update_readme = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(update_readme)

#: the makers that read committed files only and write nothing (``demo`` and
#: ``report_results`` copy figures from ``runs/``, which a fresh clone does not have)
PURE = ("headline", "grid", "navigation", "calibration", "bench_sim", "bench_snn",
        "bench_train", "bench_baselines", "bench_learn", "bench_versions", "bench_contention")


@pytest.mark.parametrize(("page", "section"), [
    (page, section) for page, makers in update_readme.TARGETS.items() for section in makers
    if section in PURE])
def test_a_generated_section_is_what_its_sources_make(page, section):
    body = update_readme.TARGETS[page][section]()
    if body is None:
        pytest.skip(f"no source for {section} here")
    text = (ROOT / page).read_text()
    found = re.search(rf"<!-- {section}:start -->\n(.*?)\n<!-- {section}:end -->", text, re.S)
    assert found, f"{page} has no {section} section"
    assert found.group(1) == body, f"{page}: {section} is stale; run make readme"
