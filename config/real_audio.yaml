# Real robot data in one command (needs network access), layered over config/config.yaml:
#   snakemake --cores 2 --configfile config/real_audio.yaml
# Every cross-tool projection of the paper's protocol (10 repeats, 500 encoder epochs, TL and
# KEMA, MLP and SVM, aug and noaug) on public per-trial audio embeddings of the REAL UR5
# dataset: behavior 3-stirring-fast, 6 tools x 15 objects x 10 trials, one 744-D vector per
# trial (audio tokens of a pretrained audio model, downsampled and flattened), published in
# a fork of the authors' repository. The tables and figures say "real data (download)".
# These embeddings are not the paper's discretized features (D = 744, not 100), so the
# numbers are this workflow's on real recordings, not a reproduction of the paper's tables.

dataset:
  # Fetched into resources/download/, verified against the sha256, read as a features pickle
  # dataset[behavior][tool]['audio'][object] = {'X': (10, 744) float32, 'Y': labels}
  # (written by numpy 1.x; read with the allow-list unpickler).
  source: download
  url: https://github.com/ZhengyanHuan/Tool-Knowledge-Transfer/raw/acba392ced790f6eabd8257220119ed9f2ee4445/data/audio_16kHz_token_down16_beh3.bin
  sha256: 09bb4065a2035d19d9c3cbeddd8da9e98b756f779c766e0060aaccbf78d2b977
  format: features

contexts:
  # The six tools, the one behavior the file holds, audio only: 6 contexts.
  tools: [metal-scissor, metal-whisk, plastic-knife, plastic-spoon, wooden-chopstick, wooden-fork]
  behaviors: [3-stirring-fast]
  modalities: [audio]
  # All 15 objects.
  objects: null

# Cross-tool projections: 6 x 5 = 30 (with one behavior there is no cross-behavior one).
tasks: [cross_tool]

protocol:
  # Ten repeats per projection, as in the paper (released object splits: folds 0-9).
  repeats: 10

tl:
  # 500 encoder epochs, as in the paper.
  epochs: 500

figures:
  # Fig. 2 on a cross-tool projection of this behavior, in the only modality.
  illustrative_source: metal-scissor_3-stirring-fast
  illustrative_target: plastic-spoon_3-stirring-fast
  illustrative_modality: audio
  # No features figure: it draws the recipe's time x feature bins, which embeddings lack.
  features_contexts: []
