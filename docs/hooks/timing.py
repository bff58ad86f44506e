"""MkDocs hook: how long each executed page took to render (its tutorial code runs then).

Logged at INFO for every page with ``exec="on"`` blocks, e.g.
``INFO - timing: tutorials/nn-smc.md rendered in 3.2 s``, so a slow tutorial shows in every build.
"""

import logging
import time

log = logging.getLogger("mkdocs.hooks.timing")
_started = {}


def on_page_markdown(markdown, page, config, files):
    if 'exec="on"' in markdown:
        _started[page.file.src_uri] = time.perf_counter()
    return markdown


def on_page_content(html, page, config, files):
    start = _started.pop(page.file.src_uri, None)
    if start is not None:
        log.info("timing: %s rendered in %.1f s", page.file.src_uri, time.perf_counter() - start)
    return html
