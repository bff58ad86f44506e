"""MkDocs hook: the pages' TeX (pymdownx.arithmatex, generic mode) becomes MathML at build time.

Browsers render MathML themselves, so the site needs no MathJax or KaTeX script, from a CDN or
vendored: it stays offline and light. A formula latex2mathml cannot convert fails the build.
"""

import html
import re

from latex2mathml.converter import convert

_BLOCK = re.compile(r'<div class="arithmatex">\\\[(.*?)\\\]</div>', re.S)
_INLINE = re.compile(r'<span class="arithmatex">\\\((.*?)\\\)</span>', re.S)


def to_mathml(tex, display):
    """MathML for the TeX ``tex`` (``display`` is "block" or "inline")."""
    return convert(tex.strip(), display=display)


def on_page_content(text, page, config, files):
    text = _BLOCK.sub(lambda m: '<div class="math">' + to_mathml(html.unescape(m.group(1)), "block")
                      + "</div>", text)
    return _INLINE.sub(lambda m: to_mathml(html.unescape(m.group(1)), "inline"), text)
