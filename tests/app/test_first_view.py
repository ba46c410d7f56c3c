"""A new session's first view: what it holds, and what follows once the page has loaded.

Every Bokeh model on the first view is made by the server (~1 ms each), serialised, sent and
built by the browser, so their count is kept to a budget (bench/bench_live.py times the
result); the measured recordings' card, below the first screen and the costliest widget for
the browser to build (the drop zone's library), is filled once the page has loaded.
"""

from __future__ import annotations

from bokeh.document import Document

from app.dashboard import Dashboard
from app.views.layout import page_shell

FIRST_VIEW_MODELS = 225
"""Bokeh models on a new session's first view: 219 on 2026-12-17 (278 before the figures'
renderers were made lean, the pressure sliders' four help icons became one line and the
recordings' card was left for after the load)."""


def _walk(layout):
    for obj in getattr(layout, "objects", []):
        yield obj
        yield from _walk(obj)


def _models(shell) -> list:
    doc = Document()
    root = shell.get_root(doc)
    doc.add_root(root)
    return list(root.references())


def test_a_new_sessions_first_view_stays_within_its_model_budget():
    dash = Dashboard()
    shell, later = page_shell(), []
    dash.fill(shell, later=later.append)
    assert len(_models(shell)) <= FIRST_VIEW_MODELS


def test_the_recordings_card_is_filled_by_the_callback_it_is_given_and_only_once():
    dash = Dashboard()
    shell, later = page_shell(), []
    dash.fill(shell, later=later.append)
    assert dash.measured.card in list(_walk(shell))
    assert not any(w is dash.uploads.dropper for w in _walk(shell))
    assert len(later) == 1
    later[0]()
    later[0]()   # (a second call, or a second page of the same Dashboard, adds nothing)
    assert sum(w is dash.uploads.dropper for w in _walk(shell)) == 1


def test_without_a_later_callback_everything_is_there_at_once():
    # Notebooks and tests: no page load to wait for.
    dash = Dashboard()
    page = dash.__panel__()
    assert sum(w is dash.uploads.dropper for w in _walk(page)) == 1
    assert any(w is dash.controls.pressure_sliders["FL"] for w in _walk(page))
