"""The lab's signature on its certificates: signing keys (certificates in the database,
private keys as files in ``CAMCAL_KEY_DIR``), the PDF and DCC signers, and verification.

Issuing signs in this order, so each signature covers what is final: render the DCC and
sign it (:func:`app.signing.dcc.sign_dcc`), attach exactly those bytes to the PDF/A,
render it and sign it last (:func:`app.signing.pdf.sign_pdf`), then store and hash the
signed bytes. docs/signatures.md describes the keys and the customer's offline check.
"""

import warnings

from cryptography.utils import CryptographyDeprecationWarning

# pyHanko imports cryptography's DSA support, which warns on import (DSA is deprecated).
# camcal signs with RSA only and never loads a DSA key, so the warning would only teach
# an operator, at every start, to ignore warnings. Narrow: this message, from pyHanko.
warnings.filterwarnings(
    "ignore",
    message="DSA is deprecated",
    category=CryptographyDeprecationWarning,
    module=r"pyhanko\.",
)
