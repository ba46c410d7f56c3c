"""What a session shows: figures, panes and widgets over the session (:mod:`app.session`),
one module per view or card, and the layout helpers they share."""
