"""The documentation site: a strict MkDocs build, its links and its offline promise.

``mkdocs build --strict`` fails on any warning: a broken internal link or anchor, a docstring
mkdocstrings cannot parse, a tutorial whose code raises (markdown-exec), an equation no code
cites (docs/hooks/equations.py). The built HTML is then checked here for what strict mode does
not see: links written by generated HTML, and assets fetched from another host.
"""

import functools
import html as html_module
import json
import os
import re
import subprocess
import sys
import tempfile
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

pytestmark = pytest.mark.slow  # the docs site built: the long tier

ROOT = Path(__file__).resolve().parents[2]
HOOKS = ROOT / "docs" / "hooks"
sys.path.insert(0, str(HOOKS))
import equations  # noqa: E402  (the docs' own hooks, tested as code)
import extra_pages  # noqa: E402
import notes  # noqa: E402
import sphinx_roles  # noqa: E402

pytest.importorskip("mkdocs", reason="the docs extra: pip install -e '.[docs]'")


def _env():
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    # the tutorials import emran: the checkout's sources, not whatever else is installed
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")])
    return env


def mkdocs_build(config, site_dir):
    """Run ``mkdocs build --strict`` on ``config`` into ``site_dir``; the finished process."""
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d",
         str(site_dir)], cwd=config.parent, env=_env(), capture_output=True, text=True)


@functools.cache
def built_site():
    """The site built once per test session (tests/docs/test_browser.py uses it too)."""
    site = Path(tempfile.mkdtemp(prefix="emran-site-")) / "site"
    done = mkdocs_build(ROOT / "mkdocs.yml", site)
    if done.returncode != 0:
        pytest.fail(f"mkdocs build --strict failed:\n{done.stdout}\n{done.stderr}")
    return site, done.stderr


@pytest.fixture(scope="module")
def site():
    return built_site()[0]


class _Refs(HTMLParser):
    """Every URL an HTML page refers to, with the tag and attribute, and every id it has."""

    def __init__(self):
        super().__init__()
        self.refs, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "a" and "name" in attrs:
            self.ids.add(attrs["name"])
        for name in ("href", "src", "data"):
            if attrs.get(name):
                self.refs.append((tag, name, attrs[name]))
        for url in re.findall(r"url\(['\"]?([^'\")]+)", attrs.get("style", "")):
            self.refs.append((tag, "style", url))


@functools.cache
def parsed(path):
    parser = _Refs()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def pages(site):
    return sorted(site.rglob("*.html"))


def target_file(site, page, url):
    """The file a URL on ``page`` points to (a folder means its index.html; an absolute path,
    as in 404.html, starts at the site's root)."""
    path = unquote(urlsplit(url).path)
    if path.startswith("/"):
        target = site / path.lstrip("/")
    else:
        target = (page.parent / path).resolve() if path else page
    if target.is_dir():
        target = target / "index.html"
    return target


def test_strict_build_reports_the_tutorials_run_times():
    log = built_site()[1]
    for page in ("tutorials/online-learning.md", "tutorials/nn-smc.md", "tutorials/urdf-arm.md",
                 "tutorials/faults.md"):
        assert re.search(rf"timing: {re.escape(page)} rendered in [0-9.]+ s", log), log


def test_every_page_of_the_nav_is_built(site):
    for page in ("index.html", "getting-started/index.html", "method/index.html",
                 "tutorials/online-learning/index.html", "tutorials/nn-smc/index.html",
                 "results/index.html", "api/network/index.html", "DESIGN/index.html",
                 "PAPER-NOTES/index.html", "extending/index.html", "source/index.html"):
        assert (site / page).is_file(), page


def test_internal_links_and_anchors_resolve(site):
    """Links, images, scripts and styles of the built HTML, including what generated HTML
    (mkdocstrings, the tutorials' output) writes, which MkDocs' own check does not see."""
    broken = []
    for page in pages(site):
        for *_, url in parsed(page).refs:
            parts = urlsplit(url)
            if parts.scheme or url.startswith(("//", "#", "mailto:")):
                continue
            target = target_file(site, page, url)
            if not target.exists():
                broken.append(f"{page.relative_to(site)}: {url}")
            elif parts.fragment and target.suffix == ".html":
                if unquote(parts.fragment) not in parsed(target).ids:
                    broken.append(f"{page.relative_to(site)}: {url} (no such anchor)")
    assert not broken, "\n".join(broken[:20])


def test_no_asset_comes_from_another_host(site):
    """Scripts, styles, fonts, images and frames are all the site's own (or inline data)."""
    external = []
    for page in pages(site):
        for tag, attr, url in parsed(page).refs:
            if tag != "a" and (urlsplit(url).scheme in ("http", "https") or url.startswith("//")):
                external.append(f"{page.relative_to(site)}: <{tag} {attr}={url}>")
    for css in site.rglob("*.css"):
        text = css.read_text(encoding="utf-8", errors="replace")
        for url in re.findall(r"(?:url\(|@import\s+)['\"]?((?:https?:)?//[^'\")\s]+)", text):
            external.append(f"{css.relative_to(site)}: {url}")
    assert not external, "\n".join(external[:20])


