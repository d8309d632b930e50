"""The exceptions crawlstance raises on purpose.

Catch :class:`CrawlstanceError` for all of them. :class:`InputError` is also a ``ValueError``, so
code written against the earlier ``ValueError`` contract keeps working. Anything else that escapes
a crawlstance call is a bug.
"""

from __future__ import annotations


class CrawlstanceError(Exception):
    """Base class of every error crawlstance raises on purpose."""


class InputError(CrawlstanceError, ValueError):
    """Input a user can fix (a value, a file, a spec); the message names the bad field and value."""


class OutOfRangeError(InputError):
    """Input outside the numerical range in which a method's answer is known to be right (the
    ranges are listed in ``docs/stability.md``): refused rather than answered wrongly."""
