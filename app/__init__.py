"""The FullCar dashboard (Panel, Bokeh, param) on top of the fullcar library."""