def test_no_math_script_and_the_equations_are_mathml(site):
    html = (site / "method" / "index.html").read_text(encoding="utf-8")
    assert "mathjax" not in html.lower() and "katex" not in html.lower()
    assert 'class="arithmatex"' not in html  # every formula was converted
    # each display equation carries its number (N) inside its MathML
    numbers = {int(n) for n in re.findall(
        r"<mo[^>]*>(?:\(|&#x00028;)</mo><mn>(\d+)</mn><mo[^>]*>(?:\)|&#x00029;)</mo>", html)}
    assert set(range(1, 41)) <= numbers, sorted(set(range(1, 41)) - numbers)


def test_method_page_quotes_every_paper_note_and_links_the_code(site):
    html = (site / "method" / "index.html").read_text(encoding="utf-8")
    for number in notes.paper_notes():
        assert f"PAPER-NOTES {number}:" in html, number
    # the links reach the lines that carry the comment: (12) K = ... in kalman.py
    kalman = (ROOT / "src/emran/network/kalman.py").read_text(encoding="utf-8").splitlines()
    lines = [int(n) for n in re.findall(r"source/emran/network/kalman\.py/#__codelineno-0-(\d+)",
                                        html)]
    assert lines
    for line in lines:
        assert re.search(r"# .*\((1[1-3]|2[01])\)", kalman[line - 1]), kalman[line - 1]


def test_faults_tutorial_renders_one_table_per_fault(site):
    from emran.faults import KINDS

    html = (site / "tutorials" / "faults" / "index.html").read_text(encoding="utf-8")
    assert html.count("<table>") >= len(KINDS)
    assert "max |u| [V]</th>" in html  # the escaped pipe of the header, rendered


def test_results_page_is_read_from_the_committed_results(site):
    html = (site / "results" / "index.html").read_text(encoding="utf-8")
    results = json.loads((ROOT / "docs/results/results.json").read_text(encoding="utf-8"))
    from emran.experiments.findings import findings

    for finding in findings(results)[:3]:  # the findings as the file's figures give them
        assert html_module.escape(finding["claim"], quote=False) in html, finding["claim"]
    bench = (ROOT / "BENCHMARKS.md").read_text(encoding="utf-8")
    # a figure of the file's first table, as the file has it, is on the page
    first_row = next(line for line in bench.splitlines() if line.startswith("| c, winner"))
    cell = first_row.split("|")[2].strip()
    assert cell in html
    for figure in re.findall(r"\]\(benchmarks/([^)]+)\)", bench):
        assert (site / "assets" / "benchmarks" / figure).is_file()


def test_results_page_opens_with_the_answer_of_every_committed_study(site):
    """The conditions studies' verdicts come first, before the paper's tables."""
    from emran.experiments.conditions import verdict_sentences

    html = (site / "results" / "index.html").read_text(encoding="utf-8")
    paper = html.index('id="the-papers-experiments"')
    folders = sorted((ROOT / "docs" / "results").glob("conditions*"))
    assert len(folders) >= 2
    for folder in folders:
        study = json.loads((folder / "conditions.json").read_text(encoding="utf-8"))
        for sentence in verdict_sentences(study):
            at = html.find(html_module.escape(sentence, quote=False))
            assert 0 <= at < paper, sentence
    assert (site / "results" / "conditions" / "fig_conditions.png").is_file()


@pytest.mark.parametrize("comment, expected", [
    ("# (12) K = P H [R + H^T P H]^-1", [12]),
    ("# (4)-(9), (14)", [4, 5, 6, 7, 8, 9, 14]),
    ("# (11)-(13) or (16)-(19)", [11, 12, 13, 16, 17, 18, 19]),
    ("# sqrt(2) x 0.2 deg/s, sigma_v^2(0), f(1), W.T(3)", []),
    ("# (41) and (0) are not the paper's", []),
    ("# PAPER-NOTES 5, steps 1 and 2", []),
])
def test_equation_citations_are_read_from_comments(comment, expected):
    assert equations.cited_equations(comment) == expected


def test_sphinx_roles_become_links_to_the_canonical_objects():
    html = sphinx_roles.on_page_content(
        "a :class:<code>~emran.network.EMRAN</code>, :meth:<code>paper</code>, "
        ":func:<code>emran.metrics.iae</code> and :class:<code>numpy.ndarray</code>",
        None, None, None)
    # EMRAN is re-exported by emran.network; its entry is under its defining module
    assert '<autoref identifier="emran.network.emran.EMRAN" optional><code>EMRAN</code>' in html
    assert '<autoref identifier="emran.metrics.iae" optional><code>emran.metrics.iae</code>' in html
    assert ", <code>paper</code>, " in html and "<code>numpy.ndarray</code>" in html
    assert ":class:" not in html and ":meth:" not in html


