# Copyright 2026 The wism_planner authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.


"""Pictures of Dubins tours (matplotlib, imported only when a picture is asked for)."""

import numpy as np

from .dtp import tour_poses


def plot_tour(path, points, sequence, headings, turning_radius: float, title: str,
              closed: bool = True, tour=None) -> None:
    """
    Write a PNG of the targets, the tour and the headings at the targets.

    With ``tour`` (a :class:`~wism_planner.tour.Tour`), its whole path: the start and
    end poses and the targets' heading intervals are drawn too.
    """
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    pts = np.asarray(points, dtype=np.float64)
    span = float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 1.0
    step = max(min(turning_radius, span) / 40.0, 1e-6)
    poses = tour.sample(step) if tour is not None else \
        tour_poses(pts, sequence, headings, turning_radius, step=step, closed=closed)
    fig, ax = plt.subplots(figsize=(7, 7), dpi=120)
    ax.plot(poses[:, 0], poses[:, 1], '-', color='tab:red', lw=1.2, label='Dubins tour')
    ax.plot(pts[:, 0], pts[:, 1], 'o', color='tab:blue', ms=4, label='targets')
    ordered = pts[np.asarray(sequence)]
    arrow = 0.6 * turning_radius
    ax.quiver(ordered[:, 0], ordered[:, 1], np.cos(headings) * arrow, np.sin(headings) * arrow,
              angles='xy', scale_units='xy', scale=1.0, color='tab:blue', width=0.003)
    ax.plot(*ordered[0], 's', color='black', ms=6, label='first target')
    if tour is not None:
        _draw_vehicle(ax, tour, arrow)
    ax.set_aspect('equal')
    ax.set_title(title, fontsize=10)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.legend(loc='upper right', fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _draw_vehicle(ax, tour, arrow):
    """Draw the tour's start and end poses and its targets' heading intervals (wedges)."""
    from matplotlib.patches import Wedge

    for pose, colour, label in ((tour.start, 'tab:green', 'start pose'),
                                (None if isinstance(tour.end, str) else tour.end, 'tab:purple',
                                 'end pose')):
        if pose is not None:
            ax.quiver(pose[0], pose[1], np.cos(pose[2]) * 2 * arrow, np.sin(pose[2]) * 2 * arrow,
                      angles='xy', scale_units='xy', scale=1.0, color=colour, width=0.006,
                      label=label)
    if tour.heading_intervals is not None:
        for (x, y), (low, width) in zip(tour.points, tour.heading_intervals):
            if width < 2.0 * np.pi:
                ax.add_patch(Wedge((x, y), 1.5 * arrow, np.degrees(low),
                                   np.degrees(low + max(width, 0.02)), color='tab:orange',
                                   alpha=0.35, lw=0))


def plot_history(path, history, title: str, lower_bound: float = float('nan')) -> None:
    """Write a picture of the best tour's true length (m) against time (s)."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    steps = np.asarray(history, dtype=np.float64).reshape(-1, 2)
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    if len(steps):
        ax.step(steps[:, 0], steps[:, 1], where='post', color='tab:red',
                label='best tour (true length)')
        ax.plot(steps[:, 0], steps[:, 1], 'o', color='tab:red', ms=3)
    if np.isfinite(lower_bound):
        ax.axhline(lower_bound, color='gray', ls='--', lw=0.8,
                   label='lower bound for the final sequence')
    ax.set_xlabel('time [s]')
    ax.set_ylabel('length [m]')
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
