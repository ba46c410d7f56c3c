"""One browser session's state and its work, with no widgets.

- :mod:`~app.session.settings`: every setting and the car, as params (bounds, units, help).
- :mod:`~app.session.compute`: a snapshot of them → one batched simulation and the numbers
  every view draws (:class:`~app.session.compute.Result`).
- :mod:`~app.session.session`: :class:`~app.session.session.Session`, the state the views hold
  (settings, the measured inputs, the results, what went wrong).
- :mod:`~app.session.updater`: the update, latest wins when served.
- :mod:`~app.session.jobs`: the one job runner for every heavy job (threaded when served, at
  once without a server).
- :mod:`~app.session.address`: the scenario in the page's URL.
- :mod:`~app.session.config`: the limits a lab's server takes from its environment.

Views (:mod:`app.views`) import from here; nothing here imports a view.
"""