def test_a_page_the_nav_does_not_list_joins_it(tmp_path, monkeypatch):
    (tmp_path / "tutorials").mkdir()
    for name, text in (("index.md", "# Home\n"), ("method.md", "# M\n"),
                       ("adaptive-filter.md", "Intro\n# The vb filter\n"),
                       ("tutorials/a.md", "# A\n"), ("tutorials/urdf.md", "# Your arm\n")):
        (tmp_path / name).write_text(text)
    monkeypatch.setattr(extra_pages, "DOCS", tmp_path)

    class Config:
        nav = [{"Home": "index.md"}, {"The method": "method.md"},
               {"Tutorials": [{"A": "tutorials/a.md"}]}]

    extra_pages.on_config(Config)
    assert Config.nav == [{"Home": "index.md"}, {"The method": "method.md"},
                          {"Topics": [{"The vb filter": "adaptive-filter.md"}]},
                          {"Tutorials": [{"A": "tutorials/a.md"},
                                         {"Your arm": "tutorials/urdf.md"}]}]
    assert extra_pages.unlisted_pages(Config.nav) == []


class _Page:
    class file:  # noqa: N801  (the shape of mkdocs' Page.file)
        src_uri = "method.md"


def test_equation_markers_fail_when_code_and_page_disagree():
    sites = equations.equation_sites()
    cited = min(sites)
    uncited = next(n for n in range(1, 41) if n not in sites)
    out = equations.on_page_markdown(f"<!-- code: {cited} -->", _Page, None, None)
    assert sites[cited][0].module.rpartition("/")[2] in out
    assert equations.on_page_markdown(f"<!-- code: {uncited} none -->", _Page, None, None) \
        .count("Code of") == 0
    with pytest.raises(ValueError, match="no code cites"):
        equations.on_page_markdown(f"<!-- code: {uncited} -->", _Page, None, None)
    with pytest.raises(ValueError, match="marked 'none'"):
        equations.on_page_markdown(f"<!-- code: {cited} none -->", _Page, None, None)


def test_paper_notes_are_parsed_item_by_item():
    text = ("# t\n\n## 1. Errata\n1. **First.** a\n   b\n2. **Second** c\n   1. sub\n"
            "## 2. Other\n3. not an erratum\n")
    assert notes.paper_notes(text) == {1: "**First.** a\nb", 2: "**Second** c\n1. sub"}
    box = notes.admonition(2, "**Second** c\n1. sub")
    assert box.startswith('!!! warning "PAPER-NOTES 2: Second"')
    assert "    c\n\n    1. sub" in box  # a blank line before the list, so it renders as one


def test_a_note_no_marker_places_is_quoted_at_the_rest_marker(monkeypatch):
    monkeypatch.setattr(notes, "paper_notes", lambda: {1: "**One.** a", 2: "**Two.** b",
                                                       3: "**Three.** c"})
    out = notes.on_page_markdown("<!-- note: 2 -->\nx\n<!-- notes: rest -->", _Page, None, None)
    assert out.index("PAPER-NOTES 2: Two.") < out.index("x") < out.index("PAPER-NOTES 1: One.")
    assert out.count("PAPER-NOTES 2:") == 1 and "PAPER-NOTES 3: Three." in out


@pytest.mark.parametrize("code, fails", [('print("fine")', False),
                                         ('raise RuntimeError("broken tutorial")', True)])
def test_a_tutorial_that_raises_fails_the_strict_build(tmp_path, code, fails):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "index.md").write_text(f'# t\n\n```python exec="on"\n{code}\n```\n')
    (tmp_path / "mkdocs.yml").write_text(
        "site_name: t\nmarkdown_extensions:\n  - pymdownx.superfences\n"
        "plugins:\n  - markdown-exec\n")
    done = mkdocs_build(tmp_path / "mkdocs.yml", tmp_path / "site")
    assert (done.returncode != 0) == fails, done.stderr
    assert ("broken tutorial" in done.stdout + done.stderr) == fails


def test_the_pages_prose_names_the_committed_sweeps_draws_and_runs():
    """The sentences beside the generated sweep sections say what the committed summary holds
    (they went stale once, at 200 draws)."""
    summary = json.loads((ROOT / "docs/results/sweep-2link/summary.json").read_text())
    draws = {cell["draws"] for cell in summary["cells"].values()}
    assert len(draws) == 1
    results = (ROOT / "docs/results.md").read_text()
    guide = (ROOT / "docs/guide.md").read_text()
    said = re.search(r"\((\d+) draws of the uncertainty per scenario", results)
    assert said, "the Results page's sweep sentence"
    assert {int(said.group(1))} == draws
    found = re.search(r"its (\d+) draws per scenario\s*\n?\s*\(([\d,]+) runs", guide)
    assert found, "the guide's sweep sentence"
    assert int(found.group(1)) == int(said.group(1))
    assert int(found.group(2).replace(",", "")) == summary["runs"]
