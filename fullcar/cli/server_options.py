"""What ``fullcar serve`` and every FullCar server process share about the server, in a module
that imports nothing heavy (the server's start hook reads it before it answers:
``app/server/startup.py``)."""

WEBSOCKET_MAX_MESSAGE_BYTES = 8 * 1024 * 1024
"""The largest browser message a server takes (bytes); a bigger one closes its connection
instead of filling the server's memory. Uploads arrive in 1 MiB chunks
(``app/views/uploads.py``); a vehicle file is well under it."""
