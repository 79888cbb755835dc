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
Sphinx directives that build the node's reference tables from the declarations.

``wism-parameters``: every node parameter from ``service.PARAMETERS`` (name, type,
default, range, description); ``wism-endpoints``: every topic and service from
``interface.ENDPOINTS``.  Nothing is copied by hand: a parameter added to the code is
in the next build.
"""

import re

from docutils import nodes
from docutils.parsers.rst import Directive
from docutils.statemachine import StringList


def _cell(directive, text):
    """Return ``text`` (Markdown's inline code and bold) parsed as reStructuredText."""
    entry = nodes.entry()
    directive.state.nested_parse(StringList([re.sub(r'`([^`]+)`', r'``\1``', str(text))]),
                                 0, entry)
    return entry


def _table(directive, header, rows, widths):
    table = nodes.table()
    group = nodes.tgroup(cols=len(header))
    table += group
    for width in widths:
        group += nodes.colspec(colwidth=width)
    head = nodes.thead()
    group += head
    body = nodes.tbody()
    group += body
    for target, cells in ((head, [header]), (body, rows)):
        for cells_of_row in cells:
            row = nodes.row()
            for cell in cells_of_row:
                row += _cell(directive, cell)
            target += row
    return table


class ParametersDirective(Directive):
    """The node's parameters: name, type, default, range, description."""

    def run(self):
        from wism_planner.service import PARAMETERS

        rows = []
        for name, spec in PARAMETERS.items():
            kind = getattr(spec.kind, '__name__', str(spec.kind))
            constraint = spec.constraint.describe() if spec.constraint is not None else ''
            description = spec.description + (' (read-only)' if spec.read_only else '')
            rows.append([f'`{name}`', kind, f'`{spec.default!r}`', constraint, description])
        return [_table(self, ['parameter', 'type', 'default', 'range', 'description'], rows,
                       [16, 6, 10, 18, 50])]


class EndpointsDirective(Directive):
    """The node's topics and services: name, role, type, QoS, meaning."""

    def run(self):
        from wism_planner.interface import ENDPOINTS, QOS

        rows = [[f'`{e.name}`', e.role, e.type_name, QOS[e.qos], e.description] for e in ENDPOINTS]
        return [_table(self, ['name', 'role', 'type', 'QoS', 'description'], rows,
                       [14, 5, 24, 18, 40])]


def setup(app):
    """Register the directives."""
    app.add_directive('wism-parameters', ParametersDirective)
    app.add_directive('wism-endpoints', EndpointsDirective)
    return {'parallel_read_safe': True, 'parallel_write_safe': True}
