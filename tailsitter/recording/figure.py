"""A run's PNG figure, laid out like the paper's figure for its scenario.

Matplotlib's object API (Figure + Agg canvas), never pyplot: no global figure state.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

from tailsitter.recording.panels import Layout


def plot_layout(
    path: Path, layout: Layout, columns: Mapping[str, NDArray[np.float64]], subtitle: str = ""
) -> Path:
    """Draw ``layout`` from log ``columns`` (which must include ``time_s``) into a PNG."""
    time = columns["time_s"]
    rows = max(len(c) for c in layout.columns)
    fig = Figure(figsize=(4.2 * len(layout.columns), 2.3 * rows + 0.8), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(rows, len(layout.columns))
    for col, (panels, heading) in enumerate(zip(layout.columns, layout.column_titles, strict=True)):
        for row, panel in enumerate(panels):
            ax = fig.add_subplot(grid[row, col])
            for i, s in enumerate(panel.series):
                if s.column not in columns:
                    continue
                style = "-" if i == 0 else "--"
                ax.plot(time, columns[s.column] * s.scale, style, linewidth=1.2, label=s.label)
            ax.set_ylabel(f"{panel.title} ({panel.unit})")
            ax.grid(True, alpha=0.3)
            if len(panel.series) > 1:
                ax.legend(fontsize=7, loc="best")
            if row == 0:
                ax.set_title(heading)
            if row == len(panels) - 1:
                ax.set_xlabel("time (s)")
    fig.suptitle(f"{layout.title}\n{subtitle}" if subtitle else layout.title, fontsize=11)
    fig.savefig(path, dpi=110)
    return path
