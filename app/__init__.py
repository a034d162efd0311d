"""camcal: calibration of aerial mapping cameras."""

__version__ = "0.1.0"
