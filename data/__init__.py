"""planetvib.data: the MCAP recording format, readers for files that others recorded, dataset folders
(:func:`generate_dataset`, :func:`read_manifest`, :func:`dataset_summary`; a folder's spec is its
:data:`SPEC_FILE`) and :func:`plot_recording`.

Writing: :class:`RecordingWriter` and :func:`write_recording` write one run
to one MCAP file (``planetvib_msgs/msg/VibrationBlock`` on ``/ring2/accel``
and ``/tacho``, ``planetvib_msgs/msg/EncoderBlock`` on ``/encoders/<name>``
for each shaft encoder, labels in the ``planetvib.run`` metadata record),
atomically.

Reading: :func:`read_recording` reads any supported file into a
:class:`Recording` (float64 samples of shape (n_samples, n_channels), the
sample rate in Hz, channel names and units, tachometer, labels, and the shaft
encoders in ``.encoders``, a dict of :class:`~planetvib.encoders.EncoderTrack`,
empty for files without them).  The kind is told by the first bytes, then by
the name's suffix:

- planetvib MCAP (magic ``\\x89MCAP0\\r\\n``, ``.mcap``): as written;
  ``sample_rate`` is only checked against the file.
- ROS 2 Imu MCAP (an MCAP file with a ``sensor_msgs/msg/Imu`` CDR topic):
  ``topic``, ``sample_rate`` (overrides the stamps), ``channels``, ``speed_rad_s``;
  ``joints`` and ``encoder_lines`` for ``sensor_msgs/msg/JointState`` angles
  (any MCAP file).
- WAV (``RIFF``/``RIFX``/``RF64``, ``.wav``): ``sample_rate`` (only checked),
  ``columns``, ``channels``, ``speed_rad_s``.
- MATLAB v4/v5/v7 (``MATLAB`` text header, ``.mat``): ``variable``,
  ``sample_rate`` (unless an ``fs`` variable gives it), ``columns``,
  ``channels``, ``speed_rad_s``.
- NPY (``\\x93NUMPY``, ``.npy``): ``sample_rate`` (required), ``columns``,
  ``channels``, ``speed_rad_s``.
- CSV (``.csv``, ``.txt``, ``.tsv``, each also ``.gz``): ``sample_rate`` or a
  time column (``time_column``), ``columns``, ``channels``, ``speed_rad_s``;
  ``encoders`` and ``encoder_lines`` for columns of encoder edge times.

The options:

- ``sample_rate``: Hz.  A file without a rate and no option gives a
  :class:`~planetvib.errors.ConfigError` whose field is ``sample_rate``.
- ``columns``: names of the columns of a file without any (default
  ``ch0, ch1, ...``).
- ``channels``: ``{"ring2.ax": "a1"}`` reads only the named columns, renamed;
  ``tacho`` names the tachometer column.
- ``channel_units``: ``{"ring2.ax": "g"}`` converts a channel recorded in g or
  mm/s^2 to m/s^2.
- ``variable``: the MATLAB array that holds the signal.
- ``time_column``: the CSV column of times in seconds.
- ``speed_rad_s``: input speed, rad/s, kept as a label.
- ``topic``: the MCAP topic, when a file has several IMUs.
- ``joints``: ``{"motor_joint": "sun"}`` makes the angle of a
  ``sensor_msgs/msg/JointState`` joint a virtual encoder named by the member
  (edges where the unwrapped, PCHIP-interpolated angle crosses one of
  ``encoder_lines`` lines, default 1024).
- ``encoders``: ``{"sun": "t_sun"}`` reads a CSV column of edge times in s (on
  the time column's clock; empty cells at the end pad a short column) as the
  encoder ``sun`` on member ``sun``; edge columns are never signal channels.
- ``encoder_lines``: lines per revolution of those encoders; required with
  ``encoders``.

An error names an option by these keywords.  On the command line,
``planetvib features`` and ``planetvib score`` set them with flags
(``--sample-rate HZ``, ``--channel NAME=COLUMN[:UNIT]``, ``--columns``,
``--time-column``, ``--variable``, ``--topic``, ``--joint JOINT=MEMBER``,
``--encoder NAME=COLUMN``, ``--encoder-lines N``; ``--speed`` for
``speed_rad_s``) and print those flags in their errors instead.

:func:`read_encoders` reads only the encoders of a file that has no signal
(a CSV of edge times, an MCAP of joint states recorded beside the vibration).

Units of foreign files are ``"unknown"`` unless the format fixes them
(``m/s^2`` and ``rad/s`` for ROS 2 Imu, ``"FS"``, full scale, for WAV); their
labels are ``{"source_format": ...}`` plus ``speed_rad_s`` when given.  A file
that cannot be parsed gives one :class:`~planetvib.errors.RecordingError`
naming the file and the problem.

:func:`decode_imu_messages` decodes raw ``sensor_msgs/msg/Imu`` CDR messages
with numpy views, without a per-message Python decoder.
"""

from ._base import ACCELERATION_UNITS, STANDARD_GRAVITY, Recording, RecordingWarning
from ._dataset import SPEC_FILE, DatasetSpec, dataset_summary, generate_dataset, is_dataset, parse_levels, read_manifest
from ._foreign import read_csv_recording, read_mat_recording, read_npy_recording, read_wav_recording
from ._mcap import RecordingWriter, write_recording
from ._plots import plot_recording
from ._recording import _FORMATS, read_encoders, read_labels, read_mcap, read_recording

#: The file name endings the readers take (``read_recording``), e.g. ``.mcap``, ``.csv.gz``.
RECORDING_SUFFIXES = tuple(s for fmt in _FORMATS for s in fmt.suffixes)
from ._ros2_imu import IMU_SCHEMA_NAME, IMU_SCHEMA_TEXT, ImuDecodeError, ImuMessages, decode_imu_messages
from ._ros2_imu import JOINT_STATE_SCHEMA_NAME, JOINT_STATE_SCHEMA_TEXT, angle_edges, decode_joint_positions
from ._schema import ENCODER_SCHEMA_NAME, ENCODER_SCHEMA_TEXT

__all__ = [
    "ACCELERATION_UNITS", "STANDARD_GRAVITY", "RECORDING_SUFFIXES",
    "Recording",
    "RecordingWarning",
    "read_recording",
    "read_mcap",
    "read_labels",
    "read_encoders",
    "RecordingWriter",
    "write_recording",
    "read_csv_recording",
    "read_wav_recording",
    "read_mat_recording",
    "read_npy_recording",
    "decode_imu_messages",
    "ImuMessages",
    "ImuDecodeError",
    "IMU_SCHEMA_NAME",
    "IMU_SCHEMA_TEXT",
    "JOINT_STATE_SCHEMA_NAME",
    "JOINT_STATE_SCHEMA_TEXT",
    "decode_joint_positions",
    "angle_edges",
    "ENCODER_SCHEMA_NAME",
    "ENCODER_SCHEMA_TEXT",
    "DatasetSpec",
    "SPEC_FILE",
    "generate_dataset",
    "read_manifest",
    "dataset_summary",
    "is_dataset",
    "parse_levels",
    "plot_recording",
]
