"""Type stubs of the Rust extension ``freexo._native`` (re-exported by ``freexo``)."""

import os
from typing import Iterable, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt
import pyarrow as pa

PathLike = Union[str, "os.PathLike[str]"]
Source = Union[PathLike, bytes]
# A path, (path, content bytes), or a marker table from `read` (any Arrow PyCapsule object).
AnglesSource = Union[PathLike, Tuple[PathLike, bytes], pa.Table]
FloatArray = Union[npt.NDArray[np.float64], pa.Array]

class FreexoError(Exception):
    """Base class of every freexo error; the message names the file, the field and the value."""

class FormatError(FreexoError):
    """A file's content is not what its format requires (or no format was recognised)."""

class FileError(FreexoError):
    """An I/O error on a named file."""

class ParquetError(FreexoError):
    """A Parquet or Arrow error on a named file or table."""

class MissingMarkerError(FreexoError):
    """A landmark the angles need is not in the recording under any accepted label."""

class NoUsableFramesError(FreexoError):
    """A trial has no frame where every required landmark is present."""

class ComputeError(FreexoError):
    """An error from the kinematics / model core, with the file it concerns."""

class FreexoWarning(UserWarning):
    """A fallback or degraded method taken for a file, message ``<source>: <warning>``.

    ``read*``, ``angles`` and ``ik`` issue one per entry of their result's ``freexo.warnings``
    schema metadata (a JSON array, as in the files ``freexo`` writes) when they return.
    ``warnings.simplefilter("error", freexo.FreexoWarning)`` turns them into exceptions.
    """

def read(
    source: Source,
    *,
    format: Optional[Literal["c3d", "nexus_csv", "trc", "motive_csv", "qualisys_tsv"]] = None,
    markers: Optional[str] = None,
    motive_up: Literal["y", "z"] = "y",
    name: Optional[PathLike] = None,
) -> pa.Table:
    """The long marker table of one recording, exactly as ``freexo convert`` writes it.

    Columns: ``frame`` (u32, source frame number), ``time_s`` (s from the first frame),
    ``marker`` (dictionary label), ``x_m``/``y_m``/``z_m`` (m, lab frame, Z up; null =
    missing sample), ``residual`` (f32, source units). Schema metadata: the ``freexo.*``
    keys of the Parquet file (source path and sha256, format, rate, units, subject, trial,
    labels, events, warnings, settings).

    ``source`` is a path or the file's bytes; the format is detected by content (``format``
    only checks it). ``markers`` is a preset name (``isb``, ``plug_in_gait_upper``) or a TOML
    file, recorded in the metadata; ``motive_up`` the up axis of Motive CSV exports. ``name``
    is the path recorded in the metadata and in errors (default: the path, or ``<bytes>``).

    Raises ``FormatError`` (bad content), ``FileError`` (unreadable file), ``TypeError``.
    Issues a ``FreexoWarning`` per reader note (``freexo.warnings``: units assumed, frames
    dropped, labels renamed, …).
    """

def read_analog(
    source: Source,
    *,
    format: Optional[Literal["c3d", "nexus_csv", "trc", "motive_csv", "qualisys_tsv"]] = None,
    markers: Optional[str] = None,
    motive_up: Literal["y", "z"] = "y",
    name: Optional[PathLike] = None,
) -> Optional[pa.Table]:
    """The long analog table (``sample``, ``time_s`` [s], ``channel``, ``value`` [column
    ``unit``], ``unit``) as ``freexo convert`` writes ``<trial>.analog.parquet``, with its
    metadata (plus ``freexo.analog_rate_hz``); ``None`` without analog channels."""

def read_rigid_bodies(
    source: Source,
    *,
    format: Optional[Literal["c3d", "nexus_csv", "trc", "motive_csv", "qualisys_tsv"]] = None,
    markers: Optional[str] = None,
    motive_up: Literal["y", "z"] = "y",
    name: Optional[PathLike] = None,
) -> Optional[pa.Table]:
    """The long rigid-body table (``frame``, ``time_s`` [s], ``body``, ``qw qx qy qz``
    [unit quaternion, scalar first, lab frame], ``x_m y_m z_m`` [m, lab frame],
    ``mean_error_m`` [m]) as ``freexo convert`` writes ``<trial>.rigid_bodies.parquet``, with
    its metadata (plus ``freexo.body_names``); ``None`` without rigid bodies (QTM 6D and Motive
    exports have them)."""

