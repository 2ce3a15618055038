# Beyond the paper: TL with a fresh set of triplets every epoch, layered over any config, e.g.
#   snakemake --cores 2 --configfile config/real_audio_dev.yaml config/tl_redraw.yaml
# The paper draws one set ("we construct a dataset of triplets ... and we optimize the triplet
# loss function over it"), the default. Within a few epochs every triplet of that set is
# inactive (its hinge below zero) and the encoder stops changing; a new draw each epoch keeps
# finding active ones. Measured against the default (docs/protocol.md, "Beyond the paper"),
# on the real development split and the simulated default run. Cost: the exact early exit
# needs a fixed triplet set, so every encoder trains all its epochs.

tl:
  # A new set of triplets (same anchors, new positives and negatives) for every epoch.
  redraw_each_epoch: true
