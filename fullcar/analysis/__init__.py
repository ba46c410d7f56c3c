"""What is computed from a simulated or measured signal.

* :mod:`.metrics` — one place per quantity: energy, RMS, peak, crest factor, deltas, the
  0.5 Hz high-pass;
* :mod:`.spectral` — the seed's STFT spectrogram;
* :mod:`.comfort` — ISO 2631-1 weighting Wk, weighted RMS, VDV, MTVV;
* :mod:`.frequency` — frequency responses of the linear model, the road's energy spectrum;
* :mod:`.sweep` — grids of scenarios reduced chunk by chunk, locally or on Dask.
"""
