# Layered on config/tiny.yaml by tests/readme/check_targets.sh: the benchmark's jobs at a size
# that checks the `bench` target runs, not what it measures (paper size takes an hour).
bench:
  n_encoders: 2
  early_exit:
    repeats: 1
    epochs: 3
    threads: [1]
