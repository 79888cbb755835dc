## rosdoc2's configuration (docs.ros.org builds the package's page with it).
type: 'rosdoc2 config'
version: 1
---
settings:
  generate_package_index: true
  python_source: 'wism_planner'
  always_run_doxygen: false
  always_run_sphinx_apidoc: false
  enable_breathe: false
  enable_exhale: false
builders:
  - sphinx: {
      name: 'wism_planner',
      sphinx_sourcedir: 'doc/',
      output_dir: ''
    }
