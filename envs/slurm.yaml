# Environment of the Snakemake process that submits to SLURM (run it on the login node):
# the workflow's pinned packages (pyproject.toml: the Snakefile imports tooltransfer) plus
# the SLURM executor plugin of pyproject's `slurm` extra. The jobs run on the compute nodes
# with the same Python (shared file system). Use the CUDA build of torch for GPU nodes.
#   conda env create -f envs/slurm.yaml && conda activate tooltransfer-slurm
#   snakemake --workflow-profile profiles/slurm --configfile config/paper.yaml
name: tooltransfer-slurm
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - torch==2.13.0
      - -e ..[slurm]
