"""A new session's first view: what it holds, and what follows once the page has loaded.

Every Bokeh model on the first view is made by the server (~1 ms each), serialised, sent and
built by the browser, so their count is kept to a budget (bench/bench_live.py times the
result); the sidebar's cards below its first screen follow once the page has loaded, among
them the measured recordings' card with the costliest widget for the browser to build (the
drop zone's library).
"""

from __future__ import annotations

from bokeh.document import Document

from app.dashboard import Dashboard
from app.layout import page_shell

FIRST_VIEW_MODELS = 200
"""Bokeh models on a new session's first view: 195 on 2026-12-17 (278 before the figures'
renderers were made lean, the pressure sliders' four help icons became one line and the
sidebar's cards below its first screen were left for after the load; 219 with those cards
there, collapsed)."""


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


def test_the_cards_below_the_first_screen_follow_from_the_callback_it_is_given_once():
    dash = Dashboard()
    shell, later = page_shell(), []
    dash.fill(shell, later=later.append)
    shown = list(_walk(shell))
    # The first screen: the pressures and the speed and road, the plots.
    assert [c for c in dash.sidebar_cards if c in shown] == dash.sidebar_cards[:2]
    assert any(w is dash.pressure_sliders["FL"] for w in shown)
    assert dash.traces.figure in [getattr(o, "object", None) for o in shown]
    assert not any(w is dash.uploads.dropper for w in shown)
    assert len(later) == 1
    later[0]()
    later[0]()   # (a second call, or a second page of the same Dashboard, adds nothing)
    shown = list(_walk(shell))
    assert [c for c in shown if c in dash.sidebar_cards] == dash.sidebar_cards
    assert sum(w is dash.uploads.dropper for w in shown) == 1


def test_without_a_later_callback_everything_is_there_at_once():
    # Notebooks and tests: no page load to wait for.
    dash = Dashboard()
    page = dash.__panel__()
    assert sum(w is dash.uploads.dropper for w in _walk(page)) == 1
    assert any(w is dash.pressure_sliders["FL"] for w in _walk(page))
