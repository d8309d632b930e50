"""PNG figures of regions (``planner.plots.regions``) and critical curves
(``planner.plots.critical``); matplotlib is imported only when a figure is drawn."""

from planner.plots.critical import curve_plot_paths, write_curve_plots
from planner.plots.regions import plot_regions

__all__ = ["curve_plot_paths", "plot_regions", "write_curve_plots"]
