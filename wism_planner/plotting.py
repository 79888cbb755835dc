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
              closed: bool = True) -> None:
    """Write a PNG of the targets, the tour and the headings at the targets."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    pts = np.asarray(points, dtype=np.float64)
    span = float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 1.0
    poses = tour_poses(pts, sequence, headings, turning_radius,
                       step=max(min(turning_radius, span) / 40.0, 1e-6), closed=closed)
    fig, ax = plt.subplots(figsize=(7, 7), dpi=120)
    ax.plot(poses[:, 0], poses[:, 1], '-', color='tab:red', lw=1.2, label='Dubins tour')
    ax.plot(pts[:, 0], pts[:, 1], 'o', color='tab:blue', ms=4, label='targets')
    ordered = pts[np.asarray(sequence)]
    arrow = 0.6 * turning_radius
    ax.quiver(ordered[:, 0], ordered[:, 1], np.cos(headings) * arrow, np.sin(headings) * arrow,
              angles='xy', scale_units='xy', scale=1.0, color='tab:blue', width=0.003)
    ax.plot(*ordered[0], 's', color='black', ms=6, label='first target')
    ax.set_aspect('equal')
    ax.set_title(title, fontsize=10)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.legend(loc='upper right', fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
