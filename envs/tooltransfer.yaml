# Conda environment equal to the pip dependencies of pyproject.toml (plus torch, which pip
# installs separately). Use with `snakemake --sdm conda` or `conda env create -f`.
name: tooltransfer
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - numpy=2.4.6
  - scipy=1.17.1
  - pandas=3.1.1
  - librosa=0.11.0
  - pysoundfile=0.14.0
  - scikit-learn=1.9.1
  - matplotlib=3.11.2
  - seaborn=0.13.2
  - requests=2.34.2
  - jsonschema=4.26.0
  - pyyaml=6.0.3
  - threadpoolctl=3.8.0
  - pygments=2.20.0
  - snakemake-minimal=9.27.1
  - pip:
      - torch==2.13.0
      - -e ..
