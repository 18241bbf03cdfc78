"""Matplotlib figures (object-oriented API on ``matplotlib.figure.Figure``; no pyplot state).

Every function returns a :class:`matplotlib.figure.Figure`; save it with ``fig.savefig``.
"""

from qcontrol.plots.identify import identification_figure
from qcontrol.plots.pursuit import pursuit_figure
from qcontrol.plots.response import auto_horizon, response_figure
from qcontrol.plots.transmissibility import transmissibility_figure

__all__ = ["auto_horizon", "identification_figure", "pursuit_figure", "response_figure",
           "transmissibility_figure"]
