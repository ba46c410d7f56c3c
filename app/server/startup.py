"""What every FullCar server process installs before it serves, however it was started:
``panel serve app/`` (the README's command: :mod:`app.server_lifecycle` calls
:func:`prepare_process`), ``panel serve app/ --setup app/server_setup.py`` and
``fullcar serve`` (both: :mod:`app.server_setup`). Idempotent."""

from __future__ import annotations

import bokeh.resources

from app.server.hardening import install
from fullcar.cli.server_options import WEBSOCKET_MAX_MESSAGE_BYTES

_prepared = False


def cap_websocket_messages(max_bytes: int = WEBSOCKET_MAX_MESSAGE_BYTES) -> None:
    """A browser message over ``max_bytes`` closes its connection (Tornado's
    ``max_message_size``), whether or not ``--websocket-max-message-size`` was given (Bokeh's
    default is 20 MB): one upload chunk (1 MiB) or a vehicle file fits; a flood does not."""
    from bokeh.server.views.ws import WSHandler

    given = WSHandler.max_message_size   # Tornado's property: the app's setting, or its default

    def max_message_size(self: WSHandler) -> int:
        return min(given.fget(self), max_bytes)   # type: ignore[attr-defined]

    WSHandler.max_message_size = property(max_message_size)   # type: ignore[assignment]


def prepare_process() -> None:
    """Install :mod:`app.server.hardening`, the websocket message cap, and the page's BokehJS
    parts (no WebGL: no figure draws with it, so bokeh-gl.min.js, 194 kB to fetch, parse and
    compile on every new session, stays out)."""
    global _prepared
    if _prepared:
        return
    _prepared = True
    install()
    cap_websocket_messages()
    bokeh.resources.Resources._default_components = [
        c for c in bokeh.resources.Resources._default_components if c != "bokeh-gl"]
