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

from glob import glob

from setuptools import find_packages, setup

package_name = 'wism_planner'

# The node without a ROS install: Jazzy's rclpy (with Fast DDS, Jazzy's default
# middleware) and its messages, wheels for Linux CPython 3.11 and 3.12 on PyPI.  A ROS
# install (colcon) takes them from the distribution instead (package.xml).
_WHEELS = "; platform_system == 'Linux' and python_version >= '3.11' and python_version < '3.13'"
ROS = ['ros-jazzy-rclpy[fastrtps]~=7.1' + _WHEELS, 'ros-jazzy-common-interfaces~=5.3' + _WHEELS]
# Ray with its client ('ray://' addresses) for work that outgrows one machine.
RAY = ['ray[client]~=2.60.0']
# The documentation site's builders (rosdoc2 runs the same Sphinx on doc/).
DOC = ['sphinx>=7', 'myst-parser>=2', 'sphinx-argparse>=0.4', 'furo']

setup(
    name=package_name,
    version='0.1.0',
    description='Shortest Dubins tours through target points: WiSM-EA and the IRIS DTP solver',
    long_description=open('README.md', encoding='utf-8').read(),
    long_description_content_type='text/markdown',
    license='Apache-2.0',
    python_requires='>=3.10',
    packages=find_packages(exclude=['test', 'test.*', 'benchmarks']),
    # The shipped surrogate model and its model card; the kernels a cold start compiles.
    package_data={package_name: ['models/*.npz', 'models/*.json', 'models/*.md',
                                 'kernels.json']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*')),
        ('share/' + package_name + '/config', glob('config/*')),
    ],
    install_requires=['setuptools', 'numpy>=1.23', 'numba>=0.57', 'elkai>=2.0,<3',
                      'matplotlib>=3.5', 'highspy>=1.7'],
    extras_require={
        'ros': ROS,
        'test': ROS + RAY + [
            'pytest>=7', 'pytest-xdist>=3', 'hypothesis>=6', 'ompl>=1.7', 'ruff>=0.6',
            'rosbags>=0.10.8', 'pyyaml',
            # The linters `colcon test` runs, with the flake8 plugins ament's configuration uses.
            'ament-lint-flake8', 'ament-lint-pep257', 'flake8-quotes', 'flake8-import-order',
            'flake8-docstrings', 'flake8-builtins', 'flake8-comprehensions',
        ] + DOC,
        # The documentation site (doc/; Sphinx, as rosdoc2 builds it).
        'doc': DOC,
        # Fitting the surrogate (wism-train fit); planning never needs it.
        'train': ['torch>=2.1'],
        # Labelling and benchmark sweeps on a Ray cluster (--ray); planning never needs it.
        'ray': RAY,
    },
    zip_safe=False,
    entry_points={
        'console_scripts': [
            'wism_planner_node = wism_planner.node:main',
            'wism-plan = wism_planner.cli:plan_main',
            'wism-dtp = wism_planner.cli:dtp_main',
            'wism-train = wism_planner.cli:train_main',
        ],
    },
)
