"""One browser session's state and its work, with no widgets: the settings
(:mod:`~app.session.settings`), what they compute (:mod:`~app.session.compute`), the page's
address (:mod:`~app.session.address`) and the server's limits (:mod:`~app.session.config`).
Views import from here; nothing here imports a view."""
