"""Everything above the two backends' shared domain, one layer per subpackage.

Imports go downwards only (checked by ``tests/test_layers.py``):

- :mod:`.cli`: the ``compliant-grasp`` command (parse, call one library function, print);
- :mod:`.jobs`: the main job, ``validate`` (sweeps, report and sample videos);
- :mod:`compliant_grasp.videos` sits here, between the jobs and the report;
- :mod:`.report`: the HTML report, its sections and figures;
- :mod:`.studies`: studies beyond the paper (friction, width, optimum, engine settings);
- :mod:`.evaluation`: workspaces, backend comparison, the paper's claims, the reading study;
  :mod:`.runs`: sweeps over a design grid on a backend, and where their trials run;
- :mod:`.store`: the persistent SQLite result store;
- :mod:`.solver`: the analytic backend, the peer of :mod:`compliant_grasp.sim`;
- :mod:`compliant_grasp.models`: the domain and the contract both backends implement.

This package itself exports nothing: import the layer you need.
"""
