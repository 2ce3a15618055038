# The development split of the real robot data, layered over config/config.yaml:
#   snakemake --cores 2 --configfile config/real_audio_dev.yaml
# The cross-tool protocol of config/real_audio.yaml (10 repeats, 500 encoder epochs, TL and
# KEMA, MLP and SVM, aug and noaug) on the part of its file that the repository carries:
# resources/real/real_audio_dev.bin, the REAL UR5 per-trial audio embeddings of three of the
# six tools (metal-whisk, plastic-knife, wooden-chopstick), behavior 3-stirring-fast, 15
# objects x 10 trials, one 744-D vector per trial (origin and sha256 in docs/data.md). No
# download: it runs offline. The other three tools are the held-out part of the real data:
# develop and tune on this split only. The tables and figures say "real data (features)".

dataset:
  # The tracked features pickle, read with the allow-list unpickler
  # dataset[behavior][tool]['audio'][object] = {'X': (10, 744) float32, 'Y': (10, 1) labels}.
  source: features
  path: resources/real/real_audio_dev.bin
  # Its content, checked at planning: another file at this path is refused.
  sha256: 2cd365e834fad16ed9c2e77c56ff6600fa99575044114b44d3e1976898a03f4d

contexts:
  # The three development tools, the one behavior the file holds, audio only: 3 contexts.
  tools: [metal-whisk, plastic-knife, wooden-chopstick]
  behaviors: [3-stirring-fast]
  modalities: [audio]
  # All 15 objects.
  objects: null

# Cross-tool projections: 3 x 2 = 6 (with one behavior there is no cross-behavior one).
tasks: [cross_tool]

protocol:
  # Ten repeats per projection, as in the paper (released object splits: folds 0-9).
  repeats: 10

tl:
  # 500 encoder epochs, as in the paper.
  epochs: 500

figures:
  # Fig. 2 on a cross-tool projection of this behavior, in the only modality.
  illustrative_source: metal-whisk_3-stirring-fast
  illustrative_target: plastic-knife_3-stirring-fast
  illustrative_modality: audio
  # No features figure: it draws the recipe's time x feature bins, which embeddings lack.
  features_contexts: []