def angles(
    sources: Iterable[AnglesSource],
    *,
    markers: Optional[str] = None,
    side: Literal["right", "left"] = "right",
    oc: Optional[Tuple[float, float, float]] = None,
    model: Optional[PathLike] = None,
    gh: Literal["auto", "marker", "pivot-scapula", "pivot-thorax", "acromion"] = "auto",
    fill_gaps: Optional[int] = None,
    motive_up: Literal["y", "z"] = "y",
) -> list[pa.Table]:
    """``freexo angles`` on the sources: one table per source, in order (columns of
    ``<stem>.angles.parquet``: φpo, φaz, φed, φpr, θb1…θb7 [rad], wrist target [m, unit
    quaternion; ISB thorax frame], quality flags; metadata ``freexo.angles``).

    ``Oc`` is fitted once per subject and session (the calibration trial when present), as
    the command does; ``oc`` (thorax frame, m) overrides it. The first failing source raises
    its error (``MissingMarkerError``, ``NoUsableFramesError``, ``FormatError``…). Every
    fallback or degraded method (Oc from SC, a GH estimate, gap filling, …) is in each
    table's ``freexo.warnings`` metadata and issued as a ``FreexoWarning``.
    """

class GirdleModel:
    """The girdle-rhythm model written by ``freexo train``."""

    @staticmethod
    def load(path: PathLike) -> "GirdleModel":
        """Reads a model file (format and version checked)."""
    def predict(
        self,
        phi_po: FloatArray,
        phi_az: FloatArray,
        *,
        predictor: Literal["mlssvr", "polynomial"] = "mlssvr",
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(φed, φpr) in rad from humerus angles φpo, φaz in rad; equal-length 1-D float64
        arrays (numpy or Arrow), NaN in → NaN out; equal to ``freexo evaluate --no-filter``."""
    @property
    def filter_hz(self) -> Optional[float]:
        """The offline low-pass cutoff of ``freexo evaluate``, Hz (None = off)."""
    @property
    def warnings(self) -> list[str]:
        """The training's fallbacks and degraded methods, as ``freexo train`` recorded them."""
    def to_json(self) -> str:
        """The model document as JSON."""

def ik(
    angles: Union[PathLike, pa.Table],
    model: Union[GirdleModel, PathLike],
    *,
    solver: Literal["ctppg", "jik", "both"] = "both",
    kinematic_model: Optional[PathLike] = None,
) -> pa.Table:
    """``freexo ik`` on one trial: the table of ``<trial>.ik.parquet`` (θ1…θ7 [rad], errors
    [rad, m], iterations, convergence per frame and solver). Its ``freexo.warnings`` metadata
    (rhythm extension, clamped joints, …) is also issued as ``FreexoWarning``s."""

def engine_convert(
    paths: pa.Array, contents: pa.Array, *, markers: Optional[str] = None, motive_up: str = "y"
) -> Tuple[pa.Table, pa.RecordBatch]:
    """Map step of ``freexo.spark`` / ``freexo.ray``, each file parsed once: its marker rows
    plus ``path``, ``subject``, ``trial`` (dictionary-encoded), and one row per file
    (metadata or error)."""

def exit_status(max_failed: str, inputs: int, failed: int) -> Tuple[int, Optional[str]]:
    """The exit rule of ``freexo convert --max-failed N|P%`` for the Spark and Ray
    conversions: (0 when ``failed`` of the ``inputs`` handled is within ``max_failed``, else
    3; the line to print after the summary, None when no file failed). Raises ``ValueError``
    naming a bad ``max_failed`` (``-1``, ``abc``, ``150%``)."""

def version() -> str:
    """``freexo-pipeline <version>`` of the Rust library."""
