"""railvib: time-domain 3D prediction of railway ground-borne vibration.

Implements the model of "Prediction of ground borne vibrations due to railway
traffic": soil layers by 4th-order staggered-grid finite differences and
eigen-analysis, combined by modal coupling, a finite-element track, a multibody
train on an uneven rail, and the vibration indicators PPV, KB_F,max and VdB.

All quantities are SI (m, s, kg, N, Pa, Hz) unless a name says otherwise.
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("railvib")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

__all__ = ["ModalSet", "__version__"]


def __getattr__(name):
    # Lazy so that ``import railvib.config`` (used while Snakemake parses the
    # workflow) does not pull in numpy, scipy or h5py.
    if name == "ModalSet":
        from railvib.modalset import ModalSet

        return ModalSet
    raise AttributeError(f"module 'railvib' has no attribute {name!r}")
