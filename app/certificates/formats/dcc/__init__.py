"""The Digital Calibration Certificate (PTB DCC 3.2.0, D-SI 2.1.0): the XML form of a
certificate, validated against the schemas shipped in ``app/certificates/xsd/``."""
