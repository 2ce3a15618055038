# The shared-object curve on the paper's full grid, layered over config/paper.yaml:
#   snakemake --cores 2 --configfile config/paper.yaml config/curve.yaml curve
# Every cross-tool (150) and cross-behavior (120) projection, aligned with the first 1, 2, …,
# 10 shared objects of each of its 10 repeats: 2,700 alignment jobs of paper size (about as
# many TL trainings as the main run's 1,740, in its 870 alignment jobs; a GPU cluster job, see the SLURM profile).
curve:
  projections: [cross_tool, cross_behavior]
  counts: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  setting: aug
  classifier: mlp
