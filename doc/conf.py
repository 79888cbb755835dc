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

"""Sphinx configuration of the wism_planner documentation (rosdoc2 uses it as it is)."""

import importlib.util
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '_ext'))
sys.path.insert(0, os.path.dirname(HERE))

project = 'wism_planner'
author = 'The wism_planner authors'
copyright = '2026, The wism_planner authors'  # noqa: A001 - Sphinx's name
extensions = ['myst_parser', 'sphinx.ext.autodoc', 'sphinxarg.ext', 'wism_tables']
source_suffix = {'.rst': 'restructuredtext', '.md': 'markdown'}
root_doc = 'index'
exclude_patterns = ['_build']
myst_heading_anchors = 3
autodoc_member_order = 'bysource'
autodoc_typehints = 'description'
# rclpy is only needed for the node's own module; without it the API page still builds.
autodoc_mock_imports = [] if importlib.util.find_spec('rclpy') else ['rclpy']
html_theme = 'furo' if importlib.util.find_spec('furo') else 'alabaster'
html_title = 'wism_planner'
