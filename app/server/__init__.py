"""The web server's parts, above the dashboard: its hardening (installed by
``app/server_setup.py``) and the next session's page made ahead (:mod:`~app.server.spare`)."""
