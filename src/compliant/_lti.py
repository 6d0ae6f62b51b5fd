"""python-control without its import cost where no LTI model is used.

Importing python-control costs about two seconds (it imports ``scipy.signal`` and matplotlib),
more than the rest of ``compliant.twoport``. The modules that build python-control models import
it inside the functions that build them; an object can only be a python-control model if the
caller has imported python-control, so :func:`is_lti` recognizes one without importing it.
"""

from __future__ import annotations

import sys

__all__ = ["is_lti"]


def is_lti(value: object, *kinds: str) -> bool:
    """Whether ``value`` is a python-control model of one of ``kinds`` (class names of
    ``control``, e.g. "StateSpace", "TransferFunction", "LTI"), without importing it."""
    control = sys.modules.get("control")
    return control is not None and isinstance(value, tuple(getattr(control, k) for k in kinds))
