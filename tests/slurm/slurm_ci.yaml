# The still smaller config that CI's SLURM check runs (tests/test_slurm.py), layered on
# config/config.yaml and config/tiny.yaml: every rule still runs (both tables, all figures),
# with one setting (aug: 12 projection jobs instead of 24), one repeat and the two behaviors
# of the grid only, so that the SLURM run plus the local run fit in CI's time next to the
# rest of the suite. The full tiny config is the default of tests/slurm/run_slurm_check.sh.
simulation:
  behaviors: [2-stirring-slow, 3-stirring-fast]
protocol:
  repeats: 1
settings: [aug]
