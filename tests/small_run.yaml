# The small run of the tests, layered on config/config.yaml and config/tiny.yaml: the one
# workflow run of the fast test command (tests/conftest.py, `shared_run`, reused by every test
# that needs a finished run) and CI's SLURM check (tests/test_slurm.py). Every rule still runs
# (both tables, all figures), with one setting (aug: 12 projection jobs instead of 24), one
# repeat and the two behaviors of the grid only. The full tiny config (both settings, 2
# repeats) is what tests/test_faults.py, tests/report/check_report.py and the default of
# tests/slurm/run_slurm_check.sh run.
simulation:
  behaviors: [2-stirring-slow, 3-stirring-fast]
protocol:
  repeats: 1
settings: [aug]
