"""The web server's parts, above the dashboard: its hardening (:mod:`~app.server.hardening`,
installed by ``app/server_setup.py``) and the next session's Dashboard and page made ahead
(:mod:`~app.server.spare`, used by ``app/main.py`` and ``app/server_lifecycle.py``). The
server's configuration is read in :mod:`app.session.config`: each session's uploads read it,
and views may not import from up here."""
