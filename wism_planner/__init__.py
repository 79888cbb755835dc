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


"""
wism_planner: shortest curvature-constrained tours for a Dubins vehicle.

The planner :func:`plan_tour` (WiSM-EA and the paper's baselines) returns a
:class:`Tour`; its options are declared once, in :class:`PlanParameters`.  Beneath it
the windowing surrogate (:class:`TourEstimator`), the Dubins Touring Problem solver
IRIS (:func:`solve_dtp`), the Dubins Interval Problem bound (:func:`dip_length`) and
Dubins maneuvers.  Nothing here needs ROS.
"""

# First: the kernels below are cached by the package's own numba cache locators.
from . import kernel_cache  # noqa: F401
from .bound import dtsp_lower_bound, LowerBound
from .dtp import DTPSolution, IrisParameters, solve_dtp
from .dubins import dubins_length, dubins_lengths, dubins_maneuver, sample_maneuver
from .ea import EAParameters
from .intervals import dip_length
from .parameters import FitnessParameters, PlanParameters, SearchLimits
from .solver import plan_tour
from .surrogate import load_model, ModelFileError, SurrogateModel, TourEstimator
from .tour import Tour

__all__ = [
    'DTPSolution',
    'dip_length',
    'dtsp_lower_bound',
    'dubins_length',
    'dubins_lengths',
    'dubins_maneuver',
    'EAParameters',
    'FitnessParameters',
    'IrisParameters',
    'load_model',
    'LowerBound',
    'ModelFileError',
    'plan_tour',
    'PlanParameters',
    'sample_maneuver',
    'SearchLimits',
    'solve_dtp',
    'SurrogateModel',
    'Tour',
    'TourEstimator',
]
