# The paper's full protocol, layered over config/config.yaml:
#   snakemake --cores 2 --configfile config/paper.yaml
# 30 contexts (6 tools x 5 interactive behaviors), 870 projections (cross-tool 150 and
# cross-behavior 120 among them), 10 repeats, 500 encoder epochs, every method, classifier
# and setting. With dataset.source simulated the results are still SIMULATED; point
# dataset.* at the real data (README, "Your own data"; docs/data.md) to reproduce the paper.

simulation:
  # Real recording lengths (stirring-slow 50.5 s, whisk 90.5 s, …).
  length_scale: 1.0

contexts:
  # All six tools.
  tools: [metal-scissor, metal-whisk, plastic-knife, plastic-spoon, wooden-chopstick, wooden-fork]
  # The five interactive behaviors (1-look excluded, as in the paper).
  behaviors: [2-stirring-slow, 3-stirring-fast, 4-stirring-twist, 5-whisk, 6-poke]

# The paper's tasks: multi-source transfer (task multi_source, not in the paper) is left out.
tasks: [cross_tool, cross_behavior, all_pairs]

protocol:
  # Ten repeats per projection: under protocol.variant released, repeat r takes fold r of the
  # authors' ten fixed object splits (seeded splits only under equalized or where they cannot
  # apply); each repeat's trial folds are drawn from protocol.seed.
  repeats: 10

tl:
  # 500 encoder epochs, as in the paper.
  epochs: 500
