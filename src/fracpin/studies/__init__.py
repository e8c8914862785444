"""Studies: the paper's case (parameters, runs, report) and experiments on any arm.

- :mod:`.paper`: Section 4 of the paper (Table 1, gains, eq. (29), the
  analytic 4-parameter regressor).
- :mod:`.case_run`, :mod:`.case_report`, :mod:`.case_study`: the case study
  behind ``fracpin reproduce``.
- :mod:`.experiment`: one closed-loop experiment on any arm from a wrong model
  (``fracpin simulate``), its gains and scores.
- :mod:`.experiment_file`: experiment files (TOML), the schema of every key;
  :mod:`.experiment_run`: one experiment run and scored (the task of a worker).
- :mod:`.engine`: Dask (a local cluster or a scheduler), batches of runs;
  :mod:`.sweep`: ``fracpin sweep``; :mod:`.search_space` and :mod:`.tuning`:
  ``fracpin tune`` (CMA-ES, seeded random search).
"""
