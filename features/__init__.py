"""planetvib.features: windows, spectra, sidebands, gear condition indicators.

Public API
----------
Kinematics
    Characteristic frequencies of a gear set at its operating speed (from a
    recording's labels, a user's values, or a preset and a speed).
window_signal, order_track, OrderTracked
    Windows in seconds or carrier revolutions; angular resampling to the
    carrier angle from the tachometer (or the nominal speed).
time_features
    RMS, peak-to-peak, standard deviation, kurtosis, skewness, crest, shape,
    impulse and clearance factors.
spectrum, order_spectrum, power_spectrum, line_amplitude, band_powers,
spectral_shape, spectral_kurtosis, envelope
    Spectra (with their axes) scaled so a tone reads its amplitude; the
    amplitude of lines at known frequencies; spectral statistics.
tsa, tsa_signals, TsaSignals, condition_indicators
    Time-synchronous average over the carrier revolution, its regular,
    residual and difference signals, FM0, FM4, M6A, M8A, NA4, ER.
extract_features, feature_names, FAMILIES, KINEMATIC_FAMILIES, DEFAULT_BANDS_HZ
    The features of one recording, one row per window.
feature_table, write_feature_table, save_features, FeatureReport, warm_kernels
    Many recordings in parallel; the parquet file.
ias, transmission_error, encoder_features, encoder_feature_names, EncoderFeatures
    Shaft encoders: instantaneous angular speed by the elapsed-time method,
    the transmission error between an input and an output encoder, and
    their lines per window.

The feature names are listed in ``features/FEATURES.md``.
"""
from planetvib.features._kinematics import Kinematics
from planetvib.features._tracking import OrderTracked, order_track, window_signal
from planetvib.features._stats import TIME_FEATURES, time_features
from planetvib.features._spectral import (
    band_powers,
    envelope,
    line_amplitude,
    order_spectrum,
    power_spectrum,
    spectral_kurtosis,
    spectral_shape,
    spectrum,
)
from planetvib.features._tsa import INDICATORS, TsaSignals, condition_indicators, tsa, tsa_signals
from planetvib.features._extract import (
    DEFAULT_BANDS_HZ,
    FAMILIES,
    KINEMATIC_FAMILIES,
    extract_features,
    feature_names,
)
from planetvib.features._encoder import (
    EncoderFeatures,
    encoder_feature_names,
    encoder_features,
    ias,
    transmission_error,
)
from planetvib.features._table import FeatureReport, feature_table, save_features, warm_kernels, write_feature_table

__all__ = [
    "Kinematics",
    "OrderTracked", "order_track", "window_signal",
    "TIME_FEATURES", "time_features",
    "spectrum", "order_spectrum", "power_spectrum", "line_amplitude", "band_powers", "spectral_shape",
    "spectral_kurtosis", "envelope",
    "INDICATORS", "TsaSignals", "tsa", "tsa_signals", "condition_indicators",
    "DEFAULT_BANDS_HZ", "FAMILIES", "KINEMATIC_FAMILIES", "extract_features", "feature_names",
    "FeatureReport", "feature_table", "write_feature_table", "save_features", "warm_kernels",
    "ias", "transmission_error", "encoder_features", "encoder_feature_names", "EncoderFeatures",
]
