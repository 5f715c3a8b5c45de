# Software environment of every rule (used with --use-conda; the README's pip
# install gives the same packages).
channels:
  - conda-forge
dependencies:
  - python>=3.11
  - numpy>=1.26
  - scipy>=1.11
  - h5py>=3.9
  - matplotlib>=3.8
  - pyyaml>=6
  - jsonschema>=4
  - pip
  - pip:
      - -e ../..
