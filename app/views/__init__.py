"""What a session shows: one :class:`panel.viewable.Viewer` per view or card, each holding the
session (``session = param.ClassSelector(class_=Session)``), following what it holds and
writing into it what its widgets set.

- :mod:`~app.views.controls`: the settings' cards (pressures and presets, road, tyre model,
  analysis, vehicle) and the widget helpers they are made of.
- :mod:`~app.views.ride`: the first tab, traces, energy bars and the text beside them.
- :mod:`~app.views.spectra`: the spectrograms tab and the frequency-response tab.
- :mod:`~app.views.sweeps`, :mod:`~app.views.seed`: the sweeps tab and the seed explorer tab.
- :mod:`~app.views.measured`, :mod:`~app.views.uploads`, :mod:`~app.views.events`,
  :mod:`~app.views.library`: measured recordings, their crossings and the shared library.
- :mod:`~app.views.estimate`: the Estimate and Detectability cards.
- :mod:`~app.views.exports`: the text and the downloads, as pure functions of a result, and the
  Downloads card.
- :mod:`~app.views.plots`, :mod:`~app.views.decimation`: the Bokeh figures, updated in place.
- :mod:`~app.views.layout`, :mod:`~app.views.text`: page helpers, and user text kept literal.
"""
