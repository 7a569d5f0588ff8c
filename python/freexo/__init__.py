"""freexo — the FREE exoskeleton pipeline's Rust library, from Python, Arrow in and out.

The same Rust functions the ``freexo`` command runs, with the GIL released; results are
``pyarrow.Table`` objects (zero copy through the Arrow PyCapsule interface), so pandas,
Polars, DuckDB and Spark take them as they are.

- :func:`read` / :func:`read_analog` / :func:`read_rigid_bodies` — a mocap file (C3D, Vicon Nexus CSV, TRC, Motive CSV,
  Qualisys TSV) as the table ``freexo convert`` writes (schema and ``freexo.*`` metadata).
- :func:`angles` — ``freexo angles`` on a session's recordings, one table per trial.
- :class:`GirdleModel` — ``GirdleModel.load(path).predict(phi_po, phi_az)``.
- :func:`ik` — ``freexo ik`` on one trial's angles.
- :class:`FreexoError` and its subclasses — the library's errors, with its messages.
- :class:`FreexoWarning` — every fallback or degraded method taken for a file, also in the
  result's ``freexo.warnings`` metadata.

Units: lengths m, angles rad, time s; the lab frame is Z-up; angles tables are in the ISB
thorax frame. ``freexo.spark`` and ``freexo.ray`` convert whole studies on those engines.
"""

from ._native import (
    ComputeError,
    FileError,
    FormatError,
    FreexoError,
    FreexoWarning,
    GirdleModel,
    MissingMarkerError,
    NoUsableFramesError,
    ParquetError,
    angles,
    ik,
    read,
    read_analog,
    read_rigid_bodies,
    version,
)

__version__ = version().split()[-1]

__all__ = [
    "ComputeError",
    "FileError",
    "FormatError",
    "FreexoError",
    "FreexoWarning",
    "GirdleModel",
    "MissingMarkerError",
    "NoUsableFramesError",
    "ParquetError",
    "angles",
    "ik",
    "read",
    "read_analog",
    "read_rigid_bodies",
    "version",
]
