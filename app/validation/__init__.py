"""Reference cases that validate camcal's calculation software (ISO/IEC 17025 §7.11.2)."""
