"""What a certificate says (ISO/IEC 17025 §7.8), as one typed document assembled at issue
from the session's records; every form is rendered from it (``app.certificates.formats``)."""
