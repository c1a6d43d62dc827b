"""Figures and the HTML report: each figure function returns a matplotlib ``Figure``
(usable from a notebook) and the ``cptlogs plot`` / ``cptlogs report`` commands save
them; ``docs/report.md`` describes every figure.

- :func:`~cptlogs.report.mapplot.map_figure`: the mission map (paper Fig. 1 and 4)
- :func:`~cptlogs.report.flowplot.flow_figure`: flow speed and direction (Fig. 5)
- :func:`~cptlogs.report.lcdpplot.lcdp_figure`: hits, LCDPs and R over time (Fig. 6)
- :func:`~cptlogs.report.sweepplot.sweep_figure`: a sweep metric over two parameters
- :func:`~cptlogs.report.html.report_html`: the one-file HTML report
- :func:`~cptlogs.report.output.save_figure`: PNG/SVG/PDF by suffix, atomically
"""
