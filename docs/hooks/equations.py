"""MkDocs hook: which code implements each of the paper's equations, read from the code itself.

Every line that implements a formula carries a comment with its number, ``# (12) K = P H ...``
(DESIGN.md's convention). This hook reads those comments (tokenize, so strings never count),
finds the function or class around each one (ast), and replaces a marker ``<!-- code: 12 -->`` in
a page with the list of those functions, each linked to its lines on the generated source pages
and, when it is documented, to its API entry. So the method page cannot drift from the code: a
comment moved or removed changes the page at the next build, and a marker whose equation no code
cites fails the build (``<!-- code: 34 none -->`` states that no code is expected: an equation
of the proof, say).
"""

import ast
import io
import re
import sys
import tokenize
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from api_pages import api_modules  # noqa: E402
from source_pages import PACKAGE, line_anchor, modules, page_uri  # noqa: E402

N_EQUATIONS = 40
# "(12)" or "(4)-(9)", not a call such as sqrt(2) or a value such as sigma_v^2(0)
_REF = re.compile(r"(?<![\w.^)\]])\((\d{1,2})\)(?:\s*-\s*\((\d{1,2})\))?")
_MARKER = re.compile(r"<!-- code: (\d{1,2})( none)? -->")


@dataclass(frozen=True)
class Site:
    """One function (or class body) that implements an equation: where, and on which lines."""

    module: str  # emran/network/rbf.py
    qualname: str  # predict, or SlidingModeController.step; "" for module level
    lines: tuple  # the commented lines citing the equation
    documented: bool  # public and with a docstring (so the API reference shows it)

    @property
    def dotted(self):
        return self.module[:-3].replace("/", ".").removesuffix(".__init__")

    @property
    def label(self):
        return f"{self.dotted}.{self.qualname}" if self.qualname else self.dotted


def cited_equations(comment):
    """The equation numbers a comment cites: ``(4)-(9), (14)`` -> [4, 5, 6, 7, 8, 9, 14]."""
    found = []
    for first, last in _REF.findall(comment):
        lo, hi = int(first), int(last or first)
        if 1 <= lo <= hi <= N_EQUATIONS:
            found.extend(range(lo, hi + 1))
    return found


def _scopes(tree):
    """(start, end, qualname, documented) of every function and class, outermost first."""
    out = []

    def walk(node, prefix, public):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                name = prefix + child.name
                ok = public and not child.name.startswith("_")
                out.append((child.lineno, child.end_lineno, name,
                            ok and ast.get_docstring(child) is not None))
                walk(child, name + ".", ok)

    walk(tree, "", True)
    return out


TESTS = PACKAGE.parents[1] / "tests"


def equation_tests():
    """{equation number: ["tests/test_x.py::test_name", ...]}: the tests whose docstring or
    comments cite the equation."""
    found = defaultdict(list)
    for path in sorted(TESTS.rglob("test_*.py")):
        source = path.read_text(encoding="utf-8")
        tree = ast.parse(source)
        tests = [(node.lineno, node.end_lineno, node) for node in ast.walk(tree)
                 if isinstance(node, ast.FunctionDef) and node.name.startswith("test")]
        comments = [(tok.start[0], tok.string)
                    for tok in tokenize.generate_tokens(io.StringIO(source).readline)
                    if tok.type == tokenize.COMMENT]
        for start, end, node in tests:
            text = (ast.get_docstring(node) or "") + " ".join(
                c for line, c in comments if start <= line <= end)
            for eq in sorted(set(cited_equations(text))):
                found[eq].append(f"{path.relative_to(TESTS.parent).as_posix()}::{node.name}")
    return found


def equation_sites():
    """{equation number: [Site, ...]} over the whole package, in module order."""
    sites = defaultdict(dict)
    rendered = api_modules()
    for module in modules():
        source = (PACKAGE.parent / module).read_text(encoding="utf-8")
        scopes = _scopes(ast.parse(source))
        public_module = module[:-3].replace("/", ".").removesuffix(".__init__") in rendered
        for tok in tokenize.generate_tokens(io.StringIO(source).readline):
            if tok.type != tokenize.COMMENT:
                continue
            line = tok.start[0]
            inner = [s for s in scopes if s[0] <= line <= s[1]]
            qualname, documented = (inner[-1][2], inner[-1][3]) if inner else ("", False)
            for eq in cited_equations(tok.string):
                key = (module, qualname)
                old = sites[eq].get(key)
                lines = (old.lines if old else ()) + (line,)
                sites[eq][key] = Site(module, qualname, lines, documented and public_module)
    return {eq: list(found.values()) for eq, found in sites.items()}


def _link(site, page_dir):
    up = "../" * (page_dir.count("/") + 1) if page_dir else ""
    name = site.module.rpartition("/")[2]
    where = ", ".join(f"[{name}:{line}]({up}{page_uri(site.module)}#{line_anchor(line)})"
                      for line in site.lines)
    label = f"[`{site.label}`][{site.label}]" if site.documented else f"`{site.label}`"
    return f"{label} ({where})"


def on_page_markdown(markdown, page, config, files):
    if "<!-- code: " not in markdown:
        return markdown
    sites, tests = equation_sites(), equation_tests()
    page_dir = page.file.src_uri.rpartition("/")[0]

    def replace(match):
        eq, none = int(match.group(1)), bool(match.group(2))
        if none and eq in sites:
            raise ValueError(f"{page.file.src_uri}: equation ({eq}) is marked 'none' but "
                             f"{[s.label for s in sites[eq]]} cite it")
        if not none and eq not in sites:
            raise ValueError(f"{page.file.src_uri}: no code cites equation ({eq})")
        lines = []
        if eq in sites:  # the documented functions first, then the compiled twins
            found = sorted(sites[eq], key=lambda s: not s.documented)
            lines.append(f"**Code of ({eq}):** " + "; ".join(_link(s, page_dir) for s in found))
        if eq in tests:
            lines.append(f"**Tests of ({eq}):** " + "; ".join(f"`{t}`" for t in tests[eq]))
        return '<div class="equation-code" markdown>\n\n' + "\n\n".join(lines) + "\n\n</div>"

    return _MARKER.sub(replace, markdown)
