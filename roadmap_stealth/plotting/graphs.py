"""Drawing a roadmap graph on matplotlib axes (over a plan drawn by ``plot_plan``)."""

from __future__ import annotations

from collections.abc import Iterable

import networkx as nx
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection

from ..roadmaps.checks import edge_array, positions


def plot_graph(
    ax: Axes,
    graph: nx.Graph,
    *,
    color: str = "tab:blue",
    node_color: str | None = None,
    node_size: float | None = None,
    edge_width: float = 0.8,
    alpha: float = 0.9,
    label: str | None = None,
    highlight: Iterable[int] = (),
    highlight_color: str = "tab:red",
    zorder: float = 3.0,
) -> None:
    """Draw ``graph``'s straight edges and its nodes (at ``pos``) on ``ax``.

    Node markers shrink as the graph grows (default ``node_size``) so a 5000-node grid stays
    legible; ``highlight`` nodes (e.g. the players' starts) are drawn larger, in
    ``highlight_color``. ``label`` names the graph in the legend.
    """
    pos = positions(graph)
    edges = edge_array(graph)
    if len(edges):
        segments = np.stack([pos[edges[:, 0]], pos[edges[:, 1]]], axis=1)
        ax.add_collection(
            LineCollection(segments, colors=color, linewidths=edge_width, alpha=alpha,
                           zorder=zorder)
        )
    if node_size is None:
        node_size = float(np.clip(400.0 / max(len(pos), 1) ** 0.75, 1.0, 30.0))
    ax.scatter(pos[:, 0], pos[:, 1], s=node_size, c=node_color or color, alpha=alpha,
               zorder=zorder + 0.1, label=label, linewidths=0)
    marked = [int(n) for n in highlight]
    if marked:
        ax.scatter(pos[marked, 0], pos[marked, 1], s=max(4 * node_size, 25.0), c=highlight_color,
                   zorder=zorder + 0.2, edgecolors="black", linewidths=0.5)
    ax.update_datalim(pos)
    ax.autoscale_view()
    ax.set_aspect("equal")
